"""The HighLAP assembly planner (section III): liaison graph, cut-sets, AND/OR graph, best plan."""

from highlap_mde.planning.cutsets import connected_cuts, enumerate_nodes
from highlap_mde.planning.liaison import LiaisonGraph
from highlap_mde.planning.search import best_plan, count_plans, k_best_plans

__all__ = ["LiaisonGraph", "connected_cuts", "enumerate_nodes", "best_plan", "count_plans", "k_best_plans"]
