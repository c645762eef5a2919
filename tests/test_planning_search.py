"""Best plan, k best plans and plan count against exhaustive enumeration (section III-D)."""

import random

import pytest

from highlap_mde.planning.cutsets import enumerate_nodes
from highlap_mde.planning.liaison import LiaisonGraph, popcount
from highlap_mde.planning.search import Arc, all_plans, best_plan, count_plans, execution_order, k_best_plans


def random_instance(seed):
    rng = random.Random(seed)
    n = rng.randint(3, 7)
    while True:
        edges = [(i, j) for i in range(n) for j in range(i + 1, n) if rng.random() < 0.5]
        g = LiaisonGraph(n, edges)
        if g.connected(g.full):
            break
    # drop some cuts, as geometric feasibility would
    e = enumerate_nodes(g, accept=lambda s, a, b: None if rng.random() < 0.2 else True)
    arcs = []
    for cuts in e.cuts.values():
        for c in cuts:
            a, p = (c.first, c.second) if rng.random() < 0.5 else (c.second, c.first)
            arcs.append(Arc(c.parent, a, p, round(rng.random(), 3)))
    node_cost = {m: (0.0 if popcount(m) == 1 else round(rng.random(), 3)) for m in e.nodes}
    return e.root, node_cost, arcs


@pytest.mark.parametrize("seed", range(40))
def test_best_plan_equals_exhaustive_minimum(seed):
    root, node_cost, arcs = random_instance(seed)
    plans = list(all_plans(node_cost, arcs, root))
    assert count_plans(arcs, root) == len(plans)
    best = best_plan(node_cost, arcs, root)
    if not plans:
        assert best is None
        return
    assert best is not None
    assert best.cost == pytest.approx(min(p.cost for p in plans))
    # the returned tree really costs what it says
    recomputed = sum(a.cost + node_cost[a.parent] for a in best.arcs)
    assert recomputed == pytest.approx(best.cost)


@pytest.mark.parametrize("seed", range(20))
def test_k_best_equals_sorted_exhaustive(seed):
    root, node_cost, arcs = random_instance(seed)
    costs = sorted(p.cost for p in all_plans(node_cost, arcs, root))
    k = 7
    got = k_best_plans(node_cost, arcs, root, k)
    assert [round(p.cost, 9) for p in got] == [round(c, 9) for c in costs[:k]]
    trees = {frozenset(id(a) for a in p.arcs) for p in got}
    assert len(trees) == len(got), "k best plans must be distinct trees"


def test_execution_order_puts_children_first():
    # ((0 + 1) + 2): the operation joining 0 and 1 comes first
    inner = Arc(0b011, 0b001, 0b010)
    outer = Arc(0b111, 0b100, 0b011)
    order = execution_order({0b111: outer, 0b011: inner}, 0b111)
    assert order == [inner, outer]


def test_unassemblable_root_has_no_plan():
    arcs = [Arc(0b111, 0b001, 0b110)]  # the node 0b110 has no arc
    assert best_plan({}, arcs, 0b111) is None
    assert count_plans(arcs, 0b111) == 0


def test_ties_are_broken_by_the_key():
    a1 = Arc(0b111, 0b001, 0b110, 1.0)
    a2 = Arc(0b111, 0b100, 0b011, 1.0)
    inner1 = Arc(0b110, 0b010, 0b100, 0.0)
    inner2 = Arc(0b011, 0b010, 0b001, 0.0)
    arcs = [a1, a2, inner1, inner2]
    assert best_plan({}, arcs, 0b111).arcs[-1] is a1
    assert best_plan({}, arcs, 0b111, tie_key=lambda a: a.active).arcs[-1] is a2


def test_k_best_expands_deep_trees():
    # a tree that takes one part off at a time is as deep as the assembly has parts
    n = 3000
    arcs = [Arc((1 << (i + 1)) - 1, 1 << i, (1 << i) - 1, 1.0) for i in range(1, n)]
    plans = k_best_plans({}, arcs, (1 << n) - 1, 2)
    assert len(plans) == 1 and len(plans[0].arcs) == n - 1
    assert plans[0].cost == pytest.approx(n - 1)
    assert [a.active for a in plans[0].arcs] == [1 << i for i in range(1, n)]  # innermost first
