"""Distances of points from a triangulated surface (m), without making a trimesh.

:func:`surface_distances` gives what ``trimesh.proximity.ProximityQuery(mesh).on_surface(points)[1]``
gives for the mesh of those triangles: the same candidate triangles for each point (those
whose bounding box meets the box around the point that reaches its nearest vertex), the
closest point on each by the same arithmetic (``trimesh.triangles.closest_point``,
Ericson's *Real-Time Collision Detection*), and the same choice between two candidates
at the same distance (the one whose normal faces the point). The planner checks its
derived contacts with it (:func:`highlap_mde.geometry.contacts.check_contacts`), so that
planning imports neither trimesh nor the scipy modules it brings (about 0.35 s) nor
builds the k-d tree and r-tree of each mesh. trimesh is MIT-licensed; the arithmetic
below is its own.
"""

from __future__ import annotations

import numpy as np

__all__ = ["surface_distances", "closest_points"]

#: trimesh's ``tol.merge``: the nearest-vertex box's margin, and the distance (squared) under
#: which two candidates count as equally close
_MERGE = 1e-8
_ONES = [1.0, 1.0, 1.0]


def surface_distances(triangles: np.ndarray, normals: np.ndarray, points: np.ndarray) -> np.ndarray:
    """The distance (m) of each point (n, 3) from the surface of ``triangles`` (k, 3, 3)
    with unit ``normals`` (k, 3); see the module notes."""
    points = np.asarray(points, dtype=np.float64)
    if len(points) == 0:
        return np.zeros(0)
    triangles = np.asarray(triangles, dtype=np.float64)
    # the nearest vertex bounds the distance to the surface (trimesh asks a k-d tree)
    corners = triangles.reshape(-1, 3)
    offsets = points[:, None, :] - corners[None, :, :]
    nearest = np.sqrt(np.einsum("ijk,ijk->ij", offsets, offsets).min(axis=1)).reshape((-1, 1)) + _MERGE
    lo, hi = points - nearest, points + nearest
    # the triangles whose bounding box meets that box (trimesh asks an r-tree)
    tlo, thi = triangles.min(axis=1), triangles.max(axis=1)
    meets = np.all(tlo[None, :, :] <= hi[:, None, :], axis=2) & np.all(lo[:, None, :] <= thi[None, :, :], axis=2)
    candidates = [np.flatnonzero(row) for row in meets]

    # from here on trimesh.proximity.closest_point, step by step
    all_candidates = np.concatenate(candidates)
    num_candidates = list(map(len, candidates))
    tile_idxs = np.repeat(np.arange(len(points)), num_candidates)
    query_point = points[tile_idxs, :]
    query_tri = triangles[all_candidates]
    query_close = closest_points(query_tri, query_point)
    query_group = np.cumsum(num_candidates)[:-1]
    query_vector = query_point - query_close
    query_distance = np.dot(query_vector * query_vector, _ONES)
    qds = np.array_split(query_distance, query_group)
    idxs = np.array([qd.argsort()[:2] if len(qd) > 1 else [0, 0] for qd in qds], dtype=np.int32)
    idxs[1:] += query_group.reshape(-1, 1)
    two_dists = query_distance[idxs]
    two_candidates = all_candidates[idxs]
    result_distance = two_dists[:, 0]
    # the same closest point on two faces: the one whose normal faces the point
    check_distance = np.ptp(two_dists, axis=1) < _MERGE
    check_magnitude = np.all(np.abs(two_dists) > _MERGE, axis=1)
    c_mask = np.bitwise_and(check_distance, check_magnitude)
    face_normals = np.asarray(normals, dtype=np.float64)[two_candidates[c_mask]]
    vectors = query_vector[idxs[c_mask]] / two_dists[c_mask].reshape(-1, 2, 1) ** 0.5
    dots = (face_normals * vectors).sum(axis=2)
    c_idxs = dots.argmax(axis=1)
    result_distance[c_mask] = two_dists[c_mask, c_idxs]
    result_distance **= 0.5
    return np.asarray(result_distance)


def closest_points(triangles: np.ndarray, points: np.ndarray) -> np.ndarray:
    """The point of each triangle (n, 3, 3) closest to the corresponding point (n, 3):
    ``trimesh.triangles.closest_point``'s arithmetic."""
    triangles = np.asarray(triangles, dtype=np.float64)
    points = np.asarray(points, dtype=np.float64)
    result = np.zeros_like(points)
    remain = np.ones(len(points), dtype=bool)
    ones = _ONES
    a = triangles[:, 0, :]
    b = triangles[:, 1, :]
    c = triangles[:, 2, :]
    # the vertex region outside A
    ab = b - a
    ac = c - a
    ap = points - a
    d1 = np.dot(ab * ap, ones)
    d2 = np.dot(ac * ap, ones)
    is_a = np.logical_and(d1 <= 0.0, d2 <= 0.0)
    if is_a.any():
        result[is_a] = a[is_a]
        remain[is_a] = False
    # A and B coincide: the triangle is the segment AC (or a point)
    collapsed_ab = np.all(ab == 0.0, axis=1)
    if collapsed_ab.any():
        segment = ac[collapsed_ab]
        length_squared = np.sum(segment**2, axis=1)
        factor = np.zeros(len(segment), dtype=np.float64)
        np.divide(np.sum(ap[collapsed_ab] * segment, axis=1), length_squared, out=factor,
                  where=length_squared > 0)
        result[collapsed_ab] = a[collapsed_ab] + np.clip(factor, 0, 1)[:, None] * segment
        remain[collapsed_ab] = False
    # the vertex region outside B
    bp = points - b
    d3 = np.dot(ab * bp, ones)
    d4 = np.dot(ac * bp, ones)
    is_b = (d3 >= 0.0) & (d4 <= d3) & remain
    if is_b.any():
        result[is_b] = b[is_b]
        remain[is_b] = False
    # the edge region of AB
    vc = (d1 * d4) - (d3 * d2)
    is_ab = (vc <= 0.0) & (d1 >= 0.0) & (d3 <= 0.0) & remain
    if is_ab.any():
        v = (d1[is_ab] / (d1[is_ab] - d3[is_ab])).reshape((-1, 1))
        result[is_ab] = a[is_ab] + (v * ab[is_ab])
        remain[is_ab] = False
    # the vertex region outside C
    cp = points - c
    d5 = np.dot(ab * cp, ones)
    d6 = np.dot(ac * cp, ones)
    is_c = (d6 >= 0.0) & (d5 <= d6) & remain
    if is_c.any():
        result[is_c] = c[is_c]
        remain[is_c] = False
    # the edge region of AC
    vb = (d5 * d2) - (d1 * d6)
    is_ac = (vb <= 0.0) & (d2 >= 0.0) & (d6 <= 0.0) & remain
    if is_ac.any():
        w = (d2[is_ac] / (d2[is_ac] - d6[is_ac])).reshape((-1, 1))
        result[is_ac] = a[is_ac] + w * ac[is_ac]
        remain[is_ac] = False
    # the edge region of BC
    va = (d3 * d6) - (d5 * d4)
    is_bc = (va <= 0.0) & ((d4 - d3) >= 0.0) & ((d5 - d6) >= 0.0) & remain
    if is_bc.any():
        d43 = d4[is_bc] - d3[is_bc]
        w = (d43 / (d43 + (d5[is_bc] - d6[is_bc]))).reshape((-1, 1))
        result[is_bc] = b[is_bc] + w * (c[is_bc] - b[is_bc])
        remain[is_bc] = False
    # the face region
    if remain.any():
        denom = 1.0 / (va[remain] + vb[remain] + vc[remain])
        v = (vb[remain] * denom).reshape((-1, 1))
        w = (vc[remain] * denom).reshape((-1, 1))
        result[remain] = a[remain] + (ab[remain] * v) + (ac[remain] * w)
    return result
