"""Why a model has no feasible assembly plan: the failing cuts nearest the root.

When the whole product cannot be disassembled, the planner has kept, for each node,
the cuts it rejected and why (:class:`~highlap_mde.planning.planner.Rejection`).
:func:`explain_infeasible` walks from the root through the nodes that cannot be
disassembled (breadth first: nearest the root first) and turns the rejected cuts of
the first few into located diagnostics: which parts cannot be separated from which,
why (no local depart space, interpenetration, a collision along every candidate
direction with the parts hit, no stable orientation, both halves fixtured, the
hierarchy), and the model lines of the relations between the two halves.

Directions are unit vectors in the world frame of the assembled product, the
direction in which the moving half would leave (disassembly).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from highlap_mde.errors import Diagnostic
from highlap_mde.geometry.contacts import ssr_text
from highlap_mde.model.resource import location
from highlap_mde.planning.liaison import bits, popcount

__all__ = ["explain_infeasible", "MAX_NODES", "MAX_CUTS"]

#: how many of the nodes that cannot be disassembled are explained (nearest the root first)
MAX_NODES = 3
#: how many rejected cuts of one node are explained (smallest moving half first)
MAX_CUTS = 6

_AXIS_NAMES = {(1, 0, 0): "+x", (-1, 0, 0): "-x", (0, 1, 0): "+y", (0, -1, 0): "-y", (0, 0, 1): "+z",
               (0, 0, -1): "-z"}


def _direction(d: Sequence[float]) -> str:
    r = tuple(int(round(x)) for x in d)
    if r in _AXIS_NAMES and np.allclose(d, r, atol=1e-9):
        return _AXIS_NAMES[r]
    return "(" + ", ".join(f"{x:.3g}" for x in d) + ")"


def _solvable(nodes: Sequence[int], arcs: Sequence[Any]) -> set[int]:
    """The nodes that can be disassembled down to single parts (bottom up)."""
    by_parent: dict[int, list[Any]] = {}
    for a in arcs:
        by_parent.setdefault(a.parent, []).append(a)
    done: set[int] = set()
    for mask in sorted(nodes, key=popcount):
        if popcount(mask) == 1 or any(a.active in done and a.passive in done for a in by_parent.get(mask, ())):
            done.add(mask)
    return done


def _failing_nodes(root: int, nodes: Sequence[int], arcs: Sequence[Any]) -> list[int]:
    """The nodes that cannot be disassembled, reached from the root through feasible cuts, nearest first."""
    solvable = _solvable(nodes, arcs)
    children: dict[int, list[int]] = {}
    for a in arcs:
        children.setdefault(a.parent, []).extend((a.active, a.passive))
    order, seen = [root], {root}
    for node in order:
        for child in children.get(node, ()):
            if child not in solvable and child not in seen:
                seen.add(child)
                order.append(child)
    return order


def _why(ctx: Any, rejection: Any) -> str:
    moving, other = ctx.graph.label(rejection.active), ctx.graph.label(rejection.passive)
    reason = rejection.reason
    if reason == "hierarchy":
        split = [name or ctx.graph.label(g) for g, name in zip(ctx.hierarchy, ctx.hierarchy_names, strict=True)
                 if not all(ctx.allowed_by(half, g) for half in (rejection.active, rejection.passive))]
        return (f"the cut splits the subassembly {', '.join(repr(n) for n in split)} of the model's hierarchy (H): "
                f"its parts must be assembled together first")
    if reason == "fixed":
        fixed = ctx.graph.label(ctx.fixed & rejection.parent)
        return f"both halves hold a fixed part ({fixed}): neither can move"
    if reason == "point":
        return (f"moving {{{moving}}}: the contacts with {{{other}}} leave no direction of motion "
                f"(local depart space: a point)")
    if reason == "empty":
        return (f"moving {{{moving}}}: it interpenetrates {{{other}}} in the assembled pose "
                f"(local depart space: empty); check the solids and their frames")
    if reason == "unstable":
        return f"moving {{{moving}}}: a half is stable in no orientation"
    # a collision along every candidate direction: which parts each sweep hits
    hits: dict[int, list[str]] = {}
    for d in rejection.directions:
        for j in bits(rejection.passive):
            if any(not ctx.checker.pair_free(i, j, d) for i in bits(rejection.active)):
                hits.setdefault(j, []).append(_direction(d))
    hit_text = "; ".join(f"{ctx.components[j].name} along {', '.join(ds)}" for j, ds in sorted(hits.items()))
    tried = ", ".join(_direction(d) for d in rejection.directions)
    return (f"moving {{{moving}}}: its sweep collides along every candidate direction of its local depart "
            f"space ({tried}): it hits {hit_text or 'the other half'}")


def _relations_text(ctx: Any, relations: Sequence[Any]) -> str:
    parts = []
    for r in relations:
        file, line, _ = location(r)
        ssrs = ", ".join(ssr_text(s) for s in r.ssrs) or "no SSR"
        parts.append(f"line {line}: {r.p.name}-{r.q.name} ({ssrs})" if line else f"{r.p.name}-{r.q.name} ({ssrs})")
    return "; ".join(parts)


def explain_infeasible(ctx: Any, root: int, nodes: Mapping[int, Any], arcs: Sequence[Any]) -> list[Diagnostic]:
    """Located diagnostics for a plan search that did not reach the whole product.

    ``ctx`` is the planner's per-run context (its ``rejections``, liaison graph, sweep
    checker and relations), ``root`` the mask of the whole product, ``nodes`` the
    masks reached, ``arcs`` the feasible hyperarcs."""
    file, line, path = location(ctx.assembly)
    failing = _failing_nodes(root, list(nodes), arcs)
    out = [Diagnostic(file, line, "error",
                      f"no feasible assembly plan: {{{ctx.graph.label(root)}}} cannot be disassembled down to "
                      f"single parts; the failing cuts nearest the whole product follow", path)]
    for node in failing[:MAX_NODES]:
        rejections = ctx.rejections.get(node, [])
        by_cut: dict[frozenset[int], list[Any]] = {}
        for rj in rejections:
            by_cut.setdefault(frozenset((rj.active, rj.passive)), []).append(rj)
        cuts = sorted(by_cut.items(), key=lambda kv: (min(popcount(m) for m in kv[0]), sorted(kv[0])))
        if not cuts:
            feasible = [a for a in arcs if a.parent == node]
            halves = sorted({ctx.graph.label(m) for a in feasible for m in (a.active, a.passive)})
            out.append(Diagnostic(file, line, "error",
                                  f"{{{ctx.graph.label(node)}}}: every feasible cut leaves a subassembly that cannot "
                                  f"be disassembled ({'; '.join('{' + h + '}' for h in halves)})", path))
            continue
        for key, group in cuts[:MAX_CUTS]:
            a, b = sorted(key, key=lambda m: (popcount(m), m))
            if len(group) == 1:  # one role tried: name the half that would move first
                a, b = group[0].active, group[0].passive
            relations = ctx.relations_between(a, b)
            rfile, rline, rpath = location(relations[0]) if relations else (file, line, path)
            why = "; ".join(_why(ctx, rj) for rj in group)
            message = (f"cannot separate {{{ctx.graph.label(a)}}} from {{{ctx.graph.label(b)}}}"
                       + (f" (in {{{ctx.graph.label(node)}}})" if node != root else "") + f": {why}")
            if relations:
                message += f"; relations: {_relations_text(ctx, relations)}"
            out.append(Diagnostic(rfile, rline, "error", message, rpath))
        if len(cuts) > MAX_CUTS:
            out.append(Diagnostic(file, line, "error",
                                  f"{{{ctx.graph.label(node)}}}: {len(cuts) - MAX_CUTS} more rejected cut(s)", path))
    return out
