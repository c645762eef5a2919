"""Connected-cut enumeration and plan counting against the closed forms (section III-B)."""

import math
import random

import pytest

from highlap_mde.planning.cutsets import brute_force_cuts, connected_cuts, enumerate_nodes
from highlap_mde.planning.liaison import LiaisonGraph
from highlap_mde.planning.search import Arc, count_plans


def chain(n):
    return LiaisonGraph(n, [(i, i + 1) for i in range(n - 1)])


def cycle(n):
    return LiaisonGraph(n, [(i, (i + 1) % n) for i in range(n)])


def star(n):
    return LiaisonGraph(n, [(0, i) for i in range(1, n)])


def complete(n):
    return LiaisonGraph(n, [(i, j) for i in range(n) for j in range(i + 1, n)])


def grid(n):
    k = n // 2
    edges = [(i, i + 1) for i in range(k - 1)] + [(k + i, k + i + 1) for i in range(k - 1)]
    edges += [(i, k + i) for i in range(k)]
    return LiaisonGraph(2 * k, edges)


def counts(graph):
    e = enumerate_nodes(graph)
    arcs = [Arc(c.parent, c.first, c.second) for cuts in e.cuts.values() for c in cuts]
    return len(e.nodes), len(arcs), count_plans(arcs, e.root)


def catalan(n):
    return math.comb(2 * n, n) // (n + 1)


def double_factorial(n):
    return math.prod(range(n, 0, -2)) if n > 0 else 1


@pytest.mark.parametrize("n", range(1, 13))
def test_chain_closed_forms(n):
    nodes, arcs, plans = counts(chain(n))
    assert nodes == n * (n + 1) // 2
    assert arcs == (n**3 - n) // 6
    assert plans == catalan(n - 1)


@pytest.mark.parametrize("n", range(1, 12))
def test_complete_closed_forms(n):
    nodes, arcs, plans = counts(complete(n))
    assert nodes == 2**n - 1
    assert arcs == (3**n - 2 ** (n + 1) + 1) // 2
    assert plans == double_factorial(2 * n - 3)


@pytest.mark.parametrize("n", range(2, 14))
def test_star_closed_forms(n):
    nodes, arcs, plans = counts(star(n))
    assert nodes == 2 ** (n - 1) + (n - 1)
    assert arcs == (n - 1) * 2 ** (n - 2)
    assert plans == math.factorial(n - 1)


@pytest.mark.parametrize("n", range(3, 13))
def test_cycle_closed_forms(n):
    nodes, arcs, plans = counts(cycle(n))
    assert nodes == n * (n - 1) + 1
    assert arcs == n * (n - 1) ** 2 // 2
    # the root splits into two paths of k and n-k parts, each a chain
    expected = sum(catalan(k - 1) * catalan(n - k - 1) for k in range(1, n)) * n // 2
    assert plans == expected


def random_graph(n, p, rng):
    while True:
        edges = [(i, j) for i in range(n) for j in range(i + 1, n) if rng.random() < p]
        g = LiaisonGraph(n, edges)
        if g.connected(g.full):
            return g


@pytest.mark.parametrize("seed", range(25))
def test_cuts_equal_brute_force_on_random_graphs(seed):
    rng = random.Random(seed)
    g = random_graph(rng.randint(2, 9), rng.choice([0.25, 0.4, 0.6]), rng)
    for mask in range(1, 1 << g.n):
        if not g.connected(mask):
            continue
        fast = list(connected_cuts(g, mask))
        assert len(fast) == len(set(fast)), "a cut was produced twice"
        assert {frozenset(c) for c in fast} == {frozenset(c) for c in brute_force_cuts(g, mask)}
        for a, b in fast:
            assert a | b == mask and not a & b and g.connected(a) and g.connected(b)


def test_grid_matches_brute_force_enumeration():
    g = grid(8)
    fast = enumerate_nodes(g)
    slow = enumerate_nodes(g, cuts=brute_force_cuts)
    assert sorted(fast.nodes) == sorted(slow.nodes)
    assert fast.hyperarc_count == slow.hyperarc_count


def test_accept_and_allowed_filter_nodes():
    g = chain(4)
    # hierarchy-like constraint: {0, 1} must stay together or apart as a whole
    group = 0b0011

    def allowed(m):
        return not (m & group) or (m & group) == group or not (m & ~group)

    e = enumerate_nodes(g, allowed=allowed)
    assert 0b0010 | 0b0100 not in e.nodes
    assert group in e.nodes
    rejected = enumerate_nodes(g, accept=lambda s, a, b: None)
    assert rejected.nodes == [g.full] and rejected.hyperarc_count == 0


def test_disconnected_root_is_refused():
    with pytest.raises(ValueError):
        enumerate_nodes(LiaisonGraph(3, [(0, 1)]))


def test_deep_growth_needs_no_recursion_limit():
    # growing a half along a chain goes one step deeper per part; 3000 parts are
    # three times Python's default recursion limit, which importing the planner
    # leaves as it was
    import subprocess
    import sys

    code = ("import sys; limit = sys.getrecursionlimit(); import highlap_mde.planning; "
            "assert sys.getrecursionlimit() == limit, sys.getrecursionlimit()")
    subprocess.run([sys.executable, "-c", code], check=True)
    n = 3000
    cuts = connected_cuts(chain(n), (1 << n) - 1)
    assert len(cuts) == n - 1
    assert cuts == sorted(cuts, key=lambda c: c[0].bit_count())  # grown one part at a time


def test_hub_shortcut_lists_the_cuts_of_the_growth_in_its_order():
    """A node whose lowest component touches all others, which touch no other (a plate and
    its pegs), gets its cuts without the growth: the same cuts in the same order."""
    rng = random.Random(3)
    checked = 0
    for _ in range(150):
        n = rng.randint(2, 9)
        hub = rng.randrange(n)
        edges = [(hub, j) for j in range(n) if j != hub]
        for _ in range(rng.choice([0, 0, 1, 3])):
            edges.append(tuple(rng.sample(range(n), 2)))
        g = LiaisonGraph(n, edges)
        for node in range(1, 1 << n):
            if g.connected(node):
                assert connected_cuts(g, node) == connected_cuts(g, node, hub_shortcut=False)
                checked += 1
    assert checked > 5000
