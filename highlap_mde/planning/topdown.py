"""The best plan without the whole AND/OR graph: top-down branch-and-bound (``--best-only``).

The full planner (:func:`~highlap_mde.planning.planner.run_planner`) evaluates every
connected cut of every reachable subassembly and then searches the finished graph.
This search starts from the whole product and expands a subassembly only when a plan
through it could still be the best: it is the top-down partitioning of Fender and
Moerkotte (MinCutBranch) with branch-and-bound on the plan cost, AO*-like over a lazily
expanded AND/OR graph, and it uses the same cut enumeration, the same local checks
(depart space, sweep, stability) and the same cost terms as the full planner, through
the same per-run caches.

``solve(S, budget)`` returns the exact minimal cost of assembling ``S`` if that cost is
at most ``budget``, else a proven lower bound above ``budget``. A cut ``(a, b)`` of ``S``
is evaluated only when its *lower bound* ``arc_lb + h(a) + h(b)`` leaves room:

* ``arc_lb`` follows from the sizes alone: the separability term
  ``(|active| - 1) / (|S| - 1)`` (the active half is the one without the fixed part, the
  smaller bound of both roles when neither holds it) and the parallelism term
  ``1 / (n - 1)`` of a sequential operation; the other terms are >= 0.
* ``h(X)`` is an admissible bound of the best plan of ``X`` (costs as in
  :mod:`highlap_mde.planning.costs`): a plan of ``X`` has ``|X| - 1`` operations, and each
  operation costs at least ``u = min(w_parallelism, w_separability) / (n - 1)`` except one
  that joins two single parts -- which yields a two-part subassembly whose node cost
  ``c_e`` is paid instead. Those pairs are disjoint edges of the liaison graph, so
  ``h(X) = u (|X| - 1) - M(X)`` where ``M(X)`` bounds a maximum-weight matching of the
  edges inside ``X`` with weights ``u - c_e > 0`` (a greedy vertex cover bounds it). The
  exact value or a proven lower bound of ``X`` replaces ``h(X)`` once known, and a
  subassembly whose stability is known adds its node cost.

With all weights >= 0 every bound is admissible, so the cost found is the minimum (to
``TIE`` = 1e-12, the tolerance with which the full search treats costs as equal). Among
the optimal operations of a node the one the full search keeps is chosen -- the largest
tie key, then the first cut -- by testing candidates in that order against the optimum,
so the best plan is the full search's best plan.
"""

from __future__ import annotations

import heapq
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from highlap_mde.planning.cutsets import connected_cuts
from highlap_mde.planning.liaison import popcount

__all__ = ["TopDown", "TopDownStats", "TIE"]

#: costs within this of each other are equal (as in :func:`~highlap_mde.planning.search.best_plan`)
TIE = 1e-12
#: slack of the budget tests: a bound must exceed a budget by this to prune
SLACK = 1e-9
#: seconds between two progress lines
PROGRESS_EVERY = 1.0


@dataclass
class TopDownStats:
    """What the search did: subassemblies expanded, cuts listed, cuts evaluated (sweeps and
    stability), cuts pruned by their bound before any evaluation."""

    expanded: int = 0
    cuts_listed: int = 0
    cuts_evaluated: int = 0
    cuts_pruned: int = 0
    seconds: float = 0.0
    #: whether the plan is proven best; else ``lower_bound`` is a proven bound of the best cost
    exact: bool = True
    lower_bound: float | None = None


class TopDown:
    """The search over one planner context (``planner._Context``)."""

    def __init__(self, ctx: Any, tie_key: Callable[[Any], Any],
                 progress: Callable[[str], None] | None = None, limit: int | None = None) -> None:
        self.ctx = ctx
        self.tie_key = tie_key
        self.limit = limit
        self.progress = progress
        self.n = len(ctx.components)
        w = ctx.weights
        self.w_sep = float(w["separability"])
        self.w_par = float(w["parallelism"])
        self.unit = min(self.w_sep, self.w_par) / (self.n - 1) if self.n > 1 else 0.0
        self.exact: dict[int, float] = {}
        self._arc_part: dict[int, float] = {}  # the exact value less the node cost
        self.lower: dict[int, float] = {}
        self._cuts: dict[int, list[tuple[float, int, int, int]]] = {}
        self._arcs: dict[tuple[int, int], Any] = {}
        self._cheap: list[tuple[int, int, float]] | None = None
        self.stats = TopDownStats()
        self._greedy_memo: dict[int, tuple[float, list[Any]] | None] = {}
        self._t0 = time.perf_counter()
        self._last = self._t0
        self.best_root: float = math.inf

    # ------------------------------------------------------------------ bounds
    def _cheap_edges(self) -> list[tuple[int, int, float]]:
        """Liaison edges whose two-part subassembly costs less than one operation: (i, j, weight)."""
        if self._cheap is None:
            out = []
            ctx = self.ctx
            for i, j in sorted(ctx.graph.edges):
                m = (1 << i) | (1 << j)
                if not ctx.allowed(m):
                    continue
                c = ctx.node_cost(m)
                if c < self.unit - 1e-15:
                    out.append((i, j, self.unit - c))
            self._cheap = out
        return self._cheap

    def _matching_bound(self, mask: int) -> float:
        """An upper bound of the maximum-weight matching of the cheap edges inside ``mask``."""
        edges = [(i, j, w) for i, j, w in self._cheap_edges() if mask >> i & 1 and mask >> j & 1]
        if not edges:
            return 0.0
        # the weights of a greedy vertex cover (each cover vertex: its heaviest edge)
        cover = 0.0
        left = edges
        while left:
            degree: dict[int, int] = {}
            for i, j, _ in left:
                degree[i] = degree.get(i, 0) + 1
                degree[j] = degree.get(j, 0) + 1
            v = max(degree, key=lambda k: (degree[k], -k))
            cover += max(w for i, j, w in left if v in (i, j))
            left = [e for e in left if v not in (e[0], e[1])]
        heaviest = max(w for _, _, w in edges)
        return min(cover, (popcount(mask) // 2) * heaviest)

    def h(self, mask: int) -> float:
        """An admissible lower bound of the best plan of ``mask`` (node cost included)."""
        if popcount(mask) == 1:
            return 0.0
        value = self.exact.get(mask)
        if value is not None:
            return value
        bound = max(0.0, self.unit * (popcount(mask) - 1) - self._matching_bound(mask))
        if mask in self.ctx._stability:  # known already: its node cost is certain
            bound += self.ctx.node_cost(mask)
        return max(bound, self.lower.get(mask, 0.0))

    def arc_lb(self, parent: int, a: int, b: int) -> float:
        """A lower bound of the cost of the hyperarc that joins ``a`` and ``b`` into ``parent``."""
        fixed = self.ctx.fixed
        if fixed & a and fixed & b:
            return math.inf
        roles = [b] if fixed & a else [a] if fixed & b else [a, b]
        n_parent = popcount(parent)
        sizes = sorted((popcount(a), popcount(b)))
        sequential = sizes[0] == 1 and sizes[1] > 1
        par = self.w_par / (self.n - 1) if sequential and self.n > 1 else 0.0
        sep = min((popcount(r) - 1) / (n_parent - 1) for r in roles) * self.w_sep
        return sep + par

    # ------------------------------------------------------------------ cuts
    def cuts(self, mask: int) -> list[tuple[float, int, int, int]]:
        """(lower bound, cut number, first half, second half) of the allowed cuts of ``mask``,
        by bound (``arc_lb + h(a) + h(b)`` as known when first listed; bounds only grow),
        then by the largest tie key the cut can have (the order the full search prefers)."""
        out = self._cuts.get(mask)
        if out is None:
            ctx = self.ctx
            fixed = ctx.fixed
            found = connected_cuts(ctx.graph, mask)
            self.stats.cuts_listed += len(found)
            ranked = []
            for k, (a, b) in enumerate(found):
                if ctx.hierarchy and not (ctx.allowed(a) and ctx.allowed(b)):
                    continue
                lb = self.arc_lb(mask, a, b)
                if math.isfinite(lb):
                    ranked.append((lb + self.h(a) + self.h(b), -_tie_bound(a, b, fixed), k, a, b))
            ranked.sort()
            out = [(bound, k, a, b) for bound, _, k, a, b in ranked]
            self._cuts[mask] = out
            self.stats.expanded += 1
            if self.limit is not None and self.stats.expanded > self.limit:
                raise _Stopped
            self._tick()
        return out

    def arc(self, parent: int, a: int, b: int) -> Any:
        key = (parent, a)
        if key not in self._arcs:
            self.stats.cuts_evaluated += 1
            self._arcs[key] = self.ctx.evaluate(parent, a, b)
        return self._arcs[key]

    def _tick(self) -> None:
        if self.progress is None:
            return
        now = time.perf_counter()
        if now - self._last >= PROGRESS_EVERY:
            self._last = now
            best = f"{self.best_root:.5f}" if math.isfinite(self.best_root) else "none yet"
            self.progress(f"planning (best only): {self.stats.expanded} subassemblies expanded, "
                          f"{self.stats.cuts_evaluated} of {self.stats.cuts_listed} cuts examined, "
                          f"best cost so far {best}")

    # ------------------------------------------------------------------ search
    def solve(self, mask: int, budget: float) -> float:
        """The best cost of ``mask`` if it is <= ``budget`` (+ slack), else a lower bound above it."""
        if popcount(mask) == 1:
            return 0.0
        value = self.exact.get(mask)
        if value is not None:
            return value
        known = self.lower.get(mask, 0.0)
        if known > budget + SLACK:
            return known
        nc = self.ctx.node_cost(mask)
        if nc > budget + SLACK:
            self.lower[mask] = max(known, nc)
            return self.lower[mask]
        limit = budget - nc
        best = math.inf
        floor = math.inf  # the least cost any cut not solved could have
        for listed, _, a, b in self.cuts(mask):
            cap = min(best - TIE, limit + SLACK)
            if listed > cap:
                floor = min(floor, listed)  # and every later cut has at least this bound
                break
            bound = self.arc_lb(mask, a, b) + self.h(a) + self.h(b)
            if bound > cap:
                floor = min(floor, bound)
                self.stats.cuts_pruned += 1
                continue
            arc = self.arc(mask, a, b)
            if arc is None:
                continue
            act, pas = arc.active, arc.passive
            ha, hp = self.h(act), self.h(pas)
            if arc.cost + ha + hp > cap:
                floor = min(floor, arc.cost + ha + hp)
                continue
            ra = self.solve(act, cap - arc.cost - hp)
            if arc.cost + ra + hp > cap:
                floor = min(floor, arc.cost + ra + hp)
                continue
            rp = self.solve(pas, cap - arc.cost - ra)
            v = arc.cost + ra + rp
            if v > cap:
                floor = min(floor, v)
                continue
            best = v
            if mask == self.ctx.graph.full:
                self.best_root = nc + best
        if best <= limit + SLACK:
            self.exact[mask] = nc + best
            self._arc_part[mask] = best
            return self.exact[mask]
        self.lower[mask] = max(known, nc + min(floor, best))
        return self.lower[mask]

    def choose(self, mask: int) -> Any:
        """The hyperarc the full search keeps at ``mask`` (its best value must be exact).

        The full search keeps, among arcs of equal cost, the one with the largest tie key
        and the first such cut otherwise: candidates are tried in that order, each
        evaluated only when its turn comes (a heap on the largest key it could have)."""
        target = self._arc_part[mask]
        fixed = self.ctx.fixed
        heap: list[tuple[float, int, int, int, bool]] = []
        for listed, k, a, b in self.cuts(mask):
            if listed > target + SLACK:
                break
            if self.arc_lb(mask, a, b) + self.h(a) + self.h(b) > target + SLACK:
                continue
            heapq.heappush(heap, (-float(_tie_bound(a, b, fixed)), k, a, b, False))
        while heap:
            neg, k, a, b, evaluated = heapq.heappop(heap)
            arc = self.arc(mask, a, b)
            if arc is None:
                continue
            if not evaluated:
                heapq.heappush(heap, (-_key(self.tie_key(arc)), k, a, b, True))
                continue
            hp = self.h(arc.passive)
            if arc.cost + self.h(arc.active) + hp > target + TIE:
                continue
            room = target + TIE - arc.cost
            ra = self.solve(arc.active, room - hp)
            if arc.cost + ra + hp > target + TIE:
                continue
            rp = self.solve(arc.passive, room - ra)
            if arc.cost + ra + rp <= target + TIE:
                return arc
        raise AssertionError("no hyperarc reaches the best cost of its node")

    def reached(self) -> list[int]:
        """The subassemblies expanded so far and the halves of their feasible cuts."""
        out = dict.fromkeys(self._cuts)
        for arc in self.feasible_arcs():
            out.setdefault(arc.active)
            out.setdefault(arc.passive)
        return list(out)

    def feasible_arcs(self) -> list[Any]:
        """The hyperarcs evaluated so far that passed every check."""
        return [a for a in self._arcs.values() if a is not None]

    def plan(self) -> tuple[float, list[Any]] | None:
        """(best cost, the arcs of the best plan, parents before children), or None when
        the product cannot be assembled. When the search reaches its ``limit`` of expanded
        subassemblies it returns the first feasible plan a greedy descent finds instead,
        with ``stats.exact`` false and ``stats.lower_bound`` the admissible bound of the
        product: the optimality gap is at most the difference."""
        root = self.ctx.graph.full
        try:
            value = self.solve(root, math.inf)
        except _Stopped:
            self.limit = None
            self.stats.exact = False
            self.stats.lower_bound = max(self.h(root), self.lower.get(root, 0.0))
            found = self._greedy(root)
            self.stats.seconds = time.perf_counter() - self._t0
            return found
        if not math.isfinite(value):
            return None
        self.stats.lower_bound = value
        arcs: list[Any] = []
        todo = [root]
        while todo:
            m = todo.pop()
            if popcount(m) == 1:
                continue
            arc = self.choose(m)
            arcs.append(arc)
            todo += [arc.passive, arc.active]
        self.stats.seconds = time.perf_counter() - self._t0
        return value, arcs

    def _greedy(self, mask: int) -> tuple[float, list[Any]] | None:
        """A feasible plan of ``mask`` (cost, arcs parents first): at each subassembly the
        cut of least bound whose halves can be assembled, depth first."""
        if popcount(mask) == 1:
            return 0.0, []
        known = self._greedy_memo.get(mask)
        if known is not None or mask in self._greedy_memo:
            return known
        self._greedy_memo[mask] = None  # on the way: no cycle (halves are smaller anyway)
        result = None
        options = []
        for _, k, a, b in self.cuts(mask):
            arc = self.arc(mask, a, b)
            if arc is not None:
                options.append((arc.cost + self.h(arc.active) + self.h(arc.passive), k, arc))
        for _, _, arc in sorted(options, key=lambda o: (o[0], o[1])):
            act = self._greedy(arc.active)
            pas = self._greedy(arc.passive) if act is not None else None
            if act is not None and pas is not None:
                result = (self.ctx.node_cost(mask) + (arc.cost + act[0] + pas[0]), [arc, *act[1], *pas[1]])
                break
        self._greedy_memo[mask] = result
        return result


class _Stopped(Exception):
    """The search expanded as many subassemblies as it was allowed."""


def _tie_bound(a: int, b: int, fixed: int) -> int:
    """The largest tie key (:func:`~highlap_mde.planning.planner._model_order`) a cut can have
    before it is evaluated: the active half is known only when one half holds the fixed part."""
    if fixed & a:
        return b.bit_length()
    if fixed & b:
        return a.bit_length()
    return max(a.bit_length(), b.bit_length())


def _key(value: Any) -> float:
    return float(value)
