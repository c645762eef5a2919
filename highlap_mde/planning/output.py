"""The planner's outputs: the ``andor`` model, the HighLAP text of Fig. 6, the DOT graph.

* :func:`to_model` turns a :class:`~highlap_mde.planning.planner.PlanResult` into an
  ``andor.AndOrGraph`` that refers into the assembly model (nodes numbered in
  discovery order from the root, 1 first; hyperarcs likewise). A hyperarc's ssrs are
  all SSRs of the relations between its two children, its stability that of the
  subassembly it makes (the parent; Fig. 6 prints it under the parent node), its
  depart direction the direction in which the active child leaves.
* :func:`plan_blocks` gives one Fig. 6 block per hyperarc
  of a plan, in execution order (the first assembly operation first); the left node
  is the active child, the right node the passive one. :func:`parse_plan_text` reads
  that text back into the same blocks, and :func:`resolve_plan` maps them onto the
  graph's hyperarcs.
* :func:`dot_context` gives what the AND/OR graph drawing shows: OR nodes, each
  hyperarc joined to its parent and to both children (the AND edges), which of them
  belong to the chosen plan.

The stage returns data; the code generation layer renders it as text
(:mod:`highlap_mde.codegen.documents`: ``render_plan_text``, ``render_dot``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from highlap_mde.errors import PlanningError
from highlap_mde.model.metamodel import metamodel
from highlap_mde.model.resource import collector_paused
from highlap_mde.planning.costs import CRITERIA
from highlap_mde.planning.liaison import bits

__all__ = [
    "to_model",
    "NodeBlock",
    "PlanBlock",
    "plan_blocks",
    "parse_plan_text",
    "resolve_plan",
    "dot_context",
    "fig6_ssr",
]


def fig6_ssr(ssr: Any) -> str:
    """An SSR as Fig. 6 writes it: ``shaft2 of crank fits hole2 of case_right``."""
    fp, fq = ssr.featureP, ssr.featureQ
    return f"{fp.name} of {fp.eContainer().name} {ssr.type.name} {fq.name} of {fq.eContainer().name}"


def to_model(result: Any, assembly: Any, name: str | None = None) -> Any:
    """The ``andor.AndOrGraph`` of a planner result (see the module docstring)."""
    with collector_paused():  # every element made is kept: a collection would find nothing
        return _to_model(result, assembly, name)


def _to_model(result: Any, assembly: Any, name: str | None) -> Any:
    mm = metamodel()
    A = mm.andor
    Node, Orientation, Hyperarc, CostTerms = A.Node, A.Orientation, A.Hyperarc, A.CostTerms
    stability_literal = {k: getattr(A.Stability, k) for k in ("TOTAL", "PARTIAL", "NONE")}
    lds_literal: dict[str, Any] = {}
    graph = A.AndOrGraph(name=name or f"{assembly.name}.andor")
    graph.assembly = assembly
    comps = result.components
    number: dict[int, Any] = {}
    # the saved gravity of a stable direction, by its bytes: the same 26 directions recur
    gravity_of: dict[bytes, list[float]] = {}
    nodes = []
    for k, mask in enumerate(result.enumeration.nodes, start=1):
        nr = result.nodes[mask]
        node = Node(number=k)
        node.components.extend([comps[i] for i in bits(mask)])
        if nr.cost:
            node.nodeCost = float(round(nr.cost, 12)) + 0.0
        st = nr.stability
        if st is not None:
            node.stability = stability_literal[st.kind]
            orientations = []
            for d, force in st.stable:
                o = Orientation(maxContactForce=float(round(force, 9)) + 0.0) if force else Orientation()
                key = d.tobytes()
                gravity = gravity_of.get(key)
                if gravity is None:
                    gravity = gravity_of[key] = [float(x) + 0.0 for x in np.round(d, 12)]
                o.gravity.extend(gravity)
                orientations.append(o)
            node.stableOrientations.extend(orientations)
            if st.preferred is not None:
                node.preferred = orientations[st.preferred]
        nodes.append(node)
        number[mask] = node
    graph.nodes.extend(nodes)
    arc_of: dict[int, Any] = {}
    connectivity_only = _connectivity_only(result)
    hyperarcs = []
    k = 0
    for mask in result.enumeration.nodes:
        for cut in result.enumeration.cuts.get(mask, []):
            arc = cut.payload
            k += 1
            h = Hyperarc(number=k)
            h.parent, h.active, h.passive = number[arc.parent], number[arc.active], number[arc.passive]
            h.ssrs.extend([ssr for rel in arc.relations for ssr in rel.ssrs])
            lds = lds_literal.get(arc.lds)
            if lds is None:
                lds = lds_literal[arc.lds] = getattr(A.LocalDepartSpace, arc.lds)
            h.localDepartSpace = lds
            h.departDirection.extend([float(x) + 0.0 for x in np.round(arc.depart, 12)])
            if not connectivity_only:
                parent_stability = h.parent.stability
                if parent_stability is not None:
                    h.stability = parent_stability
            if arc.cost:
                h.arcCost = float(round(arc.cost, 12)) + 0.0
            terms = CostTerms()
            for c in CRITERIA:
                value = float(round(arc.terms.get(c, 0.0), 12)) + 0.0
                if value:  # 0 is the default: leave it unset (saved the same)
                    setattr(terms, c, value)
            h.costs = terms
            hyperarcs.append(h)
            arc_of[id(arc)] = h
    graph.hyperarcs.extend(hyperarcs)
    graph.root = number[result.enumeration.root]
    w = mm.assembly.CostWeights()
    for c in CRITERIA:
        setattr(w, c, float(result.weights[c]))
    graph.weights = w
    if result.plan_count is not None:  # None: not counted (the best-plan search)
        graph.planCount = int(result.plan_count)
    for rank, plan in enumerate(result.plans, start=1):
        p = A.AssemblyPlan(rank=rank, totalCost=float(round(plan.cost, 12)) + 0.0)
        p.hyperarcs.extend([arc_of[id(arc)] for arc in plan.arcs])
        graph.plans.append(p)
    return graph


def _connectivity_only(result: Any) -> bool:
    return all(n.stability is None for n in result.nodes.values())


# --------------------------------------------------------------------------- Fig. 6 text


@dataclass
class NodeBlock:
    """One node as Fig. 6 prints it."""

    number: int
    elements: list[str]
    node_cost: float
    stability: str
    depart: str
    role: str = ""  # "active" / "passive" for the children


@dataclass
class PlanBlock:
    """One hyperarc as Fig. 6 prints it: the parent with its arc, the left and right child."""

    parent: NodeBlock
    arc_cost: float
    ssrs: list[str] = field(default_factory=list)
    left: NodeBlock | None = None
    right: NodeBlock | None = None


def _elements(node: Any) -> list[str]:
    return [c.name for c in node.components]


def _stab(node: Any) -> str:
    return node.stability.name if node.stability is not None else "NONE"


def _r(x: float) -> float:
    return round(float(x), 5) + 0.0


def plan_blocks(graph: Any, plan: Any = None) -> list[PlanBlock]:
    """The Fig. 6 blocks of a plan (default: the best), in execution order; costs are
    rounded to the five decimals the text prints, so text and blocks carry the same."""
    if plan is None:
        if not graph.plans:
            raise PlanningError("the AND/OR graph holds no plan: the assembly cannot be assembled")
        plan = graph.plans[0]
    made_by = {id(h.parent): h for h in plan.hyperarcs}

    def child(node: Any, role: str) -> NodeBlock:
        h = made_by.get(id(node))
        depart = h.localDepartSpace.name.upper() if h is not None else "SPACE"
        return NodeBlock(node.number, _elements(node), _r(node.nodeCost), _stab(node), depart, role)

    out = []
    for h in plan.hyperarcs:
        parent = NodeBlock(h.parent.number, _elements(h.parent), _r(h.parent.nodeCost),
                           (h.stability.name if h.stability is not None else _stab(h.parent)),
                           h.localDepartSpace.name.upper())
        out.append(PlanBlock(parent, _r(h.arcCost), [fig6_ssr(s) for s in h.ssrs],
                             child(h.active, "active"), child(h.passive, "passive")))
    return out


_NUM = r"(-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?)"


def parse_plan_text(text: str) -> list[PlanBlock]:
    """Read Fig. 6 text back into blocks. Raises PlanningError naming the line on bad input."""
    lines = text.splitlines()
    blocks: list[PlanBlock] = []
    i = 0

    def fail(msg: str) -> PlanningError:
        return PlanningError(f"line {i + 1}: {msg}", "<plan text>", i + 1)

    def expect(pattern: str) -> re.Match[str]:
        nonlocal i
        while i < len(lines) and not lines[i].strip():
            i += 1
        if i >= len(lines):
            raise fail(f"the text ends where '{pattern}' was expected")
        m = re.fullmatch(pattern, lines[i].rstrip())
        if m is None:
            raise fail(f"expected '{pattern}', found '{lines[i].rstrip()}'")
        i += 1
        return m

    def elements() -> list[str]:
        m = expect(r"Elements: (\d+)((?:, [^,]+)*)")
        names = [s.strip() for s in m.group(2).split(",") if s.strip()]
        if int(m.group(1)) != len(names):
            raise fail(f"Elements says {m.group(1)} but lists {len(names)}")
        return names

    def child(which: str) -> NodeBlock:
        number = int(expect(rf"{which} node: (\d+)").group(1))
        names = elements()
        cost = float(expect(rf"Node-Costs: {_NUM}").group(1))
        role = expect(r"(active|passive)").group(1)
        stab = expect(r"Stability: (TOTAL|PARTIAL|NONE)").group(1)
        depart = expect(r"Depart: ([A-Z]+)").group(1)
        return NodeBlock(number, names, cost, stab, depart, role)

    while True:
        while i < len(lines) and not lines[i].strip():
            i += 1
        if i >= len(lines):
            break
        number = int(expect(r"Parent node: (\d+)").group(1))
        names = elements()
        node_cost = float(expect(rf"Node-Costs: {_NUM}").group(1))
        arc_cost = float(expect(rf"Arc-Costs: {_NUM}").group(1))
        stab = expect(r"Stability: (TOTAL|PARTIAL|NONE)").group(1)
        depart = expect(r"Depart: ([A-Z]+)").group(1)
        ssrs = []
        if i < len(lines) and lines[i].startswith("SSR: "):
            ssrs.append(lines[i][5:].strip())
            i += 1
            while i < len(lines) and lines[i].startswith("      ") and lines[i].strip():
                ssrs.append(lines[i].strip())
                i += 1
        parent = NodeBlock(number, names, node_cost, stab, depart)
        blocks.append(PlanBlock(parent, arc_cost, ssrs, child("Left"), child("Right")))
    return blocks


def resolve_plan(blocks: list[PlanBlock], graph: Any) -> list[Any]:
    """The hyperarcs of ``graph`` that the blocks describe, in the blocks' order."""
    by_key = {}
    for h in graph.hyperarcs:
        by_key[(h.parent.number, h.active.number, h.passive.number)] = h
    out = []
    for b in blocks:
        assert b.left is not None and b.right is not None
        active = b.left if b.left.role == "active" else b.right
        passive = b.right if active is b.left else b.left
        h = by_key.get((b.parent.number, active.number, passive.number))
        if h is None:
            raise PlanningError(f"the graph has no hyperarc from node {b.parent.number} to active node "
                                f"{active.number} and passive node {passive.number}")
        out.append(h)
    return out


# --------------------------------------------------------------------------- DOT


def dot_context(graph: Any) -> dict[str, Any]:
    """What the DOT drawing of the AND/OR graph shows (the best plan highlighted):
    ``name``, ``nodes`` and ``arcs`` (ids, labels, whether in the plan) and ``plan_count``."""
    best = graph.plans[0] if graph.plans else None
    in_plan = {id(h) for h in best.hyperarcs} if best is not None else set()
    plan_nodes: set[int] = set()
    if best is not None:
        for h in best.hyperarcs:
            plan_nodes.update((id(h.parent), id(h.active), id(h.passive)))
    nodes = []
    for n in graph.nodes:
        names = [c.name for c in n.components]
        label = f"{n.number}: " + ("\\n".join(", ".join(names[k:k + 3]) for k in range(0, len(names), 3)))
        nodes.append({"id": f"n{n.number}", "label": label, "in_plan": id(n) in plan_nodes,
                      "stability": n.stability.name if n.stability is not None else ""})
    arcs = []
    for h in graph.hyperarcs:
        arcs.append({"id": f"h{h.number}", "parent": f"n{h.parent.number}", "active": f"n{h.active.number}",
                     "passive": f"n{h.passive.number}", "in_plan": id(h) in in_plan,
                     "lds": h.localDepartSpace.name if h.localDepartSpace is not None else ""})
    return {"name": graph.name, "nodes": nodes, "arcs": arcs, "plan_count": graph.planCount or 0}
