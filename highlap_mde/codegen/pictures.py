"""Plan pictures a person can read: the best plan as an assembly tree, the whole
AND/OR graph as one interactive page.

* :func:`render_plan_tree` — ``<name>.plan.dot`` (``generators/plan_tree``): the best
  plan alone (Fig. 8 restricted to the plan), the whole product at the top; each
  hyperarc is a box labelled with its robot task (``RT_3 Peg-In-Hole``, from
  :func:`highlap_mde.transform.classify.classify`) and its local depart space, each
  node lists its parts and its stability;
* :func:`render_andor_page` — ``<name>.andor.html`` (``generators/andor_html``): every
  node and hyperarc drawn by cytoscape.js with a dagre layout, with zoom, search by
  part, the best plan highlighted and the details of a node or hyperarc on click. The
  libraries (minified, MIT, from the npm registry) ship in
  ``generators/andor_html/vendor/`` and are inlined with their licences: the page is
  one file that works offline.
"""

from __future__ import annotations

import json
from typing import Any

from highlap_mde._resources import data_dir
from highlap_mde.codegen.templates import render
from highlap_mde.geometry.contacts import ssr_text

__all__ = ["task_labels", "plan_tree_context", "render_plan_tree", "andor_document", "render_andor_page",
           "VENDOR_FILES"]

#: the inlined libraries, in load order (generators/andor_html/vendor/)
VENDOR_FILES = ("cytoscape.min.js", "cytoscape-dagre.min.js")
#: parts per line in a node's label
_PARTS_PER_LINE = 5


def task_labels(graph: Any) -> dict[int, dict[str, str]]:
    """The robot task of each hyperarc of the best plan, by ``id(hyperarc)``:
    ``{"name": "RT_3", "type": "Peg-In-Hole", "tool": ...}`` (§IV-A)."""
    from highlap_mde.transform.classify import TYPE_NAMES, classify

    if not graph.plans:
        return {}
    program = classify(graph, diagnostics=[])  # an unclassified step is labelled, not raised
    out = {}
    for task in program.tasks:
        kind = task.type.name if task.type is not None else "Unclassified"
        text = f"Peg-In-Hole {task.n}-times" if kind == "PegInHoleN" else TYPE_NAMES.get(kind, kind)
        out[id(task.hyperarc)] = {"name": str(task.name), "type": text,
                                  "tool": task.tool.name if task.tool is not None else ""}
    return out


def _parts(node: Any) -> list[str]:
    return [c.name for c in node.components]


def _wrapped(names: list[str]) -> str:
    """Part names, a few per line (DOT ``\\n`` line breaks)."""
    return "\\n".join(", ".join(names[k:k + _PARTS_PER_LINE]) for k in range(0, len(names), _PARTS_PER_LINE))


def _stability(obj: Any) -> str:
    return obj.stability.name if obj.stability is not None else "not analysed"


def plan_tree_context(graph: Any, labels: dict[int, dict[str, str]] | None = None) -> dict[str, Any]:
    """What the plan tree shows: ``name``, ``cost``, ``nodes`` (id, label, leaf) and ``arcs``
    (id, label, parent, active, passive), root first."""
    best = graph.plans[0]
    labels = task_labels(graph) if labels is None else labels
    nodes: dict[int, dict[str, Any]] = {}
    arcs = []

    def node(n: Any) -> str:
        key = id(n)
        if key not in nodes:
            parts = _parts(n)
            leaf = len(parts) == 1
            label = parts[0] if leaf else f"{_wrapped(parts)}\\n{_stability(n)}"
            nodes[key] = {"id": f"n{n.number}", "label": label, "leaf": leaf}
        return str(nodes[key]["id"])

    node(graph.root)
    for h in reversed(list(best.hyperarcs)):  # execution order is bottom up: draw from the root
        task = labels.get(id(h))
        head = f"{task['name']} {task['type']}" if task else f"hyperarc {h.number}"
        lds = h.localDepartSpace.name if h.localDepartSpace is not None else ""
        arcs.append({"id": f"h{h.number}", "label": f"{head}\\nLDS {lds}", "parent": node(h.parent),
                     "active": node(h.active), "passive": node(h.passive)})
    return {"name": graph.name, "cost": float(best.totalCost), "steps": len(best.hyperarcs),
            "nodes": list(nodes.values()), "arcs": arcs}


def render_plan_tree(graph: Any, labels: dict[int, dict[str, str]] | None = None) -> str:
    """The best plan of ``graph`` as a Graphviz DOT assembly tree (see the module)."""
    return render("plan_tree", "plan.dot.j2", **plan_tree_context(graph, labels))


def andor_document(graph: Any, labels: dict[int, dict[str, str]] | None = None) -> dict[str, Any]:
    """The whole AND/OR graph as plain data for the page: nodes, hyperarcs (with their
    costs, LDS, depart direction in the world frame, SSRs, task) and the best plan."""
    labels = task_labels(graph) if labels is None else labels
    best = graph.plans[0] if graph.plans else None
    in_plan = {id(h) for h in best.hyperarcs} if best is not None else set()
    plan_nodes = {id(n) for h in (best.hyperarcs if best is not None else ()) for n in (h.parent, h.active, h.passive)}
    nodes = [{"id": f"n{n.number}", "number": int(n.number), "parts": _parts(n), "stability": _stability(n),
              "cost": round(float(n.nodeCost), 6), "plan": id(n) in plan_nodes, "root": n is graph.root}
             for n in graph.nodes]
    arcs = []
    for h in graph.hyperarcs:
        costs = h.costs
        terms = ({t: round(float(getattr(costs, t)), 6) for t in
                  ("stability", "separability", "parallelism", "directionality", "reorientations")}
                 if costs is not None else {})
        arcs.append({"id": f"h{h.number}", "number": int(h.number), "parent": f"n{h.parent.number}",
                     "active": f"n{h.active.number}", "passive": f"n{h.passive.number}",
                     "lds": h.localDepartSpace.name if h.localDepartSpace is not None else "",
                     "depart": [round(float(x), 4) for x in h.departDirection],
                     "stability": _stability(h), "cost": round(float(h.arcCost), 6), "terms": terms,
                     "ssrs": [ssr_text(s) for s in h.ssrs], "plan": id(h) in in_plan,
                     "task": labels.get(id(h))})
    return {"name": graph.name, "plans": None if graph.planCount is None else int(graph.planCount),
            "best_cost": float(best.totalCost) if best is not None else None, "nodes": nodes, "arcs": arcs}


def _script_safe(text: str) -> str:
    """Text that cannot end the ``<script>`` element it is inlined into."""
    return text.replace("</", "<\\/")


def render_andor_page(graph: Any, labels: dict[int, dict[str, str]] | None = None) -> str:
    """The self-contained interactive page of the AND/OR graph (see the module)."""
    vendor = data_dir("generators") / "andor_html" / "vendor"
    libraries = [(name, (vendor / name).read_text(encoding="utf-8")) for name in VENDOR_FILES]
    document = andor_document(graph, labels)
    return render("andor_html", "andor.html.j2", name=graph.name, document=document,
                  data=_script_safe(json.dumps(document, separators=(",", ":"))),
                  libraries=[(n, _script_safe(t)) for n, t in libraries],
                  licences=(vendor / "LICENSES.txt").read_text(encoding="utf-8").replace("--", "- -"))
