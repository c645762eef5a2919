"""Stability with friction (section III-C): the four reference cases and the LP itself."""

import math

import numpy as np
import pytest

from highlap_mde.planning.stability import DIRECTIONS, Body, ContactPoint, classify, equilibrium

G = 9.81


def square(z, half, normal, p, q, mu, attached=False, cx=0.0):
    return [ContactPoint(p, q, (cx + sx * half, sy * half, z), normal, mu, attached)
            for sx in (-1, 1) for sy in (-1, 1)]


def block_on_plate(mu=0.3, attached=False):
    bodies = [Body("plate", 1.0, (0, 0, -0.005)), Body("block", 0.1, (0, 0, 0.01))]
    return bodies, square(0.0, 0.01, (0, 0, 1), 0, 1, mu, attached)


def test_block_resting_on_plate_is_partial():
    r = classify(*block_on_plate())
    assert r.kind == "PARTIAL"
    stable = [tuple(np.round(d, 6)) for d, _ in r.stable]
    assert stable == [(0.0, 0.0, -1.0)]  # 45 degrees exceeds the friction angle of mu = 0.3
    d, force = r.stable[r.preferred]
    assert np.allclose(d, (0, 0, -1))
    assert force == pytest.approx(0.1 * G / 4, rel=1e-6)  # the weight shared by four corners


def test_block_with_high_friction_holds_at_45_degrees():
    r = classify(*block_on_plate(mu=1.2))
    # straight down and the four 45-degree edges; the corners need tan = sqrt(2) > 1.2
    assert r.kind == "PARTIAL" and len(r.stable) == 5


def test_glued_block_is_total():
    r = classify(*block_on_plate(attached=True))
    assert r.kind == "TOTAL" and len(r.stable) == len(DIRECTIONS)


def peg_in_blind_hole(k=8, r=0.004, depth=0.01):
    bodies = [Body("plate", 1.0, (0, 0, -0.01)), Body("peg", 0.05, (0, 0, 0.0))]
    contacts = []
    for z in (-depth, 0.0):
        for i in range(k):
            a = 2 * math.pi * i / k
            radial = (math.cos(a), math.sin(a), 0.0)
            # the plate (p) pushes the peg (q) inward; a clearance fit: frictionless
            contacts.append(ContactPoint(0, 1, (r * radial[0], r * radial[1], z), tuple(-c for c in radial), 0.0))
    contacts += square(-depth, r * 0.7, (0, 0, 1), 0, 1, 0.3)  # the bottom of the hole
    return bodies, contacts


def test_peg_standing_in_blind_hole_is_partial():
    bodies, contacts = peg_in_blind_hole()
    r = classify(bodies, contacts)
    assert r.kind == "PARTIAL"
    dirs = {tuple(np.round(d, 6)) for d, _ in r.stable}
    assert (0.0, 0.0, -1.0) in dirs and (1.0, 0.0, 0.0) in dirs
    assert (0.0, 0.0, 1.0) not in dirs  # it falls out upside down
    assert len(r.stable) == 17  # every direction without an upward component


def test_cantilever_without_friction_on_a_slope_is_not_stable():
    # a beam resting on a support under its left end only; its centre of mass overhangs
    bodies = [Body("support", 5.0, (0, 0, -0.05)), Body("beam", 0.2, (0.2, 0, 0.01))]
    contacts = square(0.0, 0.02, (0, 0, 1), 0, 1, 0.0)
    slope = math.radians(20)
    g = (G * math.sin(slope), 0.0, -G * math.cos(slope))
    assert not equilibrium(bodies, contacts, g, held=0).stable
    assert classify(bodies, contacts).kind == "NONE"
    # the same beam centred over the support stands level, but not on the slope
    centred = [Body("support", 5.0, (0, 0, -0.05)), Body("beam", 0.2, (0.0, 0, 0.01))]
    assert equilibrium(centred, contacts, (0, 0, -G), held=0).stable
    assert not equilibrium(centred, contacts, g, held=0).stable


def test_single_part_is_total():
    assert classify([Body("a", 1.0, (0, 0, 0))], []).kind == "TOTAL"


def test_forces_balance_the_weight():
    bodies, contacts = block_on_plate()
    eq = equilibrium(bodies, contacts, (0, 0, -G), held=0)
    assert eq.stable
    assert np.allclose(eq.forces.sum(axis=0), (0, 0, 0.1 * G), atol=1e-9)


def test_held_body_defaults_to_heaviest():
    bodies, contacts = block_on_plate()
    # holding the block instead of the plate: the plate hangs below it and falls
    assert not equilibrium(bodies, contacts, (0, 0, -G), held=1).stable
    assert equilibrium(bodies, contacts, (0, 0, G), held=1).stable


def random_stack(seed):
    """A few boxes stacked on a held plate, some glued, random friction and offsets."""
    rng = np.random.default_rng(seed)
    k = int(rng.integers(2, 5))
    bodies = [Body("plate", 2.0, (0, 0, -0.005))]
    contacts = []
    for i in range(1, k):
        x = float(rng.uniform(-0.01, 0.01))
        bodies.append(Body(f"b{i}", float(rng.uniform(0.05, 0.5)), (x + float(rng.uniform(-0.02, 0.02)), 0, 0.01 * i)))
        mu = float(rng.choice([0.0, 0.2, 0.6, 1.5]))
        contacts += square(0.01 * (i - 1), 0.01, (0, 0, 1), i - 1, i, mu, bool(rng.random() < 0.2), cx=x)
        if rng.random() < 0.5:  # a side wall on the plate
            contacts += [ContactPoint(0, i, (x + 0.01, 0, 0.01 * i - 0.005), (-1, 0, 0), mu)]
    return bodies, contacts


@pytest.mark.parametrize("seed", range(12))
def test_cone_shortcuts_agree_with_one_programme_per_direction(seed):
    from highlap_mde.planning import stability

    bodies, contacts = random_stack(seed)
    fast = classify(bodies, contacts, held=0)
    slow = classify(bodies, contacts, held=0, exhaustive=True)
    assert [tuple(np.round(d, 9)) for d, _ in fast.stable] == [tuple(np.round(d, 9)) for d, _ in slow.stable]
    if stability.DIRECT:
        stability.DIRECT = False
        try:
            ref = classify(bodies, contacts, held=0)
        finally:
            stability.DIRECT = True
        assert [tuple(np.round(d, 9)) for d, _ in ref.stable] == [tuple(np.round(d, 9)) for d, _ in fast.stable]


def test_solve_count_belongs_to_the_call():
    # no module-level counter: each classification reports its own programmes
    bodies, contacts = peg_in_blind_hole()
    first = classify(bodies, contacts)
    second = classify(bodies, contacts)
    exhaustive = classify(bodies, contacts, exhaustive=True)
    assert first.solves == second.solves > 0
    assert exhaustive.solves == len(DIRECTIONS)  # one min-max programme per direction, no certificates
    assert first.solves < exhaustive.solves  # the cone shortcuts save programmes


def test_compressed_columns_are_scipys() -> None:
    """The kept HiGHS models get the arrays ``scipy.sparse.csc_matrix`` makes."""
    import numpy as np
    import scipy.sparse as sp

    from highlap_mde.planning.stability import _csc

    rng = np.random.default_rng(1)
    for _ in range(30):
        A = rng.normal(size=(int(rng.integers(1, 30)), int(rng.integers(1, 40))))
        A[rng.random(A.shape) < 0.7] = 0.0
        M = sp.csc_matrix(A)
        start, index, value = _csc(A)
        assert np.array_equal(M.indptr, start) and np.array_equal(M.indices, index) and np.array_equal(M.data, value)
    start, index, value = _csc(np.zeros((3, 4)))
    assert list(start) == [0] * 5 and len(index) == len(value) == 0
