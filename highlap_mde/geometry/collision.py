"""Geometric feasibility (section III-B): collision-free sweeps of one half from the other.

The moving half translates along the depart direction ``d`` (unit, world frame of
the assembled product) until it is beyond the other half. The volume a convex
piece sweeps under a translation is the convex hull of the piece at its start and
end poses, so a sweep test is one convex-versus-convex FCL query (GJK) per pair of
pieces whose bounding boxes overlap -- exact, with no sampled poses and no
continuous collision (whose mesh variants can miss contacts).

Touching is not colliding: every moving piece is first offset inward by
:data:`SHRINK` (10 micrometres, by moving its facet planes, not by scaling), so
faces in contact at the start, or sliding along each other, keep a gap of SHRINK.
A clearance of 0.05 mm is therefore never a false collision, and an
interpenetration deeper than SHRINK is always found.

A half sweeps free iff each of its components sweeps free of each component of
the other half (the swept volume of a set is the union of the swept volumes of its
parts), so the checks are cached per (moving component, fixed component,
direction) and shared by every cut. The sweep length is the extent of the whole
assembly along ``d`` plus :data:`MARGIN`, which clears any half.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import fcl
import numpy as np

from highlap_mde.geometry.qhull import classes

#: scipy's Qhull, without the rest of scipy.spatial (see :mod:`highlap_mde.geometry.qhull`)
ConvexHull, HalfspaceIntersection = classes()

if TYPE_CHECKING:
    import trimesh

__all__ = ["SweepChecker", "Piece", "shrink_convex", "SHRINK", "MARGIN"]

#: inward offset (m) of moving pieces: touching contacts are not collisions
SHRINK = 1e-5
#: extra sweep length (m) beyond the assembly's extent
MARGIN = 1e-3


@dataclass
class Piece:
    """A convex piece: its vertices (world, m), bounding box and FCL object."""

    vertices: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    obj: Any


def _fcl_convex(points: np.ndarray) -> Any:
    hull = ConvexHull(points)
    used = np.unique(hull.simplices)
    remap = np.full(len(points), -1)
    remap[used] = np.arange(len(used))
    verts = np.asarray(points, float)[used]
    tri = remap[hull.simplices]
    # orient every triangle outward (qhull's facet normals point out)
    a, b, c = verts[tri[:, 0]], verts[tri[:, 1]], verts[tri[:, 2]]
    flip = np.einsum("ij,ij->i", np.cross(b - a, c - a), hull.equations[:, :3]) < 0
    tri[flip] = tri[flip][:, [0, 2, 1]]
    faces = np.hstack([np.full((len(tri), 1), 3), tri]).ravel()
    geom = fcl.Convex(verts, len(tri), faces.astype(np.int64))
    return fcl.CollisionObject(geom, fcl.Transform())


def _piece(points: np.ndarray) -> Piece:
    pts = np.asarray(points, float)
    return Piece(pts, pts.min(axis=0), pts.max(axis=0), _fcl_convex(pts))


class _LazyPieces:
    """Pieces built into FCL objects on first use (most never are: cheaper tests decide)."""

    def __init__(self, vertices: Sequence[np.ndarray]) -> None:
        self.vertices = list(vertices)
        self._built: dict[int, Piece] = {}

    def __len__(self) -> int:
        return len(self.vertices)

    def __getitem__(self, k: int) -> Piece:
        piece = self._built.get(k)
        if piece is None:
            piece = self._built[k] = _piece(self.vertices[k])
        return piece

    def __iter__(self) -> Iterator[Piece]:
        return (self[k] for k in range(len(self)))


def shrink_convex(vertices: np.ndarray, delta: float) -> np.ndarray:
    """The vertices of a convex polytope with every facet moved inward by ``delta`` (m).

    The result lies inside every facet plane moved by ``delta``: by an exact half-space
    intersection, or, should qhull fail, by scaling about the centre far enough for
    every facet. A piece with no point more than ``delta`` inside (thinner than
    ``2 delta``, or flat) vanishes: the result is empty."""
    pts = np.asarray(vertices, float)
    try:
        hull = ConvexHull(pts)
    except Exception:  # a flat piece has no volume to keep
        return np.zeros((0, 3))
    eq = hull.equations  # a.x + b <= 0 inside, |a| = 1
    centre = pts[hull.vertices].mean(axis=0)
    depth = -(eq[:, :3] @ centre + eq[:, 3])  # distance of the centre from each facet
    if np.all(depth > delta * (1 + 1e-6)):
        try:
            moved = eq.copy()
            moved[:, 3] += delta
            out = HalfspaceIntersection(moved, centre).intersections
            if len(out) >= 4 and np.all(np.isfinite(out)):
                return np.asarray(out)
        except Exception:  # qhull gave up: scale instead (still inside the moved planes)
            pass
    if depth.min() <= delta * (1 + 1e-6):
        return np.zeros((0, 3))
    factor = 1.0 - delta / float(depth.min())
    return centre + (pts - centre) * factor


def _collide(a: Any, b: Any) -> bool:
    request = fcl.CollisionRequest()
    result = fcl.CollisionResult()
    return bool(fcl.collide(a, b, request, result))


class SweepChecker:
    """Sweep tests between the components of one assembly.

    ``pieces[i]`` are the convex pieces of component ``i`` (world frame, m), e.g.
    :func:`highlap_mde.geometry.convex.convex_pieces`."""

    def __init__(self, pieces: Sequence[Sequence[trimesh.Trimesh | np.ndarray]], shrink: float = SHRINK,
                 margin: float = MARGIN) -> None:
        self.raw = [[np.asarray(p.vertices if hasattr(p, "vertices") else p, float) for p in comp]
                    for comp in pieces]
        self.shrink = shrink
        self.margin = margin
        self._fixed: dict[int, _LazyPieces] = {}
        self._fixed_boxes: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._planes: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}
        self._shrunk: dict[tuple[int, int], np.ndarray] = {}
        self._shrunk_pieces: dict[tuple[int, int], Piece] = {}
        self._swept: dict[tuple[int, int, tuple[float, ...]], Piece] = {}
        self._boxes: dict[tuple[int, tuple[float, ...]], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._pair: dict[tuple[int, int, tuple[float, ...]], bool] = {}
        self._start: dict[tuple[int, int], bool] = {}
        allpts = np.vstack([v for comp in self.raw for v in comp]) if any(self.raw) else np.zeros((1, 3))
        self._all = allpts
        self.queries = 0

    def fixed(self, i: int) -> _LazyPieces:
        out = self._fixed.get(i)
        if out is None:
            out = self._fixed[i] = _LazyPieces(self.raw[i])
        return out

    def shrunk(self, i: int, k: int) -> np.ndarray:
        """Piece k of component i offset inward by the shrink (computed on first use)."""
        out = self._shrunk.get((i, k))
        if out is None:
            out = self._shrunk[(i, k)] = shrink_convex(self.raw[i][k], self.shrink)
        return out

    def shrunk_piece(self, i: int, k: int) -> Piece:
        out = self._shrunk_pieces.get((i, k))
        if out is None:
            out = self._shrunk_pieces[(i, k)] = _piece(self.shrunk(i, k))
        return out

    def _swept_boxes(self, i: int, d: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Bounding boxes (lo, hi) of every swept piece of component i (of the unshrunk
        piece: a box around the shrunk one too), and the sweep lengths."""
        key = (i, _key(d))
        boxes = self._boxes.get(key)
        if boxes is None:
            top = float((self._all @ d).max())
            los, his, lengths = [], [], []
            for v in self.raw[i]:
                length = top - float((v @ d).min()) + self.margin
                los.append(np.minimum(v.min(axis=0), v.min(axis=0) + length * d))
                his.append(np.maximum(v.max(axis=0), v.max(axis=0) + length * d))
                lengths.append(length)
            boxes = self._boxes[key] = (np.array(los).reshape(-1, 3), np.array(his).reshape(-1, 3),
                                        np.array(lengths))
        return boxes

    def swept_piece(self, i: int, k: int, d: np.ndarray) -> Piece:
        """The hull of piece k of component i swept along d (built on first use)."""
        key = (i, k, _key(d))
        piece = self._swept.get(key)
        if piece is None:
            v = self.shrunk(i, k)
            length = float(self._swept_boxes(i, d)[2][k])
            piece = self._swept[key] = _piece(np.vstack([v, v + length * d]))
        return piece

    def cached_pairs(self) -> int:
        """How many (moving, other, direction) sweep results are cached."""
        return len(self._pair)

    def pair_free(self, moving: int, other: int, direction: Sequence[float]) -> bool:
        """Whether component ``moving`` sweeps along ``direction`` without hitting ``other``."""
        d = _unit(direction)
        key = (moving, other, _key(d))
        hit = self._pair.get(key)
        if hit is None:
            hit = self._pair[key] = self._sweep_hits(moving, other, d)
        return not hit

    def _sweep_hits(self, moving: int, other: int, d: np.ndarray) -> bool:
        mlo, mhi, _ = self._swept_boxes(moving, d)
        fixed = self.fixed_boxes(other)
        if len(mlo) == 0 or len(fixed[0]) == 0:
            return False
        olo, ohi = fixed
        overlap = np.all(mlo[:, None, :] <= ohi[None, :, :], axis=2) & np.all(olo[None, :, :] <= mhi[:, None, :], axis=2)
        verts_m, verts_o = self.raw[moving], self.raw[other]
        delta = self.shrink
        # the facet planes of each piece that can stay between the two, once per piece
        # (the pairs come by moving piece, each with several fixed ones)
        moving_planes: dict[int, tuple[np.ndarray, np.ndarray] | None] = {}
        other_planes: dict[int, tuple[np.ndarray, np.ndarray] | None] = {}
        for k, j in zip(*np.nonzero(overlap), strict=True):
            # exact, cheap tests first: a facet plane of either piece that stays between
            # them during the whole sweep (its normal does not turn toward the motion).
            # The moving piece is shrunk: inside its facet planes moved in by delta.
            k, j = int(k), int(j)
            if k in moving_planes:
                mp = moving_planes[k]
            else:
                a, b = self.piece_planes(moving, k)
                sel = a @ d <= 1e-12
                mp = moving_planes[k] = (a[sel].T, b[sel]) if sel.any() else None
            if mp is not None and np.any((verts_o[j] @ mp[0]).min(axis=0) + mp[1] + delta > 1e-12):
                continue
            if j in other_planes:
                op = other_planes[j]
            else:
                a, b = self.piece_planes(other, j)
                sel = a @ d >= -1e-12
                op = other_planes[j] = (a[sel].T, b[sel]) if sel.any() else None
            if op is not None and np.any((verts_m[k] @ op[0]).min(axis=0) + op[1] > 1e-12):
                continue
            if not len(self.shrunk(moving, k)):
                continue  # nothing of this piece is more than the shrink inside it
            self.queries += 1
            if _collide(self.swept_piece(moving, k, d).obj, self.fixed(other)[j].obj):
                return True
        return False

    def _overlap_hits(self, a: int, b: int) -> bool:
        """Whether the shrunk pieces of a intersect the pieces of b in place."""
        ra, rb = self.raw[a], self.raw[b]
        if not ra or not rb:
            return False
        alo, ahi = self.fixed_boxes(a)
        blo, bhi = self.fixed_boxes(b)
        overlap = np.all(alo[:, None, :] <= bhi[None, :, :], axis=2) & np.all(blo[None, :, :] <= ahi[:, None, :], axis=2)
        delta = self.shrink
        for k, j in zip(*np.nonzero(overlap), strict=True):
            n, off = self.piece_planes(a, int(k))
            if len(n) and np.any((rb[j] @ n.T).min(axis=0) + off + delta > 1e-12):
                continue
            n, off = self.piece_planes(b, int(j))
            if len(n) and np.any((ra[k] @ n.T).min(axis=0) + off + delta > 1e-12):
                continue
            if not len(self.shrunk(a, int(k))):
                continue
            self.queries += 1
            if _collide(self.shrunk_piece(a, int(k)).obj, self.fixed(b)[j].obj):
                return True
        return False

    def planes(self, i: int) -> list[tuple[np.ndarray, np.ndarray]]:
        """Outward unit facet normals a and offsets b (a.x + b <= 0 inside) of each piece."""
        return [self.piece_planes(i, k) for k in range(len(self.raw[i]))]

    def piece_planes(self, i: int, k: int) -> tuple[np.ndarray, np.ndarray]:
        """The facet planes of piece k of component i (see :meth:`planes`; computed on first use)."""
        out = self._planes.get((i, k))
        if out is None:
            try:
                eq = ConvexHull(self.raw[i][k]).equations
                out = (eq[:, :3], eq[:, 3])
            except Exception:  # a flat piece: no separating planes of its own
                out = (np.zeros((0, 3)), np.zeros(0))
            self._planes[(i, k)] = out
        return out

    def fixed_boxes(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        out = self._fixed_boxes.get(i)
        if out is None:
            raw = self.raw[i]
            out = self._fixed_boxes[i] = (np.array([v.min(axis=0) for v in raw]).reshape(-1, 3),
                                          np.array([v.max(axis=0) for v in raw]).reshape(-1, 3))
        return out

    def pair_interpenetrates(self, a: int, b: int) -> bool:
        """Whether components ``a`` and ``b`` overlap by more than the shrink in place."""
        key = (min(a, b), max(a, b))
        hit = self._start.get(key)
        if hit is None:
            hit = self._start[key] = self._overlap_hits(a, b)
        return hit

    def interpenetrates(self, moving: Sequence[int], other: Sequence[int]) -> bool:
        """Whether the two halves overlap in the assembled pose (contradicting contacts):
        :meth:`pair_interpenetrates` of each pair in turn, its cache read inline."""
        start = self._start
        for a in moving:
            for b in other:
                hit = start.get((a, b) if a < b else (b, a))
                if hit is None:
                    hit = self.pair_interpenetrates(a, b)
                if hit:
                    return True
        return False

    def sweep_free(self, moving: Sequence[int], other: Sequence[int], direction: Sequence[float]) -> bool:
        """Whether the half ``moving`` leaves ``other`` along ``direction`` without collision."""
        d = _unit(direction)
        dkey = _key(d)
        known = self._pair
        for a in moving:
            for b in other:
                hit = known.get((a, b, dkey))
                if hit is None:
                    hit = known[(a, b, dkey)] = self._sweep_hits(a, b, d)
                if hit:
                    return False
        return True


def _unit(d: Sequence[float]) -> np.ndarray:
    v = np.asarray(d, float)
    n = np.linalg.norm(v)
    if n == 0:
        raise ValueError("a sweep needs a non-zero direction")
    return v / n


def _key(d: np.ndarray) -> tuple[float, ...]:
    return tuple(np.round(d, 9).tolist())
