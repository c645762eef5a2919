"""Convex decomposition of the assembly model's CSG solids (metres).

The solids of :mod:`highlap_mde.geometry.csg` split into convex pieces whose union
is the solid, for the swept-volume collision tests of the planner
(:class:`highlap_mde.geometry.collision.SweepChecker`) and the collision shapes of
the physics simulation. Holes stay open: a plate with through holes becomes convex
prisms around the holes, never a filled hull.

* :func:`convex_pieces` -- a component's pieces in the world frame of the assembled
  product (placed by its base frame B_i) or in its base frame; cached with the
  component's mesh (:func:`highlap_mde.geometry.csg.clear_cache` forgets them).
* :func:`solid_pieces` -- the pieces of one CSG tree, in the frame that holds its
  top solid (a component's base frame), not cached.

Every piece is a closed, convex ``trimesh.Trimesh`` with outward faces; pieces may
overlap (the operands of a ``Union``) but never reach outside the solid. Circles
are tessellated as in :mod:`highlap_mde.geometry.csg` (material inscribed, holes
circumscribed), so the pieces of a shaft never grow into the clearance of its hole.

Method
------
Exact up to floating point, by structure: a primitive is one piece; a
``Union`` gives the pieces of its operands (they may overlap); an
``Intersection`` the pairwise intersections of its operands' pieces; a
``Difference`` subtracts every convex piece of every later operand from every
overlapping piece of the first. A convex prism B (a cylinder, a box) is removed
from a convex piece P by splitting P at B's end planes and cutting the middle
slab into one convex wedge per polygon edge (between the two radial planes of
the edge, outside the edge). Parallel prisms that cut one piece (the holes of a
plate) are first separated by their bisector planes, so that each hole only
splits its own cell (coaxial prisms, a bore and its counterbore, share one, and
the wider is cut first); a plate with k holes of N sides gives about k * N
pieces (the Cranfield side plates: 180 and 200). That is the least an exact
decomposition can do: a convex piece can border at most one side of a convex
hole (two would put the chord between them, inside the hole, into the piece).
A piece that is itself a right prism along B's axis (a plate cell) is cut in 2D:
its cross-section is clipped to each wedge and extruded again.
A subtracted convex solid that is not a prism (a sphere, a convex mesh) is
removed by its hull facets. A non-convex ``MeshFile`` part is its hull minus
its pockets (hull minus part), each pocket decomposed the same way, which is
exact; the one approximation is that a part deeper than :data:`MESH_MAX_DEPTH`
levels of pockets, or one that already fills :data:`MESH_CONVEXITY` of its hull,
is replaced by its hull (an overfill of at most 1 - MESH_CONVEXITY of that part).

>>> from highlap_mde.model.metamodel import metamodel
>>> A = metamodel().assembly
>>> plate = A.Difference()
>>> plate.operands.extend([A.Box(sx=0.04, sy=0.04, sz=0.01), A.Cylinder(radius=0.005, length=0.02)])
>>> pieces = solid_pieces(plate)
>>> all(p.is_convex for p in pieces), len(pieces)
(True, 36)
>>> round(float(sum(p.volume for p in pieces)) * 1e6, 3)   # cm^3: 16 - pi r^2 h, r circumscribed
15.213
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from manifold3d import Manifold

# the decomposition works on the builder's nodes and primitives: it is the other half
# of the CSG module, split off so that its users need not read the builder
from highlap_mde.geometry.csg import (
    _EMPTY_VOLUME,
    _build,
    _Built,
    _extrude,
    _fail,
    _frame_matrix,
    _placed,
    _vertices,
    cached,
    model_dir,
    solid_manifold,
    to_trimesh,
    world_cached,
)
from highlap_mde.geometry.polygon import (
    clip_half_plane,
    convex_hull,
    hull_area,
    perpendicular_basis,
    signed_area,
)

if TYPE_CHECKING:
    import trimesh

__all__ = ["MESH_CONVEXITY", "MESH_MAX_DEPTH", "convex_pieces", "convex_vertices", "solid_pieces"]

#: a non-convex mesh part is replaced by its hull once it fills this share of it
MESH_CONVEXITY = 0.99
#: deepest nesting of pockets (hull minus part) that a non-convex mesh is decomposed to
MESH_MAX_DEPTH = 3

# relative volume tolerance of the convexity test of a mesh part
_REL_TOL = 1e-6


def convex_pieces(component: Any, world: bool = True) -> list[trimesh.Trimesh]:
    """The component's solid split into convex meshes whose union is the solid.

    Vertices in metres, in the world frame of the assembled product (the component
    placed by its base frame B_i) when ``world``, else in the component's base frame.
    Holes stay open (see the module notes for the method and its tolerance). Cached
    with the component's mesh: the list and its meshes are shared, do not modify them.
    A bad solid or frame is a :class:`~highlap_mde.errors.ModelError` located at the
    offending element.
    """
    local = cached(component, "convex_pieces", lambda: [to_trimesh(p.manifold) for p in _built_pieces(component)])
    if not world:
        return local
    return world_cached(component, "convex_pieces", lambda B: [_placed(p, B) for p in local])


def convex_vertices(component: Any, world: bool = True) -> list[np.ndarray]:
    """The vertices (n, 3) of each of :func:`convex_pieces` (the same pieces, the same
    values, placed the same way), without making meshes of them: all the sweep tests
    need. Cached with the component's mesh and shared: do not modify them."""
    local = cached(component, "convex_vertices", lambda: [_vertices(p.manifold).copy()
                                                          for p in _built_pieces(component)])
    if not world:
        return local
    return world_cached(component, "convex_vertices", lambda B: [v @ B[:3, :3].T + B[:3, 3] for v in local])


def _built_pieces(component: Any) -> list[_Built]:
    """The convex pieces of the component's solid as built (base frame), computed once."""
    # the cache has meshed (and so checked) the solid before it asks for the pieces
    return cached(component, "convex_built", lambda: _pieces(component.solid, np.eye(4), True, model_dir(component)))


def solid_pieces(solid: Any, base_dir: Path | None = None) -> list[trimesh.Trimesh]:
    """The convex pieces of one CSG tree, vertices in metres in the frame that holds
    its top solid (for a component's solid: the component's base frame). Not cached.

    ``base_dir`` is the folder that ``MeshFile`` paths are relative to (the model
    file's folder; the working directory when ``None``). A bad solid (as for
    :func:`highlap_mde.geometry.csg.solid_mesh`) is a located
    :class:`~highlap_mde.errors.ModelError`."""
    solid_manifold(solid, base_dir)  # the checks of the builder, with their located errors
    return _trimeshes(solid, base_dir)


def _trimeshes(solid: Any, base_dir: Path | None) -> list[trimesh.Trimesh]:
    return [to_trimesh(p.manifold) for p in _pieces(solid, np.eye(4), True, base_dir)]


def _pieces(solid: Any, parent: np.ndarray, positive: bool, base_dir: Path | None) -> list[_Built]:
    kind = solid.eClass.name
    if kind in ("Box", "Cylinder", "Sphere"):
        return [_build(solid, parent, positive, base_dir)]
    if kind == "MeshFile":
        m = _build(solid, parent, positive, base_dir).manifold
        return [_Built(p, _candidate_axes(p)) for p in _mesh_convex_parts(m)]
    M = parent @ _frame_matrix(solid)
    operands = list(solid.operands)
    if len(operands) < 2:
        raise _fail(solid, f"a {kind} needs at least two operands, it has {len(operands)}")
    if kind == "Union":
        return [p for op in operands for p in _pieces(op, M, positive, base_dir)]
    if kind == "Intersection":
        current = _pieces(operands[0], M, positive, base_dir)
        for op in operands[1:]:
            others = _pieces(op, M, positive, base_dir)
            current = [_Built(a.manifold ^ b.manifold) for a in current for b in others]
            current = [p for p in current if _volume(p.manifold) > _EMPTY_VOLUME]
        return current
    if kind == "Difference":
        current = _pieces(operands[0], M, positive, base_dir)
        cutters = [c for op in operands[1:] for c in _pieces(op, M, not positive, base_dir)]
        result: list[_Built] = []
        for piece in current:
            result.extend(_Built(m) for m in _subtract_all(piece.manifold, cutters))
        return result
    raise _fail(solid, f"unknown solid kind {kind}")


def _volume(m: Manifold) -> float:
    return 0.0 if m.is_empty() else float(m.volume())


def _overlaps(a: Manifold, b: Manifold) -> bool:
    ba, bb = a.bounding_box(), b.bounding_box()
    if any(ba[i] >= bb[i + 3] or bb[i] >= ba[i + 3] for i in range(3)):
        return False
    return _volume(a ^ b) > _EMPTY_VOLUME


def _subtract_all(piece: Manifold, cutters: list[_Built]) -> list[Manifold]:
    """Convex pieces of ``piece`` (convex) minus every cutter (each convex)."""
    hits = [c for c in cutters if _overlaps(piece, c.manifold)]
    if not hits:
        return [piece]
    cells = _cells(piece, hits)
    # the widest cutter first: a counterbore then leaves its narrower bore only the
    # material above it to split
    hits.sort(key=_cross_section, reverse=True)
    out: list[Manifold] = []
    for cell in cells:
        current = [cell]
        for cutter in hits:
            nxt: list[Manifold] = []
            for q in current:
                if _overlaps(q, cutter.manifold):
                    nxt.extend(_convex_minus(q, cutter))
                else:
                    nxt.append(q)
            current = nxt
        out.extend(current)
    return [m for m in out if _volume(m) > _EMPTY_VOLUME]


def _cross_section(cutter: _Built) -> float:
    """The cross-section area (m^2) of a prism cutter, else its volume to the power 2/3."""
    prism = _prism(cutter)
    if prism is None:
        return _volume(cutter.manifold) ** (2.0 / 3.0)
    d = prism[0]
    u, v = perpendicular_basis(d)
    verts = _vertices(cutter.manifold)
    return hull_area(np.column_stack([verts @ u, verts @ v]))


def _prism(cutter: _Built) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(axis d, (s0, s1) extent along d, centre) when the cutter is a prism along one
    of its candidate axes, preferring the axis of its first candidate."""
    if cutter.prism_memo is False:
        cutter.prism_memo = _find_prism(cutter)
    return cutter.prism_memo


def _find_prism(cutter: _Built) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    verts = _vertices(cutter.manifold)
    vol = _volume(cutter.manifold)
    for axis in cutter.prism_axes:
        d = axis / np.linalg.norm(axis)
        u, v = perpendicular_basis(d)
        s = verts @ d
        pts = np.column_stack([verts @ u, verts @ v])
        area = hull_area(pts)
        if abs(area * (s.max() - s.min()) - vol) <= 1e-4 * vol:
            centre = verts.mean(axis=0)
            return d, np.array([s.min(), s.max()]), centre
    return None


def _cells(piece: Manifold, hits: list[_Built]) -> list[Manifold]:
    """Split a convex piece by the bisector planes of parallel prism cutters, so each
    cell holds the cutters of one axis (a bore and its counterbore share one); any
    other combination leaves the piece whole."""
    if len(hits) < 2:
        return [piece]
    prisms = [_prism(h) for h in hits]
    if any(p is None for p in prisms):
        return [piece]
    d0 = prisms[0][0]  # type: ignore[index]
    if any(abs(abs(float(np.dot(p[0], d0))) - 1.0) > 1e-9 for p in prisms):  # type: ignore[index]
        return [piece]
    centres: list[np.ndarray] = []
    for p in prisms:
        c = p[2] - np.dot(p[2], d0) * d0  # type: ignore[index]
        if all(np.linalg.norm(c - o) > 1e-9 for o in centres):
            centres.append(c)
    if len(centres) < 2:
        return [piece]
    cells: list[Manifold] = []
    for i, ci in enumerate(centres):
        cell = piece
        for j, cj in enumerate(centres):
            if i == j:
                continue
            n = ci - cj
            n /= float(np.linalg.norm(n))
            cell = cell.trim_by_plane(n.tolist(), float(np.dot(n, (ci + cj) / 2.0)))
            if cell.is_empty():
                break
        if _volume(cell) > _EMPTY_VOLUME:
            cells.append(cell)
    return cells


def _convex_minus(piece: Manifold, cutter: _Built) -> list[Manifold]:
    """Convex pieces of the convex ``piece`` minus the convex ``cutter``."""
    prism = _prism(cutter)
    if prism is None:
        return _minus_by_facets(piece, cutter.manifold)
    d, (s0, s1), centre = prism
    out: list[Manifold] = []
    mid = piece
    below = piece.trim_by_plane((-d).tolist(), float(-s0))
    if _volume(below) > _EMPTY_VOLUME:
        out.append(below)
        mid = mid.trim_by_plane(d.tolist(), float(s0))
    above = mid.trim_by_plane(d.tolist(), float(s1))
    if _volume(above) > _EMPTY_VOLUME:
        out.append(above)
        mid = mid.trim_by_plane((-d).tolist(), float(-s1))
    if _volume(mid) <= _EMPTY_VOLUME:
        return out
    u, v = perpendicular_basis(d)
    verts = _vertices(cutter.manifold)
    poly = convex_hull(np.column_stack([verts @ u, verts @ v]))
    section = _prism_section(mid, d, u, v)
    if section is not None:
        return out + _wedges_2d(section, poly, u, v, d)
    c2 = poly.mean(axis=0)
    c3 = c2[0] * u + c2[1] * v
    a2 = poly - c2
    b2 = np.roll(poly, -1, axis=0) - c2

    def rot(w: np.ndarray) -> np.ndarray:  # d x w for in-plane w, in (u, v) coordinates
        return np.column_stack([-w[:, 1], w[:, 0]])

    def unit3(w: np.ndarray) -> np.ndarray:  # (u, v) coordinates to unit world vectors
        w = w / np.linalg.norm(w, axis=1)[:, None]
        return np.outer(w[:, 0], u) + np.outer(w[:, 1], v)

    n1s = unit3(rot(a2))  # keep the side of a toward b (counter-clockwise about d)
    n2s = unit3(-rot(b2))  # keep the side of b toward a
    n3s = unit3(-rot(b2 - a2))  # outward normal of the edge a -> b
    points = np.outer(poly[:, 0], u) + np.outer(poly[:, 1], v)
    for k in range(len(poly)):
        n1, n2, n3 = n1s[k], n2s[k], n3s[k]
        w = mid.trim_by_plane(n3.tolist(), float(n3 @ points[k]))
        w = w.trim_by_plane(n1.tolist(), float(n1 @ c3))
        w = w.trim_by_plane(n2.tolist(), float(n2 @ c3))
        if _volume(w) > _EMPTY_VOLUME:
            out.append(w)
    return out


def _prism_section(m: Manifold, d: np.ndarray, u: np.ndarray,
                   v: np.ndarray) -> tuple[np.ndarray, float, float] | None:
    """(cross-section polygon in (u, v), lo, hi) when the convex ``m`` is a right prism
    along d (every vertex on one of its two end planes), else None."""
    verts = _vertices(m)
    s = verts @ d
    lo, hi = float(s.min()), float(s.max())
    tol = 1e-9 * max(1.0, float(np.abs(verts).max()))
    if hi - lo <= tol or not np.all((np.abs(s - lo) <= tol) | (np.abs(s - hi) <= tol)):
        return None
    poly = convex_hull(np.column_stack([verts @ u, verts @ v]))
    vol = _volume(m)
    if len(poly) < 3 or abs(signed_area(poly) * (hi - lo) - vol) > 1e-7 * vol:
        return None
    return poly, lo, hi


def _wedges_2d(section: tuple[np.ndarray, float, float], hole: np.ndarray, u: np.ndarray, v: np.ndarray,
               d: np.ndarray) -> list[Manifold]:
    """A right prism minus a prism cutter through it, as one prism per cutter edge: the
    cross-section clipped to the wedge of the edge (the 2D version of the general cut)."""
    poly, lo, hi = section
    c = hole.mean(axis=0)
    a2 = hole - c
    b2 = np.roll(hole, -1, axis=0) - c

    def rot(w: np.ndarray) -> np.ndarray:  # d x w in (u, v) coordinates
        return np.column_stack([-w[:, 1], w[:, 0]])

    n1s, n2s, n3s = rot(a2), -rot(b2), -rot(b2 - a2)
    out: list[Manifold] = []
    for k in range(len(hole)):
        w = clip_half_plane(poly, n3s[k], hole[k])
        w = clip_half_plane(w, n1s[k], c)
        w = clip_half_plane(w, n2s[k], c)
        if signed_area(w) * (hi - lo) <= _EMPTY_VOLUME:
            continue
        m = _extrude(w, u, v, d, lo, hi)
        if _volume(m) > _EMPTY_VOLUME:
            out.append(m)
    return out


def _minus_by_facets(piece: Manifold, cutter: Manifold) -> list[Manifold]:
    """piece minus a convex cutter as the disjoint pieces P ∩ out(f_k) ∩ in(f_1..f_k-1)."""
    hull = to_trimesh(cutter).convex_hull
    planes: list[tuple[np.ndarray, float]] = []
    for n, origin in zip(hull.facets_normal, hull.facets_origin, strict=True):
        planes.append((np.asarray(n, dtype=float), float(np.dot(n, origin))))
    facet_faces = {f for fs in hull.facets for f in fs}
    for i, n in enumerate(hull.face_normals):
        if i not in facet_faces:
            planes.append((np.asarray(n, dtype=float), float(np.dot(n, hull.vertices[hull.faces[i][0]]))))
    out: list[Manifold] = []
    rest = piece
    for n, off in planes:
        outside = rest.trim_by_plane(n.tolist(), off)
        if _volume(outside) > _EMPTY_VOLUME:
            out.append(outside)
        rest = rest.trim_by_plane((-n).tolist(), -off)
        if _volume(rest) <= _EMPTY_VOLUME:
            break
    return out


def _candidate_axes(m: Manifold, count: int = 3) -> list[np.ndarray]:
    """The normals of the largest face groups of a solid (prism axis candidates)."""
    mesh = to_trimesh(m)
    if len(mesh.faces) == 0:
        return []
    normals = np.asarray(mesh.face_normals)
    areas = np.asarray(mesh.area_faces)
    keys: dict[tuple[float, ...], float] = {}
    dirs: dict[tuple[float, ...], np.ndarray] = {}
    for n, a in zip(normals, areas, strict=True):
        k = n if (n[np.argmax(np.abs(n))] > 0) else -n
        key = tuple(np.round(k, 6))
        keys[key] = keys.get(key, 0.0) + float(a)
        dirs[key] = k
    best = sorted(keys, key=lambda k: -keys[k])[:count]
    return [dirs[k] / np.linalg.norm(dirs[k]) for k in best]


def _mesh_convex_parts(m: Manifold, depth: int = 0) -> list[Manifold]:
    """A mesh solid as convex parts.

    A convex part is itself. A non-convex part P is its hull H minus the pockets
    H - P, each pocket decomposed the same way (exact), down to MESH_MAX_DEPTH
    levels of pockets; deeper than that, or when a part fills MESH_CONVEXITY of
    its hull, the hull itself stands for the part (an overfill).
    """
    out: list[Manifold] = []
    for part in m.decompose():
        vol = _volume(part)
        if vol <= _EMPTY_VOLUME:
            continue
        hull = part.hull()
        hv = _volume(hull)
        if hv - vol <= _REL_TOL * hv:
            out.append(part)
            continue
        if depth >= MESH_MAX_DEPTH or vol >= MESH_CONVEXITY * hv:
            out.append(hull)
            continue
        cutters: list[_Built] = []
        for pocket in (hull - part).decompose():
            for q in _mesh_convex_parts(pocket, depth + 1):
                cutters.append(_Built(q, _candidate_axes(q)))
        out.extend(_subtract_all(hull, cutters))
    return out
