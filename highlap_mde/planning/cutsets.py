"""Cut-set generation (section III-B): connected bipartitions of connected subassemblies.

A cut of a node S splits it into two halves (C', C'') that are both connected in the
liaison graph. In database terms a cut is a csg-cmp-pair, and the enumeration below
is the top-down partitioning of MinCutConservative / MinCutBranch (Fender &
Moerkotte): it grows a connected half ``C`` that contains a fixed start component
``t`` and never visits a disconnected bipartition.

The growth step adds a neighbour ``v`` of ``C``. The rest ``S \\ (C | v)`` may fall
apart into components; since the other half of any cut below this step must be
connected, it lies inside exactly one of those components ``K``, and every other
component must join ``C``. So the step branches over ``K`` and continues with
``C' = S \\ K`` -- which is itself a valid cut, because ``K`` is connected. Every
recursive call therefore emits one cut; a call spends at most one component
search per neighbour, so the work per cut is O(n) mask operations, independent of
how many disconnected bipartitions exist (the brute force below tries all
2^(|S|-1) of them). Neighbours already branched on are excluded from later
siblings (set ``X``), and ``X`` must stay inside ``K``; that makes every cut appear
exactly once (proof in the tests: counts against the closed forms).

:func:`enumerate_nodes` runs the enumeration from the whole assembly downward and
memoises nodes, so each subassembly appears once however many cuts produce it.
"""

from __future__ import annotations

import gc
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

from highlap_mde.planning.liaison import LiaisonGraph, popcount

__all__ = ["connected_cuts", "brute_force_cuts", "enumerate_nodes", "Enumeration", "Cut"]

#: seconds between two progress lines of :func:`enumerate_nodes`
PROGRESS_EVERY = 1.0

#: one growth step of :func:`connected_cuts`: (half, other half, excluded, neighbours, other connected)
_Growth = tuple[int, int, int, int, bool]


def connected_cuts(graph: LiaisonGraph, node: int, *, hub_shortcut: bool = True) -> list[tuple[int, int]]:
    """Every cut ``(C, S \\ C)`` of the connected ``node`` into two connected halves.

    Each unordered cut appears once, with the half holding the lowest component first.
    ``hub_shortcut``: when the lowest component touches every other one and those touch
    no other (a plate with its pegs, the centre of a star), list the cuts directly --
    each other component alone against the rest -- in the order the growth below would
    give them (the tests compare both).
    """
    if popcount(node) < 2:
        return []
    t = node & -node
    adj = graph.adjacency
    out: list[tuple[int, int]] = []
    if hub_shortcut:
        first = node ^ t
        if not first & ~adj[t.bit_length() - 1]:
            scan = first
            while scan:
                low = scan & -scan
                if adj[low.bit_length() - 1] & first:
                    break
                scan ^= low
            else:
                low = first & -first
                if first == low:
                    return [(t, first)]
                scan = first ^ low
                while scan:  # the growth step on the lowest one lists all the others alone...
                    k = scan & -scan
                    out.append((node ^ k, k))
                    scan ^= k
                out.append((node ^ low, low))  # ...and the next step the lowest alone
                return out

    def reach(seed: int, within: int) -> int:
        comp = frontier = seed
        if not frontier & (frontier - 1):  # one vertex: its neighbours first, often none
            frontier = adj[seed.bit_length() - 1] & within & ~comp
            comp |= frontier
        while frontier:
            new = 0
            while frontier:
                low = frontier & -frontier
                new |= adj[low.bit_length() - 1]
                frontier ^= low
            frontier = new & within & ~comp
            comp |= frontier
        return comp

    def neighbours_in(c2: int, k: int) -> int:
        # the components of k adjacent to c2, scanning the smaller of the two sides
        out_nb = 0
        if c2.bit_count() <= k.bit_count():
            scan = c2
            while scan:
                low = scan & -scan
                out_nb |= adj[low.bit_length() - 1]
                scan ^= low
            return out_nb & k
        scan = k
        while scan:
            low = scan & -scan
            if adj[low.bit_length() - 1] & c2:
                out_nb |= low
            scan ^= low
        return out_nb

    def grow(c: int, other: int, x: int, nbc: int, other_connected: bool) -> Iterator[_Growth]:
        # c: the connected half so far (holds t); other = node \ c; x: excluded from c;
        # nbc: the neighbours of c (all in other); other_connected: whether other is.
        # Yields the arguments of each deeper growth step instead of recursing (the depth
        # reaches the number of components); the loop below runs them depth-first, in the
        # order a recursion would.
        nb = nbc & ~x
        excluded = x
        while nb:
            v = nb & -nb
            nb ^= v
            rest = other & ~v
            if rest:
                vi = v.bit_length() - 1
                touching = adj[vi] & rest
                if other_connected and not touching & (touching - 1):
                    # v was a leaf of the connected other half: the rest stays connected,
                    # no search needed (x lies in it, as x is in other and not v)
                    c2 = c | v
                    out.append((c2, rest))
                    if rest & (rest - 1):  # a single component left cannot be split again
                        yield c2, rest, excluded, (nbc | adj[vi]) & rest, True
                elif excluded:
                    # the excluded components must stay together in the other half: only
                    # the component of rest that holds them can be that half
                    k = reach(excluded & -excluded, rest)
                    if not excluded & ~k:
                        c2 = node & ~k
                        out.append((c2, k))
                        if k & (k - 1):
                            yield c2, k, excluded, neighbours_in(c2, k), True
                    else:
                        # if the excluded set (with v, excluded from here on) is not
                        # connected even inside all of `other`, no later sibling can
                        # keep it in one component: stop this level
                        later = excluded | v
                        if later & ~reach(later & -later, other):
                            return
                else:
                    left = rest
                    while left:
                        k = reach(left & -left, rest)
                        left &= ~k
                        c2 = node & ~k
                        out.append((c2, k))
                        if k & (k - 1):
                            yield c2, k, excluded, neighbours_in(c2, k), True
            excluded |= v

    first = node & ~t
    connected = graph.connected(first)
    if connected:
        out.append((t, first))
    stack = [grow(t, first, 0, adj[t.bit_length() - 1] & node, connected)]
    while stack:
        step = next(stack[-1], None)
        if step is None:
            stack.pop()
        else:
            stack.append(grow(*step))
    return out


def brute_force_cuts(graph: LiaisonGraph, node: int) -> list[tuple[int, int]]:
    """The baseline: try every bipartition of ``node`` (all 2^(|S|-1) of them, subsets
    enumerated in O(1) each) and keep those with two connected halves."""
    if popcount(node) < 2:
        return []
    t = node & -node
    rest = node & ~t
    connected = graph.connected
    out = []
    sub = rest
    while True:
        a = t | sub
        b = node & ~a
        if b and connected(a) and connected(b):
            out.append((a, b))
        if not sub:
            break
        sub = (sub - 1) & rest
    return out


@dataclass(slots=True)
class Cut:
    """One accepted cut of a node: the two halves and what the acceptor returned."""

    parent: int
    first: int
    second: int
    payload: Any = None


@dataclass
class Enumeration:
    """The nodes reached from the root and the accepted cuts of each, in discovery order."""

    root: int
    nodes: list[int] = field(default_factory=list)
    cuts: dict[int, list[Cut]] = field(default_factory=dict)
    examined: int = 0

    @property
    def hyperarc_count(self) -> int:
        return sum(len(v) for v in self.cuts.values())


def enumerate_nodes(
    graph: LiaisonGraph,
    root: int | None = None,
    accept: Callable[[int, int, int], Any] | None = None,
    allowed: Callable[[int], bool] | None = None,
    cuts: Callable[[LiaisonGraph, int], list[tuple[int, int]]] = connected_cuts,
    progress: Callable[[str], None] | None = None,
) -> Enumeration:
    """The AND/OR graph skeleton by disassembly from ``root`` (default: the whole assembly).

    ``allowed(mask)`` is the global constraint on nodes (the hierarchy H);
    ``accept(parent, first, second)`` the local constraints on a cut: it returns
    ``None`` to reject the cut, anything else is kept as the cut's payload.
    Both halves of an accepted cut become nodes (memoised by mask).
    """
    # without an acceptor the enumeration makes integers, tuples and cuts only, no
    # reference cycle: the cyclic garbage collector would walk the growing graph again and
    # again (half of the time of the 16-part star's 245,760 cuts), so it waits meanwhile
    paused = accept is None and allowed is None and gc.isenabled()
    if paused:
        gc.disable()
    try:
        return _enumerate(graph, root, accept, allowed, cuts, progress)
    finally:
        if paused:
            gc.enable()


def _enumerate(graph: LiaisonGraph, root: int | None, accept: Callable[[int, int, int], Any] | None,
               allowed: Callable[[int], bool] | None, cuts: Callable[[LiaisonGraph, int], list[tuple[int, int]]],
               progress: Callable[[str], None] | None) -> Enumeration:
    root = graph.full if root is None else root
    if not graph.connected(root):
        raise ValueError("the root subassembly is not connected in the liaison graph")
    result = Enumeration(root=root)
    seen = {root}
    queue = [root]
    result.nodes = queue  # grows as nodes are found
    head = 0
    last = time.perf_counter()
    while head < len(queue):
        node = queue[head]
        head += 1
        found = cuts(graph, node)
        result.examined += len(found)
        if accept is None and allowed is None:  # connectivity only: every connected cut is kept
            kept = found
            accepted = [Cut(node, a, b, True) for a, b in found]
        else:
            kept, accepted = [], []
            for a, b in found:
                if allowed is not None and not (allowed(a) and allowed(b)):
                    continue
                payload = accept(node, a, b) if accept is not None else True
                if payload is not None:
                    kept.append((a, b))
                    accepted.append(Cut(node, a, b, payload))
        for a, b in kept:
            if a not in seen:
                seen.add(a)
                queue.append(a)
            if b not in seen:
                seen.add(b)
                queue.append(b)
        result.cuts[node] = accepted
        if progress is not None and time.perf_counter() - last >= PROGRESS_EVERY:
            last = time.perf_counter()
            progress(f"planning (full graph): {head} of {len(queue)} nodes expanded, {result.examined} cuts "
                     f"examined, {result.hyperarc_count} feasible, best cost not known before the end")
    return result
