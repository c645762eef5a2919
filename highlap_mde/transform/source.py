"""What ``highlap classify`` and ``highlap decompose`` read: an assembly model (then
the planner runs first) or a saved plan, and where their outputs go."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from lxml import etree

from highlap_mde.errors import TransformError, ValidationError
from highlap_mde.geometry.validation import validate
from highlap_mde.model.resource import ModelSet, location
from highlap_mde.planning import plan

__all__ = ["load_plan"]

def load_plan(path: str | os.PathLike[str], models: ModelSet,
              log: Callable[[str], None] = lambda _m: None) -> tuple[Any, bool]:
    """(AND/OR graph, planned here) of ``path``: a saved plan (``andor.AndOrGraph``) is
    loaded; an assembly model is validated and planned (``highlap_mde.planning.plan``)."""
    _preload_references(Path(path), models)
    root = models.load(path)
    kind = root.eClass.name
    if kind == "AndOrGraph":
        return root, False
    if kind != "Assembly":
        file, line, mpath = location(root)
        raise TransformError(f"expected an assembly model (*.assembly.xmi) or a plan (*.andor.xmi), "
                             f"not a {kind}", file, line or 1, mpath)
    diagnostics = validate(path, models)
    errors = [d for d in diagnostics if d.severity == "error"]
    if errors:
        raise ValidationError(f"{path}: {len(errors)} error(s)", str(path), errors[0].line, diagnostics=diagnostics)
    log(f"planning {path} ...")
    return plan(root), True


def _preload_references(path: Path, models: ModelSet) -> None:
    """Load the models that ``path`` refers to (a plan's assembly) through
    :meth:`ModelSet.load` first: a model that pyecore reaches only through an
    ``href`` keeps no line numbers, and a missing tool must be reported at its line."""
    try:
        tree = etree.parse(str(path))
    except (OSError, etree.XMLSyntaxError):
        return  # ModelSet.load reports it, located
    seen: set[Path] = set()
    for el in tree.iter():
        href = el.get("href") if isinstance(el.tag, str) else None
        if not href or "#" not in href:
            continue
        target = (path.parent / href.split("#", 1)[0]).resolve()
        if target in seen or target == path.resolve() or not target.is_file():
            continue
        seen.add(target)
        models.load(target)
