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

__all__ = ["load_plan", "best_plans_only"]

def load_plan(path: str | os.PathLike[str], models: ModelSet,
              log: Callable[[str], None] = lambda _m: None) -> tuple[Any, bool]:
    """(AND/OR graph, planned here) of ``path``: a saved plan (``andor.AndOrGraph``) is
    loaded; an assembly model is validated and planned (``highlap_mde.planning.plan``)."""
    _preload_references(Path(path), models)
    root = models.load(path, prune=best_plans_only)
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


_ANDOR_NS = "http://highlap-mde.org/andor/1.0"


def best_plans_only(tree: Any) -> bool:
    """Leave out of a parsed AND/OR graph (an lxml tree) the nodes and hyperarcs that none
    of its plans uses: the tasks are made from the plans' hyperarcs only. Returns whether
    anything was left out; a graph whose references are not plain ``xmi:id``s is kept whole."""
    root = tree.getroot()
    if root.tag != f"{{{_ANDOR_NS}}}AndOrGraph":
        return False
    xmi_id = "{http://www.omg.org/XMI}id"

    def refs(el: Any, name: str) -> list[str] | None:
        """The ids an element refers to through ``name`` (attribute or href children)."""
        text = el.get(name)
        if text is not None:
            return text.split()
        out = []
        for child in el:
            if child.tag == name:
                href = child.get("href", "")
                if not href.startswith("#"):
                    return None
                out.append(href[1:])
        return out

    plans = [c for c in root if c.tag == "plans"]
    arcs = [c for c in root if c.tag == "hyperarcs"]
    nodes = [c for c in root if c.tag == "nodes"]
    if not plans:
        return False
    keep_arcs: set[str] = set()
    for p in plans:
        ids = refs(p, "hyperarcs")
        if ids is None:
            return False
        keep_arcs.update(ids)
    keep_nodes = set(refs(root, "root") or [])
    by_id = {a.get(xmi_id): a for a in arcs}
    for arc_id in keep_arcs:
        arc = by_id.get(arc_id)
        if arc is None:
            return False  # let the full load report it, located
        for end in ("parent", "active", "passive"):
            ids = refs(arc, end)
            if ids is None:
                return False
            keep_nodes.update(ids)
    node_ids = {n.get(xmi_id) for n in nodes}
    if not keep_nodes <= node_ids:
        return False
    removed = False
    for el in arcs:
        if el.get(xmi_id) not in keep_arcs:
            root.remove(el)
            removed = True
    for el in nodes:
        if el.get(xmi_id) not in keep_nodes:
            root.remove(el)
            removed = True
    return removed


def _preload_references(path: Path, models: ModelSet) -> None:
    """Load the models that ``path`` refers to (a plan's assembly) through
    :meth:`ModelSet.load` first: a model that pyecore reaches only through an
    ``href`` keeps no line numbers, and a missing tool must be reported at its line."""
    try:
        tree = etree.parse(str(path))
    except (OSError, etree.XMLSyntaxError):
        return  # ModelSet.load reports it, located
    seen: set[Path] = set()
    documents = dict.fromkeys(str(h).split("#", 1)[0] for h in tree.xpath("//@href") if "#" in str(h))
    for document in documents:  # each referenced file once, in the order of first reference
        target = (path.parent / document).resolve()
        if target in seen or target == path.resolve() or not target.is_file():
            continue
        seen.add(target)
        models.load(target)
