"""Classification of a plan's hyperarcs into robot tasks (§IV-A, Fig. 5, Table I).

For each hyperarc of the chosen plan, in execution order, the robot task
RT = <Type, C, SSR, LDS, Tool> is built: the active child's components are
C.c_a, the passive child's C.c_p, SSR and LDS come from the hyperarc, the tool
from the model (``Component.tool`` of the grasped part, defined by the user; a
missing tool is a located :class:`TransformError`), and the type from
:data:`RULES`, the rows of Table I tried in order. A hyperarc no rule matches
becomes a task of type ``Unclassified`` with a ``note`` and a warning; it is never
dropped. Every task keeps a trace link to its hyperarc.

Which component is grasped when the active subassembly has several: one that
carries a tool; of those the heaviest (it carries the others, which rest on it),
then the one whose top reaches farthest along the depart direction (the gripper
comes from that side).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from highlap_mde.errors import Diagnostic, TransformError
from highlap_mde.model import frames
from highlap_mde.model.metamodel import metamodel
from highlap_mde.model.pyecore_adapter import real
from highlap_mde.model.resource import location
from highlap_mde.transform.geometry import world_points

__all__ = [
    "classify",
    "Rule",
    "RULES",
    "TaskFacts",
    "TransformWarning",
    "TYPE_NAMES",
    "ssr_text",
    "oriented_ssr",
    "grasped_component",
    "plan_of",
    "real",
]

#: task type literal -> the name Table I (and the JSON output) uses
TYPE_NAMES = {
    "PegInHole": "Peg-In-Hole",
    "PegInHoleN": "Peg-In-Hole n-times",
    "Screwing": "Screwing",
    "PutDown": "Put-Down",
    "Alignment": "Alignment",
    "Unclassified": "unclassified",
}


class TransformWarning(UserWarning):
    """A finding of the transformation that does not stop it (e.g. an unclassified hyperarc)."""


@dataclass(frozen=True)
class TaskFacts:
    """What Table I looks at: the SSR types counted, the LDS, the tool kind and attachments."""

    counts: dict[str, int]
    lds: str
    tool_kind: str | None
    screw_attached: bool

    @property
    def fits(self) -> int:
        return self.counts.get("fits", 0)

    @property
    def against(self) -> int:
        return self.counts.get("against", 0)

    @property
    def coplanar(self) -> int:
        return self.counts.get("coplanar", 0)

    def only(self, *types: str) -> bool:
        return all(k in types for k, n in self.counts.items() if n)


@dataclass(frozen=True)
class Rule:
    """One row of Table I: the task type, its features as text, and the test."""

    task_type: str
    features: str
    matches: Callable[[TaskFacts], bool]


def _screw(f: TaskFacts) -> bool:
    return f.tool_kind == "screw_driver" or f.screw_attached


#: Table I, tried in order (Screwing before Peg-In-Hole: it is a peg-in-hole with a
#: screw tool or a screw attachment). AGAINST (a shoulder face) and ALIGNED relations
#: accompanying FITS do not change the type.
RULES: tuple[Rule, ...] = (
    Rule("Screwing", "SSR = {FITS}, LDS in {line, halfline}, Tool = screw (tool or attachment)",
         lambda f: f.fits == 1 and f.lds in ("line", "halfline") and _screw(f)),
    Rule("PegInHole", "SSR = {FITS}, LDS in {line, halfline}",
         lambda f: f.fits == 1 and f.lds in ("line", "halfline")),
    Rule("PegInHoleN", "SSR = {FITS_n}, n >= 2, LDS = halfline",
         lambda f: f.fits >= 2 and f.lds == "halfline"),
    Rule("PutDown", "SSR = {AGAINST_i}, LDS = halfspace",
         lambda f: f.against >= 1 and f.only("against") and f.lds == "halfspace"),
    Rule("Alignment", "SSR = {AGAINST_i, COPLANAR_j}, LDS in {quadrant, polygon}",
         lambda f: f.against >= 1 and f.coplanar >= 1 and f.only("against", "coplanar")
         and f.lds in ("quadrant", "polygon")),
)


def plan_of(graph_or_plan: Any, rank: int = 0) -> tuple[Any, Any]:
    """(AndOrGraph, AssemblyPlan) of an AND/OR graph (its plan ``rank``) or of a plan."""
    if graph_or_plan.eClass.name == "AssemblyPlan":
        graph = graph_or_plan.eContainer()
        return graph, graph_or_plan
    if graph_or_plan.eClass.name != "AndOrGraph":
        raise TransformError(f"cannot classify a {graph_or_plan.eClass.name}; expected an AND/OR graph or a plan")
    if len(graph_or_plan.plans) <= rank:
        file, line, path = location(graph_or_plan)
        raise TransformError(f"the AND/OR graph '{graph_or_plan.name}' holds no plan "
                             f"{rank + 1}; plan the assembly first (highlap plan)", file, line, path)
    return graph_or_plan, graph_or_plan.plans[rank]



def _component_of(feature: Any) -> Any:
    return real(real(feature).eContainer())


def oriented_ssr(ssr: Any, active: Sequence[Any]) -> tuple[Any, Any]:
    """(feature of the active side, feature of the passive side) of an SSR."""
    ids = {id(real(c)) for c in active}
    if id(_component_of(ssr.featureP)) in ids:
        return ssr.featureP, ssr.featureQ
    return ssr.featureQ, ssr.featureP


def ssr_text(ssr: Any, active: Sequence[Any]) -> str:
    """``Spacer1.Shaft1 fits Sideplate1.Hole1``: the active side first, as §V-B prints it."""
    fa, fp = oriented_ssr(ssr, active)
    return f"{_component_of(fa).name}.{fa.name} {ssr.type.name} {_component_of(fp).name}.{fp.name}"


def _vector(values: Any, default: tuple[float, float, float]) -> np.ndarray:
    v = np.array(list(values) or default, dtype=float)
    n = np.linalg.norm(v)
    return v / n if n > 0 else np.array(default, dtype=float)


def _top_along(component: Any, d: np.ndarray) -> float:
    pts = world_points(component)
    return float(np.max(pts @ d)) if len(pts) else float(frames.world_matrix(component)[:3, 3] @ d)


def grasped_component(arc: Any) -> Any | None:
    """The active component the robot grasps (see the module docstring), or None."""
    d = _vector(arc.departDirection, (0.0, 0.0, 1.0))
    tooled = [c for c in arc.active.components if c.tool is not None]
    if not tooled:
        return None
    return max(tooled, key=lambda c: (float(c.mass), _top_along(c, d), -list(arc.active.components).index(c)))


def _screw_attached(arc: Any, assembly: Any) -> bool:
    active = {id(real(c)) for c in arc.active.components}
    passive = {id(real(c)) for c in arc.passive.components}
    for rel in assembly.relations:
        pair = {id(real(rel.p)), id(real(rel.q))}
        if (pair & active) and (pair & passive):
            if any(c.attachment is not None and c.attachment.name == "screw" for c in rel.contacts):
                return True
    return False


def _missing_tool(arc: Any, name: str, assembly: Any) -> TransformError:
    component = arc.active.components[0]
    file, line, path = location(real(component))
    tools = ", ".join(t.name for t in assembly.tools) or "none defined: add a Tool to the assembly"
    names = ", ".join(c.name for c in arc.active.components)
    return TransformError(
        f"robot task {name} (hyperarc {arc.number}) moves {names}, but no component of it has a tool: "
        f"set the 'tool' of the part the robot grasps to one of the assembly's tools ({tools})",
        file, line, path)


def classify(graph_or_plan: Any, *, rank: int = 0,
             diagnostics: list[Diagnostic] | None = None) -> Any:
    """The ``TaskProgram`` of a plan: one typed ``RobotTask`` per hyperarc, in order.

    ``graph_or_plan`` is an ``andor.AndOrGraph`` (its plan ``rank``, the best by
    default) or an ``andor.AssemblyPlan``. Unclassified hyperarcs are reported as
    warnings: appended to ``diagnostics`` when given, else as
    :class:`TransformWarning`. The program has no primitives yet
    (:func:`highlap_mde.transform.decompose.decompose` adds them).
    """
    mm = metamodel()
    graph, plan = plan_of(graph_or_plan, rank)
    assembly = graph.assembly
    program = mm.task.TaskProgram(name=assembly.name or graph.name, assembly=assembly, plan=plan)
    for i, arc in enumerate(plan.hyperarcs, start=1):
        name = f"RT_{i}"
        grasped = grasped_component(arc)
        if grasped is None:
            raise _missing_tool(arc, name, assembly)
        active = list(arc.active.components)
        # the grasped part first: C.c_a lists the part the tool holds, then the rest
        active.sort(key=lambda c: c is not grasped)
        task = mm.task.RobotTask(name=name, hyperarc=arc, tool=grasped.tool,
                                 localDepartSpace=arc.localDepartSpace)
        task.active.extend(active)
        task.passive.extend(list(arc.passive.components))
        task.departDirection.extend([float(v) for v in arc.departDirection])
        task.ssrs.extend(_ordered_ssrs(arc))
        counts: dict[str, int] = {}
        for ssr in arc.ssrs:
            counts[ssr.type.name] = counts.get(ssr.type.name, 0) + 1
        lds = arc.localDepartSpace.name if arc.localDepartSpace is not None else "space"
        facts = TaskFacts(counts, lds, grasped.tool.kind.name if grasped.tool.kind is not None else None,
                          _screw_attached(arc, assembly))
        rule = next((r for r in RULES if r.matches(facts)), None)
        if rule is None:
            task.type = mm.task.TaskType.Unclassified
            ssr_list = "; ".join(ssr_text(s, active) for s in task.ssrs) or "no SSR"
            task.note = (f"no rule of Table I matches SSR {{{ssr_list}}} with LDS {lds}"
                         + (f" and tool {grasped.tool.name} ({facts.tool_kind})" if facts.tool_kind else ""))
            file, line, path = location(arc)
            diag = Diagnostic(file, line, "warning", f"{name} (hyperarc {arc.number}) is unclassified: {task.note}",
                              path)
            if diagnostics is not None:
                diagnostics.append(diag)
            else:
                warnings.warn(str(diag), TransformWarning, stacklevel=2)
        else:
            task.type = mm.task.TaskType.getEEnumLiteral(rule.task_type)
            task.n = facts.fits if rule.task_type == "PegInHoleN" else 1
        program.tasks.append(task)
    return program


def _ordered_ssrs(arc: Any) -> list[Any]:
    """The hyperarc's SSRs with FITS first, then AGAINST, ALIGNED, COPLANAR (stable), as §V-B lists them."""
    order = {"fits": 0, "against": 1, "aligned": 2, "coplanar": 3}
    return sorted(arc.ssrs, key=lambda s: order.get(s.type.name, 9))
