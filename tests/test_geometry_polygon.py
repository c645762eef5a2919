"""Convex polygons and perpendicular bases (highlap_mde.geometry.polygon)."""

from __future__ import annotations

import doctest
import math

import numpy as np
import pytest

from highlap_mde.geometry import polygon
from highlap_mde.geometry.polygon import (
    clip_convex,
    clip_half_plane,
    convex_hull,
    hull_area,
    orthonormal_to,
    perpendicular_basis,
    signed_area,
)

SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])


def test_hull_is_counter_clockwise_without_inner_collinear_or_repeated_points() -> None:
    pts = np.array([[0.5, 0.5], [1, 1], [0, 0], [1, 0], [0.5, 0], [0, 1], [1, 1 + 1e-14], [0.25, 0.75]])
    h = convex_hull(pts)
    assert sorted(map(tuple, h.tolist())) == [(0.0, 0.0), (0.0, 1.0), (1.0, 0.0), (1.0, 1.0)]
    assert signed_area(h) == pytest.approx(1.0)
    assert hull_area(pts) == pytest.approx(1.0)


def test_hull_of_fewer_than_three_points() -> None:
    assert convex_hull(np.zeros((0, 2))).shape == (0, 2)
    assert convex_hull(np.array([[1.0, 2.0], [1.0, 2.0]])).tolist() == [[1.0, 2.0]]
    assert hull_area(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]])) == 0.0


def test_signed_area_sign_follows_orientation() -> None:
    assert signed_area(SQUARE) == pytest.approx(1.0)
    assert signed_area(SQUARE[::-1]) == pytest.approx(-1.0)
    assert signed_area(SQUARE[:2]) == 0.0


def test_clip_half_plane() -> None:
    n = np.array([1.0, 0.0])
    assert clip_half_plane(SQUARE, n, np.array([-1.0, 0.0])) is SQUARE  # wholly inside
    assert clip_half_plane(SQUARE, n, np.array([2.0, 0.0])).shape == (0, 2)  # wholly outside
    half = clip_half_plane(SQUARE, n, np.array([0.25, 0.0]))
    assert signed_area(half) == pytest.approx(0.75)  # still counter-clockwise
    assert min(half[:, 0]) == pytest.approx(0.25)
    # the line touches the square along its right edge: a degenerate rest, no area
    edge = clip_half_plane(SQUARE, n, np.array([1.0, 0.0]))
    assert len(edge) >= 2 and signed_area(edge) == pytest.approx(0.0)
    assert np.allclose(edge[:, 0], 1.0)
    # slack: a vertex a hair outside still counts as inside, new vertices lie on the line
    almost = clip_half_plane(SQUARE, n, np.array([1.0 + 1e-13, 0.0]), slack=1e-12)
    assert np.allclose(almost[:, 0], 1.0)


def test_clip_convex_overlap_disjoint_and_orientation() -> None:
    other = SQUARE + 0.5
    overlap = clip_convex(SQUARE, other[::-1])  # either orientation in, counter-clockwise out
    assert signed_area(overlap) == pytest.approx(0.25)
    assert np.allclose(sorted(map(tuple, convex_hull(overlap).tolist())),
                       [(0.5, 0.5), (0.5, 1.0), (1.0, 0.5), (1.0, 1.0)])
    assert clip_convex(SQUARE, SQUARE + 3.0).shape == (0, 2)
    # a triangle wholly inside comes back whole
    tri = np.array([[0.2, 0.2], [0.8, 0.2], [0.5, 0.8]])
    assert np.allclose(clip_convex(tri, SQUARE), tri)


def test_clip_convex_of_touching_outlines_is_their_common_edge() -> None:
    right = SQUARE + np.array([1.0, 0.0])
    common = clip_convex(SQUARE, right)
    assert len(common) >= 2 and signed_area(common) == pytest.approx(0.0)
    assert np.allclose(common[:, 0], 1.0)


def test_clip_convex_agrees_with_a_reference_on_random_polygons() -> None:
    rng = np.random.default_rng(3)
    for _ in range(50):
        a = convex_hull(rng.uniform(-1, 1, (8, 2)))
        b = convex_hull(rng.uniform(-1, 1, (8, 2)) + rng.uniform(-1, 1, 2))
        got = clip_convex(a, b)
        # reference area by Monte Carlo is too loose; the intersection's vertices must lie
        # in both polygons and contain every vertex of either that lies in the other
        for poly in (a, b):
            for p in got:
                assert _inside(p, poly, 1e-9)
        inner = [p for p in a if _inside(p, b, 0.0)] + [p for p in b if _inside(p, a, 0.0)]
        if len(got):
            for p in inner:
                assert _inside(p, got, 1e-9)


def _inside(p: np.ndarray, poly: np.ndarray, tol: float) -> bool:
    if len(poly) < 3:
        return False
    e = np.roll(poly, -1, axis=0) - poly
    return bool(np.all(e[:, 0] * (p[1] - poly[:, 1]) - e[:, 1] * (p[0] - poly[:, 0]) >= -tol))


@pytest.mark.parametrize("d", [(0, 0, 1), (1, 0, 0), (0, -1, 0), (1, 1, 1), (0.95, 0.1, 0.3), (-0.2, 0.9, -0.4)])
def test_perpendicular_basis_is_right_handed_and_vectorised(d: tuple[float, float, float]) -> None:
    dv = np.array(d, float) / np.linalg.norm(d)
    u, v = perpendicular_basis(dv)
    R = np.column_stack([u, v, dv])
    assert np.allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    us, vs = perpendicular_basis(np.vstack([dv, dv]))
    assert np.allclose(us, u, atol=1e-15) and np.allclose(vs, v, atol=1e-15)


def test_perpendicular_basis_avoids_the_helper_axis() -> None:
    u, _ = perpendicular_basis(np.array([1.0, 0.0, 0.0]))  # x itself: y is the helper
    assert np.allclose(u, [0.0, 0.0, 1.0])
    u, _ = perpendicular_basis(np.array([0.0, 0.0, 1.0]))
    assert np.allclose(u, [0.0, 1.0, 0.0])


def test_orthonormal_to_projects_the_hint_else_falls_back() -> None:
    d = np.array([0.0, 0.0, 1.0])
    assert np.allclose(orthonormal_to(d, np.array([1.0, 1.0, 5.0])), [1 / math.sqrt(2), 1 / math.sqrt(2), 0])
    assert np.allclose(orthonormal_to(d, np.array([0.0, 0.0, 2.0])), [1.0, 0.0, 0.0])
    assert np.allclose(orthonormal_to(np.array([1.0, 0.0, 0.0])), [0.0, 1.0, 0.0])


def test_module_examples() -> None:
    assert doctest.testmod(polygon).failed == 0


def test_cross_is_numpy_cross_bit_for_bit() -> None:
    """The planner's cross product gives exactly np.cross's bits (single vectors, stacks, broadcast)."""
    from highlap_mde.geometry.polygon import cross

    rng = np.random.default_rng(7)
    for _ in range(200):
        k = int(rng.integers(1, 20))
        a = rng.standard_normal((k, 3)) * 10.0 ** rng.integers(-6, 6, (k, 1))
        b = rng.standard_normal((k, 3))
        assert cross(a, b).tobytes() == np.cross(a, b).tobytes()
        assert cross(a, b[0]).tobytes() == np.cross(a, b[0]).tobytes()
        assert cross(a[0], b[0]).tobytes() == np.cross(a[0], b[0]).tobytes()
    assert cross(np.zeros((0, 3)), np.zeros((0, 3))).shape == (0, 3)
