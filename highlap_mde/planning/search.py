"""Search of the AND/OR graph (section III-D): best plan, k best plans, plan count.

A plan is an AND tree: from the root, one hyperarc per internal node, down to the
single parts. Its cost is the sum of the costs of its nodes and of its hyperarcs.
Every hyperarc's children are strictly smaller than its parent, so the graph is
acyclic and the minimal-cost tree follows exactly by dynamic programming over the
nodes in order of size: ``best(S) = cost(S) + min over arcs (arc + best(a) + best(p))``
(no greedy step, no heuristic). The number of distinct plans is the same recursion
with sum and product; the k best trees merge the children's k best lists lazily.

The functions work on any arc objects with ``parent``, ``active``, ``passive`` (masks)
and ``cost`` attributes, so the tests compare them with exhaustive enumeration.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from highlap_mde.planning.liaison import popcount

__all__ = ["ArcLike", "Arc", "TreePlan", "best_plan", "k_best_plans", "count_plans", "all_plans", "execution_order"]


class ArcLike(Protocol):
    parent: int
    active: int
    passive: int
    cost: float


@dataclass
class Arc:
    """A plain hyperarc: parent, active and passive masks, its cost and any payload."""

    parent: int
    active: int
    passive: int
    cost: float = 0.0
    payload: Any = None


@dataclass
class TreePlan:
    """One AND tree: its total cost and its arcs in execution order."""

    cost: float
    arcs: list[Any]


def _by_parent(arcs: Sequence[ArcLike]) -> dict[int, list[ArcLike]]:
    out: dict[int, list[ArcLike]] = {}
    for arc in arcs:
        out.setdefault(arc.parent, []).append(arc)
    return out


def _order(nodes: Mapping[int, float]) -> list[int]:
    return sorted(nodes, key=lambda m: (popcount(m), m))


def execution_order(choice: Mapping[int, Any], root: int) -> list[Any]:
    """The arcs of a tree in execution order: the passive subtree first, then the active
    subtree, then the operation that joins them (a post-order walk)."""
    out: list[Any] = []
    stack: list[tuple[int, bool]] = [(root, False)]
    while stack:
        node, expanded = stack.pop()
        arc = choice.get(node)
        if arc is None:
            continue
        if expanded:
            out.append(arc)
            continue
        stack.append((node, True))
        stack.append((arc.active, False))
        stack.append((arc.passive, False))
    return out


def best_plan(node_cost: Mapping[int, float], arcs: Sequence[ArcLike], root: int,
              tie_key: Callable[[Any], Any] | None = None) -> TreePlan | None:
    """The minimal-cost AND tree from ``root``, or ``None`` if the root cannot be assembled.

    ``node_cost`` holds every node (single parts included; missing nodes cost 0).
    Among arcs of one node whose subtrees cost the same (within 1e-12), the one with
    the largest ``tie_key`` is kept (default: the first found).
    """
    by_parent = _by_parent(arcs)
    nodes = dict(node_cost)
    for arc in arcs:
        for m in (arc.parent, arc.active, arc.passive):
            nodes.setdefault(m, 0.0)
    best: dict[int, float] = {}
    choice: dict[int, ArcLike] = {}
    for m in _order(nodes):
        if popcount(m) == 1:
            best[m] = nodes[m]
            continue
        value = math.inf
        for arc in by_parent.get(m, ()):
            v = arc.cost + best.get(arc.active, math.inf) + best.get(arc.passive, math.inf)
            if v < value - 1e-12:
                value, choice[m] = v, arc
            elif tie_key is not None and math.isfinite(v) and abs(v - value) <= 1e-12 \
                    and tie_key(arc) > tie_key(choice[m]):
                choice[m] = arc
        best[m] = nodes[m] + value
    if not math.isfinite(best.get(root, math.inf)):
        return None
    return TreePlan(best[root], execution_order(choice, root))


def count_plans(arcs: Sequence[ArcLike], root: int) -> int:
    """The number of distinct AND trees from ``root`` (exact, arbitrary precision)."""
    by_parent = _by_parent(arcs)
    nodes = {root}
    for arc in arcs:
        nodes.update((arc.parent, arc.active, arc.passive))
    count: dict[int, int] = {}
    for m in sorted(nodes, key=lambda x: (popcount(x), x)):
        if popcount(m) == 1:
            count[m] = 1
        else:
            count[m] = sum(count.get(a.active, 0) * count.get(a.passive, 0) for a in by_parent.get(m, ()))
    return count.get(root, 0)


def k_best_plans(node_cost: Mapping[int, float], arcs: Sequence[ArcLike], root: int, k: int) -> list[TreePlan]:
    """The ``k`` cheapest distinct AND trees from ``root``, cheapest first."""
    if k < 1:
        return []
    by_parent = _by_parent(arcs)
    nodes = dict(node_cost)
    for arc in arcs:
        for m in (arc.parent, arc.active, arc.passive):
            nodes.setdefault(m, 0.0)
    # kb[m]: sorted list of (cost, arc, rank in active's list, rank in passive's list)
    kb: dict[int, list[tuple[float, Any, int, int]]] = {}
    for m in _order(nodes):
        if popcount(m) == 1:
            kb[m] = [(nodes[m], None, 0, 0)]
            continue
        heap: list[tuple[float, int, int, int, int]] = []
        arcs_here = by_parent.get(m, [])
        for idx, arc in enumerate(arcs_here):
            la, lp = kb.get(arc.active, []), kb.get(arc.passive, [])
            if la and lp:
                heapq.heappush(heap, (arc.cost + la[0][0] + lp[0][0], idx, 0, 0, idx))
        out: list[tuple[float, Any, int, int]] = []
        seen: set[tuple[int, int, int]] = set()
        while heap and len(out) < k:
            cost, _, i, j, idx = heapq.heappop(heap)
            arc = arcs_here[idx]
            out.append((nodes[m] + cost, arc, i, j))
            la, lp = kb[arc.active], kb[arc.passive]
            for ni, nj in ((i + 1, j), (i, j + 1)):
                if ni < len(la) and nj < len(lp) and (idx, ni, nj) not in seen:
                    seen.add((idx, ni, nj))
                    heapq.heappush(heap, (arc.cost + la[ni][0] + lp[nj][0], idx, ni, nj, idx))
        kb[m] = out

    def expand(root_rank: int) -> dict[int, Any]:
        # the chosen arc of every node of the tree of that rank (a stack, not a recursion:
        # the depth reaches the number of parts)
        choice: dict[int, Any] = {}
        todo = [(root, root_rank)]
        while todo:
            m, rank = todo.pop()
            _, arc, i, j = kb[m][rank]
            if arc is not None:
                choice[m] = arc
                todo += ((arc.passive, j), (arc.active, i))
        return choice

    plans = []
    for rank in range(len(kb.get(root, []))):
        choice = expand(rank)
        plans.append(TreePlan(kb[root][rank][0], execution_order(choice, root)))
    return plans


def all_plans(node_cost: Mapping[int, float], arcs: Sequence[ArcLike], root: int) -> Iterator[TreePlan]:
    """Every AND tree from ``root`` with its cost (exhaustive; for small graphs and tests)."""
    by_parent = _by_parent(arcs)

    def trees(m: int) -> Iterator[tuple[float, dict[int, Any]]]:
        if popcount(m) == 1:
            yield node_cost.get(m, 0.0), {}
            return
        for arc in by_parent.get(m, ()):
            for ca, ta in trees(arc.active):
                for cp, tp in trees(arc.passive):
                    choice = {**ta, **tp, m: arc}
                    yield node_cost.get(m, 0.0) + arc.cost + ca + cp, choice

    for cost, choice in trees(root):
        yield TreePlan(cost, execution_order(choice, root))
