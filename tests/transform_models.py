"""Hand-built AND/OR graphs over the small assemblies of tests/models/tasks/ (for the transform tests)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from highlap_mde.model.metamodel import metamodel
from highlap_mde.model.resource import ModelSet

TASKS = Path(__file__).parent / "models" / "tasks"


def ssrs_between(assembly: Any, active: set[str], passive: set[str]) -> list[Any]:
    out = []
    for rel in assembly.relations:
        for s in rel.ssrs:
            a = s.featureP.eContainer().name
            b = s.featureQ.eContainer().name
            if (a in active and b in passive) or (a in passive and b in active):
                out.append(s)
    return out


def build_graph(fixture: str | Path, arcs: list[dict[str, Any]], out_dir: Path,
                models: ModelSet | None = None, save: bool = True) -> tuple[ModelSet, Any]:
    """An AND/OR graph whose best plan is ``arcs`` in order; each arc is a dict with
    ``active`` and ``passive`` (component names), ``lds``, ``d`` (depart direction)
    and optionally ``ssrs`` (a filter on the SSR type names)."""
    mm = metamodel()
    models = models or ModelSet()
    asm = models.load(fixture if isinstance(fixture, Path) else TASKS / fixture, expected="assembly.Assembly")
    comps = {c.name: c for c in asm.components}
    graph = mm.andor.AndOrGraph(name=asm.name, assembly=asm)
    nodes: dict[frozenset[str], Any] = {}

    def node(names: list[str]) -> Any:
        key = frozenset(names)
        if key not in nodes:
            n = mm.andor.Node(number=len(nodes) + 1, stability=mm.andor.Stability.TOTAL)
            n.components.extend([comps[x] for x in sorted(names, key=list(comps).index)])
            graph.nodes.append(n)
            nodes[key] = n
        return nodes[key]

    plan = mm.andor.AssemblyPlan(rank=1)
    for i, spec in enumerate(arcs, start=1):
        active, passive = list(spec["active"]), list(spec["passive"])
        arc = mm.andor.Hyperarc(number=i, parent=node(active + passive), active=node(active),
                                passive=node(passive),
                                localDepartSpace=mm.andor.LocalDepartSpace.getEEnumLiteral(spec["lds"]),
                                stability=mm.andor.Stability.TOTAL)
        arc.departDirection.extend([float(v) for v in spec.get("d", (0.0, 0.0, 1.0))])
        types = spec.get("ssrs")
        arc.ssrs.extend([s for s in ssrs_between(asm, set(active), set(passive))
                         if types is None or s.type.name in types])
        graph.hyperarcs.append(arc)
        plan.hyperarcs.append(arc)
    graph.root = node([c.name for c in asm.components])
    graph.plans.append(plan)
    if save:
        models.save(graph, out_dir / f"{asm.name}.andor.xmi")
    return models, graph


S2 = 2 ** -0.5

#: fixture -> (arcs, expected type literal, n)
CASES: dict[str, tuple[list[dict[str, Any]], str, int]] = {
    "peg_in_hole": ([dict(active=["Peg"], passive=["Plate"], lds="line")], "PegInHole", 1),
    "blind_hole": ([dict(active=["Peg"], passive=["Block"], lds="halfline")], "PegInHole", 1),
    "two_pegs": ([dict(active=["Plate"], passive=["Base"], lds="halfline")], "PegInHoleN", 2),
    "screw": ([dict(active=["Screw"], passive=["Plate"], lds="halfline")], "Screwing", 1),
    "put_down": ([dict(active=["Block"], passive=["Plate"], lds="halfspace")], "PutDown", 1),
    "corner": ([dict(active=["Block"], passive=["Corner"], lds="quadrant", d=(S2, 0.0, S2))], "Alignment", 1),
}
