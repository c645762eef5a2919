"""The HighLAP assembly planner (paper, section III).

``plan(assembly, options) -> andor.AndOrGraph``: contacts (given, or derived from the
symbolic spatial relations and checked against the meshes), the liaison graph, the
AND/OR graph by disassembly over connected cuts with memoised nodes, the local depart
space and a collision-free depart direction of every hyperarc, the stability of every
node with friction, the costs of the five criteria (:mod:`highlap_mde.planning.costs`),
the exact best plan (and the k best), and the number of plans.

>>> from highlap_mde.model.resource import ModelSet            # doctest: +SKIP
>>> assembly = ModelSet().load("examples/motor/motor.assembly.xmi")  # doctest: +SKIP
>>> graph = plan(assembly)                                      # doctest: +SKIP
>>> [h.active.components[0].name for h in graph.plans[0].hyperarcs]  # doctest: +SKIP
"""

from __future__ import annotations

from typing import Any

from highlap_mde.errors import PlanningError
from highlap_mde.planning.costs import CRITERIA, DEFAULT_WEIGHTS
from highlap_mde.planning.cutsets import brute_force_cuts, connected_cuts, enumerate_nodes
from highlap_mde.planning.lds import KINDS, depart_space
from highlap_mde.planning.liaison import LiaisonGraph
from highlap_mde.planning.output import dot_context, parse_plan_text, plan_blocks, resolve_plan, to_model
from highlap_mde.planning.planner import PlanOptions, PlanResult, run_planner
from highlap_mde.planning.search import all_plans, best_plan, count_plans, k_best_plans
from highlap_mde.planning.stability import classify, equilibrium

__all__ = [
    "plan",
    "plan_with_result",
    "PlanOptions",
    "PlanResult",
    "CRITERIA",
    "DEFAULT_WEIGHTS",
    "KINDS",
    "LiaisonGraph",
    "connected_cuts",
    "brute_force_cuts",
    "enumerate_nodes",
    "depart_space",
    "classify",
    "equilibrium",
    "best_plan",
    "k_best_plans",
    "count_plans",
    "all_plans",
    "to_model",
    "plan_blocks",
    "parse_plan_text",
    "resolve_plan",
    "dot_context",
]


def plan_with_result(assembly: Any, options: PlanOptions | None = None) -> tuple[Any, PlanResult]:
    """The AND/OR graph and the planner's in-memory result (timings, warnings)."""
    options = options or PlanOptions()
    if len(assembly.components) == 0:
        raise PlanningError("the assembly has no components; add at least one")
    result = run_planner(assembly, options)
    graph = to_model(result, assembly)
    return graph, result


def plan(assembly: Any, options: PlanOptions | None = None) -> Any:
    """Plan ``assembly`` (a loaded ``assembly.Assembly``) into an ``andor.AndOrGraph``."""
    return plan_with_result(assembly, options)[0]
