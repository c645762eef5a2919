"""Convex polygons in a plane and directions perpendicular to an axis.

The little planar geometry that the convex decomposition (:mod:`.convex`), the
contact derivation (:mod:`.contacts`), the stability programmes and the task
decomposition share, written once.

A polygon is an (n, 2) array of (x, y) rows in some planar frame chosen by the
caller (a face frame's xy plane, the (u, v) coordinates of a plane normal to an
axis); lengths are in that frame's unit, metres throughout this package. The
polygons here are convex and counter-clockwise unless said otherwise. Vectors
are 3-D, in any one frame; the results are in the same frame.

>>> import numpy as np
>>> square = convex_hull(np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]]))
>>> signed_area(square)
1.0
>>> signed_area(clip_half_plane(square, np.array([1.0, 0.0]), np.array([0.5, 0.0])))
0.5
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "convex_hull",
    "signed_area",
    "hull_area",
    "clip_half_plane",
    "clip_convex",
    "perpendicular_basis",
    "orthonormal_to",
    "cross",
]

# coordinates are rounded to this many decimals before the hull is taken, so points
# equal up to rounding noise (1e-12 m) are one point
_HULL_DECIMALS = 12
# a turn smaller than this (twice the triangle's area, m^2) counts as collinear
_COLLINEAR = 1e-18
# a vertex this far (m, times the clip edge's length) outside a clip edge still counts as inside
_CLIP_SLACK = 1e-12

_X, _Y = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])


def convex_hull(points: np.ndarray) -> np.ndarray:
    """The convex hull of 2-D points, counter-clockwise, collinear points dropped.

    Andrew's monotone chain over the points rounded to 1e-12; (k, 2) with k >= 3, or
    the (fewer than three) distinct points when they are fewer."""
    P = sorted({(round(float(x), _HULL_DECIMALS), round(float(y), _HULL_DECIMALS)) for x, y in points})
    if len(P) < 3:
        return np.array(P, float).reshape(-1, 2)

    def chain(ordered: list[tuple[float, float]]) -> list[tuple[float, float]]:
        out: list[tuple[float, float]] = []
        for p in ordered:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (p[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])) <= _COLLINEAR:
                out.pop()
            out.append(p)
        return out

    lower, upper = chain(P), chain(P[::-1])
    return np.array(lower[:-1] + upper[:-1], float)


def signed_area(poly: np.ndarray) -> float:
    """The area of a simple 2-D polygon, positive when it is counter-clockwise (shoelace)."""
    if len(poly) < 3:
        return 0.0
    x, y = poly[:, 0], poly[:, 1]
    return float(0.5 * (np.dot(x[:-1], y[1:]) - np.dot(y[:-1], x[1:]) + x[-1] * y[0] - y[-1] * x[0]))


def hull_area(points: np.ndarray) -> float:
    """The area of the convex hull of 2-D points (0 when they span no area)."""
    h = convex_hull(points)
    if len(h) < 3:
        return 0.0
    x, y = h[:, 0], h[:, 1]
    return float(0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def clip_half_plane(poly: np.ndarray, normal: np.ndarray, through: np.ndarray, slack: float = 0.0) -> np.ndarray:
    """The part of a convex 2-D polygon where ``normal . (x - through) >= -slack``: on the
    side of the line through the point ``through`` that ``normal`` points to.

    One step of Sutherland and Hodgman's clipping; the vertices keep their order
    (counter-clockwise stays counter-clockwise). The polygon itself when it lies
    wholly inside, an empty (0, 2) array when wholly outside; where the line only
    touches it, what is left is degenerate (fewer than three vertices or no area),
    so a caller that needs an area checks :func:`signed_area`. ``slack`` widens what
    counts as inside (in units of ``normal``'s length times metres); new vertices lie
    on the line itself."""
    m = len(poly)
    if m == 0:
        return poly
    nx, ny = float(normal[0]), float(normal[1])
    ox, oy = float(through[0]), float(through[1])
    pts = poly.tolist()
    dist = [nx * (x - ox) + ny * (y - oy) for x, y in pts]
    inside = [di >= -slack for di in dist]
    if all(inside):
        return poly
    if not any(inside):
        return np.zeros((0, 2))
    out: list[list[float]] = []
    for i in range(m):
        j = (i + 1) % m
        if inside[i]:
            out.append(pts[i])
        if inside[i] != inside[j]:
            (xi, yi), (xj, yj) = pts[i], pts[j]
            den = nx * (xi - xj) + ny * (yi - yj)
            if abs(den) < 1e-18:  # the edge runs along the line
                out.append(pts[j])
            else:
                t = dist[i] / den
                out.append([xi + t * (xj - xi), yi + t * (yj - yi)])
    return np.array(out, float).reshape(-1, 2)


def clip_convex(subject: np.ndarray, clip: np.ndarray) -> np.ndarray:
    """The intersection of two convex 2-D polygons (either orientation), counter-clockwise.

    ``subject`` clipped by the half-plane of each edge of ``clip`` (a vertex within
    1e-12 of an edge, times the edge's length, counts as inside, so outlines that only
    touch give their common edge or corner); an empty (0, 2) array when they do not meet."""
    out = _ccw(np.asarray(subject, float))
    clip = _ccw(np.asarray(clip, float))
    for i in range(len(clip)):
        a, b = clip[i], clip[(i + 1) % len(clip)]
        edge = b - a
        inward = np.array([-edge[1], edge[0]])  # to the left of a counter-clockwise edge
        crosses_back = len(out) > 0 and _side(out[-1], inward, a) != _side(out[0], inward, a)
        out = clip_half_plane(out, inward, a, _CLIP_SLACK)
        if len(out) == 0:
            return np.zeros((0, 2))
        if crosses_back:
            # start at the vertex made on the closing edge, as the loop over (previous,
            # current) vertex pairs of the textbook algorithm does
            out = np.roll(out, 1, axis=0)
    return out


def _side(p: np.ndarray, inward: np.ndarray, a: np.ndarray) -> bool:
    return bool(inward[0] * (p[0] - a[0]) + inward[1] * (p[1] - a[1]) >= -_CLIP_SLACK)


def _ccw(poly: np.ndarray) -> np.ndarray:
    return poly if signed_area(poly) >= 0 else poly[::-1]


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The cross product of 3-vectors (3,) or stacks of them (k, 3), broadcast as
    ``np.cross`` does and bit for bit its result (the same products and differences,
    in the same order), without its generic set-up, which costs more than the product
    itself for a few vectors."""
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    if a.ndim == 1 and b.ndim == 1:
        x0, x1, x2 = float(a[0]), float(a[1]), float(a[2])
        y0, y1, y2 = float(b[0]), float(b[1]), float(b[2])
        return np.array([x1 * y2 - x2 * y1, x2 * y0 - x0 * y2, x0 * y1 - x1 * y0])
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def perpendicular_basis(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors (u, v) such that (u, v, d) is a right-handed orthogonal frame.

    ``d`` is a unit vector (3,) or a stack of them (k, 3); u = d x a / |d x a| with
    a the x axis, or the y axis when d is within about 25 degrees of x; v = d x u.
    The choice depends only on d, so the same axis always gets the same basis."""
    d = np.asarray(d, float)
    if d.ndim == 1:
        u = cross(d, _X if abs(d[0]) < 0.9 else _Y)
        u /= np.linalg.norm(u)
    else:
        u = cross(d, np.where(np.abs(d[:, :1]) < 0.9, _X, _Y))
        u /= np.maximum(np.linalg.norm(u, axis=1, keepdims=True), 1e-300)
    return u, cross(d, u)


def orthonormal_to(d: np.ndarray, hint: np.ndarray | None = None) -> np.ndarray:
    """A unit vector normal to the unit vector ``d``: ``hint`` made normal to d (its
    component along d removed) when it is not parallel to d, else the x axis made
    normal, else the y axis."""
    for candidate in ([hint] if hint is not None else []) + [_X, _Y]:
        v = candidate - (candidate @ d) * d
        n = np.linalg.norm(v)
        if n > 1e-6:
            return np.asarray(v / n)
    raise ValueError("no vector normal to d")  # unreachable for a unit d
