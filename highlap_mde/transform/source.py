"""What ``highlap classify`` and ``highlap decompose`` read: an assembly model (then
the planner runs first) or a saved plan, and where their outputs go."""

from __future__ import annotations

import importlib
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from highlap_mde.errors import TransformError, ValidationError
from highlap_mde.model.resource import ModelSet, location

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
    from highlap_mde.model.validation import validate

    diagnostics = validate(path, models)
    errors = [d for d in diagnostics if d.severity == "error"]
    if errors:
        raise ValidationError(f"{path}: {len(errors)} error(s)", str(path), errors[0].line, diagnostics=diagnostics)
    try:
        planning = importlib.import_module("highlap_mde.planning")
    except ImportError as exc:  # the planner stage is built separately
        raise TransformError(f"cannot plan {path}: the planner is not available ({exc}); "
                             "pass a saved plan (*.andor.xmi) instead", str(path)) from exc
    plan = planning.__dict__.get("plan")
    if plan is None:
        raise TransformError(f"cannot plan {path}: the planner has no entry point plan(); "
                             "pass a saved plan (*.andor.xmi) instead", str(path))
    log(f"planning {path} ...")
    return plan(root), True


def _preload_references(path: Path, models: ModelSet) -> None:
    """Load the models that ``path`` refers to (a plan's assembly) through
    :meth:`ModelSet.load` first: a model that pyecore reaches only through an
    ``href`` keeps no line numbers, and a missing tool must be reported at its line."""
    from lxml import etree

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
