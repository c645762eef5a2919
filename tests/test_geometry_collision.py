"""Sweep feasibility: touching is free, tight clearance is free, interference is found."""

import numpy as np
import pytest
import trimesh

from highlap_mde.geometry.collision import SHRINK, SweepChecker, shrink_convex
from highlap_mde.geometry.convex import convex_pieces
from highlap_mde.model.metamodel import metamodel

UP, DOWN, SIDE = (0, 0, 1), (0, 0, -1), (1, 0, 0)


def box(lo, hi):
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    m = trimesh.creation.box(extents=hi - lo)
    m.apply_translation((lo + hi) / 2)
    return m


def component(name, solid, z=0.0):
    A = metamodel().assembly
    return A.Component(name=name, base=A.Frame(z=z), solid=solid)


def plate_with_hole(radius, thickness=0.01):
    A = metamodel().assembly
    solid = A.Difference()
    solid.operands.append(A.Box(sx=0.06, sy=0.06, sz=thickness))
    solid.operands.append(A.Cylinder(radius=radius, length=thickness * 1.5))
    return component("plate", solid)


def peg(radius, length=0.03, z=0.005):
    A = metamodel().assembly
    return component("peg", A.Cylinder(radius=radius, length=length), z=z)


def test_touching_blocks_separate_up_and_slide_but_do_not_pass_through():
    lower = box((0, 0, 0), (0.1, 0.1, 0.02))
    upper = box((0.02, 0.02, 0.02), (0.06, 0.06, 0.05))  # resting on the lower block
    c = SweepChecker([[lower], [upper]])
    assert not c.interpenetrates([1], [0])
    assert c.sweep_free([1], [0], UP)
    assert c.sweep_free([1], [0], SIDE)  # sliding on the touching face
    assert not c.sweep_free([1], [0], DOWN)


def test_overlap_deeper_than_shrink_is_interference():
    lower = box((0, 0, 0), (0.1, 0.1, 0.02))
    upper = box((0.02, 0.02, 0.02 - 10 * SHRINK), (0.06, 0.06, 0.05))
    c = SweepChecker([[lower], [upper]])
    assert c.interpenetrates([1], [0])
    assert not c.sweep_free([1], [0], SIDE)


def test_tight_clearance_peg_leaves_along_its_axis_only():
    hole = plate_with_hole(0.005)
    tight = peg(0.005 - 0.00005)  # 0.05 mm radial clearance
    c = SweepChecker([convex_pieces(hole), convex_pieces(tight)])
    assert not c.interpenetrates([1], [0])
    assert c.sweep_free([1], [0], UP)
    assert c.sweep_free([1], [0], DOWN)  # a through hole
    assert not c.sweep_free([1], [0], SIDE)
    assert not c.sweep_free([1], [0], (1, 0, 1))


def test_oversized_peg_interferes():
    hole = plate_with_hole(0.005)
    fat = peg(0.005 + 0.0001)  # 0.1 mm interference
    c = SweepChecker([convex_pieces(hole), convex_pieces(fat)])
    assert c.interpenetrates([1], [0])
    assert not c.sweep_free([1], [0], UP)


@pytest.mark.parametrize("gap", [0.0, 5e-5, 1e-3])
def test_random_orientations_of_touching_and_clear_pairs(gap):
    rng = np.random.default_rng(7)
    for _ in range(5):
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        if np.linalg.det(q) < 0:
            q[:, 0] *= -1
        T = np.eye(4)
        T[:3, :3] = q
        a = box((0, 0, 0), (0.05, 0.04, 0.01))
        b = box((0.01, 0.01, 0.01 + gap), (0.03, 0.03, 0.03))
        a.apply_transform(T)
        b.apply_transform(T)
        c = SweepChecker([[a], [b]])
        assert not c.interpenetrates([1], [0])
        assert c.sweep_free([1], [0], q @ np.array(UP))
        assert not c.sweep_free([1], [0], q @ np.array(DOWN))


def test_shrink_moves_facets_not_vertices():
    v = box((0, 0, 0), (0.2, 0.15, 0.01)).vertices
    s = shrink_convex(v, 1e-5)
    assert s[:, 2].min() == pytest.approx(1e-5) and s[:, 2].max() == pytest.approx(0.01 - 1e-5)
    assert s[:, 0].min() == pytest.approx(1e-5)


def test_cache_is_shared_between_halves():
    a = box((0, 0, 0), (0.1, 0.1, 0.02))
    b = box((0, 0, 0.02), (0.1, 0.1, 0.04))
    c = box((0, 0, 0.04), (0.1, 0.1, 0.06))
    chk = SweepChecker([[a], [b], [c]])
    assert chk.sweep_free([2], [0, 1], UP)
    assert chk.cached_pairs() == 2
    assert chk.sweep_free([1, 2], [0], UP)
    assert chk.cached_pairs() == 3  # only (1, 0) was new
    assert chk.sweep_free([2], [1], UP) and chk.cached_pairs() == 3
    assert not chk.sweep_free([0], [1, 2], UP) and chk.cached_pairs() == 4


@pytest.mark.parametrize("thickness", [1e-3, 2.5e-5, 1.5e-5])
def test_shrunk_piece_lies_inside_every_moved_facet_plane(thickness):
    from scipy.spatial import ConvexHull

    v = box((0, 0, 0), (0.05, 0.02, thickness)).vertices
    eq = ConvexHull(v).equations
    s = shrink_convex(v, SHRINK)
    assert np.all(s @ eq[:, :3].T + eq[:, 3] + SHRINK <= 1e-12)
    assert (len(s) == 0) == (thickness < 2 * SHRINK)  # a sliver thinner than two shrinks vanishes


def test_qhull_is_scipys_own_without_importing_scipy_spatial():
    """The sweep tests' Qhull classes load without scipy.spatial's package, and are the very
    classes that scipy.spatial then exports (the same compiled code, the same results)."""
    import subprocess
    import sys

    code = ("import sys\n"
            "from highlap_mde.geometry.qhull import classes\n"
            "hull, halfspaces = classes()\n"
            "assert 'scipy.spatial' not in sys.modules and 'scipy.linalg' not in sys.modules\n"
            "import numpy as np\n"
            "eq = hull(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])).equations\n"
            "import scipy.spatial\n"
            "assert hull is scipy.spatial.ConvexHull and halfspaces is scipy.spatial.HalfspaceIntersection\n"
            "assert eq.shape == (4, 4)\n")
    subprocess.run([sys.executable, "-c", code], check=True)
