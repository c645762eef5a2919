"""CSG solids of the assembly model as triangle meshes and as convex pieces.

Units are metres. A solid's ``frame`` places it in its parent solid; the frame of
the top solid places it in the component's base frame B_i, and B_i places the
component in the world frame of the assembled product (see the metamodel
documentation of ``Frame``, ``Box``, ``Cylinder``, ``Sphere``, ``MeshFile``).

* :func:`solid_mesh` -- one CSG tree to a closed ``trimesh.Trimesh`` in the
  component's base frame. Booleans run in manifold3d (exact, robust).
* :func:`component_mesh` -- the component's solid, in its base frame or placed
  in the world by B_i; cached per component object (weakly: the entry goes with
  the model; :func:`clear_cache` after editing a solid; a moved base frame is
  noticed).
* :func:`convex_pieces` -- the same solid as a list of convex meshes whose union
  is the solid, for swept-volume collision tests and the physics simulation.
  Holes stay open: a plate with through holes becomes convex prisms around the
  holes, never a filled hull.

Tessellation
------------
A circle of radius r is drawn as a regular polygon of N sides with N chosen so
that the chordal (radial) error r * (1 - cos(pi / N)) is at most
:data:`CHORD_TOLERANCE` (0.02 mm, a tenth of the smallest clearance of the
shipped examples), N rounded up to a multiple of 4 and kept within
[:data:`MIN_SEGMENTS`, :data:`MAX_SEGMENTS`] (see :func:`cylinder_segments`;
r = 3 mm gives 28 sides, 5 mm 36, 10 mm 52).

The polygon is *inscribed* (vertices on the circle) for a material cylinder (a
shaft never grows beyond its radius) and *circumscribed* (edges tangent to the
circle, vertices at r / cos(pi / N)) for a cylinder that is subtracted (a hole
never shrinks below its radius). Tessellation therefore never eats into a
clearance: a shaft of radius r_s in a hole of radius r_h keeps at least
r_h - r_s everywhere, and gains at most about 2 * CHORD_TOLERANCE. Which role a
cylinder plays is its *polarity*: positive at the top of the tree, flipped for
every operand after the first of a ``Difference``. Spheres are geodesic
(manifold3d's refined octahedron, vertices on the sphere); a subtracted sphere
is scaled by 1 / cos^2(pi / N), which circumscribes the sphere approximately.

Convex pieces
-------------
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
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Iterable
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import trimesh
from manifold3d import Manifold, Mesh64

from highlap_mde.errors import ModelError
from highlap_mde.geometry.polygon import (
    clip_half_plane,
    convex_hull,
    hull_area,
    perpendicular_basis,
    signed_area,
)
from highlap_mde.model.frames import rigidity_error, to_matrix
from highlap_mde.model.resource import location

__all__ = [
    "CHORD_TOLERANCE",
    "MIN_SEGMENTS",
    "MAX_SEGMENTS",
    "MESH_CONVEXITY",
    "MESH_MAX_DEPTH",
    "cylinder_segments",
    "solid_mesh",
    "solid_manifold",
    "component_mesh",
    "convex_pieces",
    "clear_cache",
    "to_manifold",
    "to_trimesh",
    "intersection_volume",
    "model_dir",
]

#: largest radial deviation of a tessellated circle from the true circle (m)
CHORD_TOLERANCE = 2e-5
#: fewest and most sides of a tessellated circle
MIN_SEGMENTS = 24
MAX_SEGMENTS = 256
#: a non-convex mesh part is replaced by its hull once it fills this share of it
MESH_CONVEXITY = 0.99
#: deepest nesting of pockets (hull minus part) that a non-convex mesh is decomposed to
MESH_MAX_DEPTH = 3

# a piece thinner than this (m^3) is a sliver of a cut and dropped
_EMPTY_VOLUME = 1e-15
# relative volume tolerance of the convexity and prism tests
_REL_TOL = 1e-6


def cylinder_segments(radius: float) -> int:
    """Sides of the polygon of a circle of ``radius`` (m): chordal error <= CHORD_TOLERANCE."""
    if radius <= CHORD_TOLERANCE:
        return MIN_SEGMENTS
    n = math.ceil(math.pi / math.acos(1.0 - CHORD_TOLERANCE / radius))
    n = 4 * math.ceil(n / 4)
    return max(MIN_SEGMENTS, min(MAX_SEGMENTS, n))


# --------------------------------------------------------------------------- conversion


def to_trimesh(m: Manifold) -> trimesh.Trimesh:
    """A manifold3d solid as a trimesh (double precision, vertices shared)."""
    mesh = m.to_mesh64()
    verts = np.asarray(mesh.vert_properties, dtype=float)[:, :3]
    faces = np.asarray(mesh.tri_verts, dtype=np.int64)
    return trimesh.Trimesh(vertices=verts.copy(), faces=faces.copy(), process=False)


def _vertices(m: Manifold) -> np.ndarray:
    """The vertex positions (n, 3) of a manifold3d solid, in double precision."""
    return np.asarray(m.to_mesh64().vert_properties, dtype=float)[:, :3]


def to_manifold(mesh: trimesh.Trimesh) -> Manifold:
    """A closed trimesh as a manifold3d solid; an empty Manifold when it is not closed."""
    verts = np.ascontiguousarray(mesh.vertices, dtype=np.float64)
    faces = np.ascontiguousarray(mesh.faces, dtype=np.uint64)
    return Manifold(Mesh64(vert_properties=verts, tri_verts=faces))


def intersection_volume(a: trimesh.Trimesh, b: trimesh.Trimesh) -> float:
    """Volume (m^3) of the intersection of two closed meshes (0 when they only touch)."""
    return float((to_manifold(a) ^ to_manifold(b)).volume())


def _affine(M: np.ndarray) -> list[list[float]]:
    return [[float(v) for v in row] for row in np.asarray(M)[:3, :4]]


# --------------------------------------------------------------------------- building


def _fail(obj: Any, message: str) -> ModelError:
    file, line, path = location(obj)
    return ModelError(message, file, line, path)


def _rigid_matrix(frame: Any, fix: str) -> np.ndarray:
    """The 4x4 matrix of a model ``Frame`` (the identity when there is none); a frame
    that is not a proper rigid transform is a located error ending in ``fix``."""
    if frame is None:
        return np.eye(4)
    why = rigidity_error(frame)
    if why is not None:
        raise _fail(frame, f"{why}; {fix}")
    return to_matrix(frame)


def _frame_matrix(solid: Any) -> np.ndarray:
    """A solid's frame in its parent solid (or, at the top, in the base frame B_i)."""
    return _rigid_matrix(getattr(solid, "frame", None), "give the solid a proper rigid frame")


def _positive(obj: Any, names: Iterable[str]) -> None:
    for name in names:
        value = getattr(obj, name)
        if value is None or not math.isfinite(value) or value <= 0.0:
            raise _fail(obj, f"{obj.eClass.name}.{name} is {value}; it must be a positive length in metres")


def _polygon(radius: float, n: int, circumscribed: bool) -> list[tuple[float, float]]:
    rho = radius / math.cos(math.pi / n) if circumscribed else radius
    return [(rho * math.cos(2 * math.pi * k / n), rho * math.sin(2 * math.pi * k / n)) for k in range(n)]


@lru_cache(maxsize=512)
def _prism_triangles(n: int) -> np.ndarray:
    """Triangles of a prism over an n-gon: vertices 0..n-1 bottom, n..2n-1 top."""
    k = np.arange(1, n - 1)
    bottom = np.column_stack([np.zeros_like(k), k + 1, k])  # facing -axis
    top = np.column_stack([np.full_like(k, n), n + k, n + k + 1])  # facing +axis
    i = np.arange(n)
    j = (i + 1) % n
    sides = np.vstack([np.column_stack([i, j, n + j]), np.column_stack([i, n + j, n + i])])
    # shared by the cache: never modified (manifold3d refuses read-only arrays)
    return np.ascontiguousarray(np.vstack([bottom, top, sides]), dtype=np.uint64)


def _extrude(poly: np.ndarray, u: np.ndarray, v: np.ndarray, d: np.ndarray, lo: float, hi: float) -> Manifold:
    """The right prism over a convex polygon given counter-clockwise in (u, v)
    coordinates (u x v = d), from lo to hi along d; built in double precision
    (manifold3d's cross sections round to a fixed grid). Empty if degenerate."""
    base = np.outer(poly[:, 0], u) + np.outer(poly[:, 1], v)
    verts = np.vstack([base + lo * d, base + hi * d])
    return Manifold(Mesh64(vert_properties=np.ascontiguousarray(verts, dtype=np.float64),
                           tri_verts=_prism_triangles(len(poly))))


_X, _Y, _Z = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])


def _prism_manifold(polygon: list[tuple[float, float]], length: float) -> Manifold:
    """A right prism over a convex counter-clockwise polygon in the xy plane, along z,
    centred on z = 0."""
    m = _extrude(np.asarray(polygon, dtype=np.float64), _X, _Y, _Z, -length / 2.0, length / 2.0)
    if m.is_empty():  # cannot happen for a valid polygon; guards the construction
        raise ValueError(f"prism construction failed: {m.status()}")
    return m


@dataclass
class _Built:
    """A built CSG node: its manifold (in the component's base frame) and, for a
    primitive, the directions along which it is a prism (for convex pieces)."""

    manifold: Manifold
    prism_axes: list[np.ndarray] = field(default_factory=list)
    # memo of _prism(): unset, None (not a prism) or (axis, extent, centre)
    prism_memo: Any = field(default=False, repr=False)


def _build(solid: Any, parent: np.ndarray, positive: bool, base_dir: Path | None) -> _Built:
    if solid is None:
        raise ModelError("a solid is missing (a component or boolean operand has none)")
    M = parent @ _frame_matrix(solid)
    kind = solid.eClass.name
    R = M[:3, :3]
    if kind == "Box":
        _positive(solid, ("sx", "sy", "sz"))
        m = Manifold.cube([solid.sx, solid.sy, solid.sz], True).transform(_affine(M))
        return _Built(m, [R[:, 0].copy(), R[:, 1].copy(), R[:, 2].copy()])
    if kind == "Cylinder":
        _positive(solid, ("radius", "length"))
        n = cylinder_segments(solid.radius)
        m = _prism_manifold(_polygon(solid.radius, n, circumscribed=not positive), solid.length)
        return _Built(m.transform(_affine(M)), [R[:, 2].copy()])
    if kind == "Sphere":
        _positive(solid, ("radius",))
        n = cylinder_segments(solid.radius)
        r = solid.radius if positive else solid.radius / math.cos(math.pi / n) ** 2
        return _Built(Manifold.sphere(r, n).transform(_affine(M)))
    if kind == "MeshFile":
        return _Built(_mesh_file(solid, base_dir).transform(_affine(M)))
    if kind in ("Union", "Difference", "Intersection"):
        operands = list(solid.operands)
        if len(operands) < 2:
            raise _fail(solid, f"a {kind} needs at least two operands, it has {len(operands)}")
        built = [
            _build(op, M, positive if (kind != "Difference" or i == 0) else not positive, base_dir)
            for i, op in enumerate(operands)
        ]
        ms = [b.manifold for b in built]
        if kind == "Union":
            result = Manifold.batch_boolean(ms, _op("Add"))
        elif kind == "Intersection":
            result = Manifold.batch_boolean(ms, _op("Intersect"))
        else:
            result = ms[0] - Manifold.batch_boolean(ms[1:], _op("Add"))
        if result.is_empty() or result.volume() <= _EMPTY_VOLUME:
            raise _fail(solid, f"the {kind} gives an empty solid; check the operands' sizes and frames")
        return _Built(result)
    raise _fail(solid, f"unknown solid kind {kind}")


def _op(name: str) -> Any:
    from manifold3d import OpType

    return getattr(OpType, name)


def _mesh_file(solid: Any, base_dir: Path | None) -> Manifold:
    if not solid.path:
        raise _fail(solid, "MeshFile.path is empty; give the STL or OBJ file relative to the model file")
    scale = 1.0 if solid.scale is None else solid.scale
    if not math.isfinite(scale) or scale <= 0.0:
        raise _fail(solid, f"MeshFile.scale is {scale}; it must be positive")
    path = Path(solid.path)
    if not path.is_absolute():
        path = (base_dir or Path.cwd()) / path
    if not path.is_file():
        raise _fail(solid, f"the mesh file {path} does not exist; fix MeshFile.path (relative to the model file)")
    try:
        loaded = trimesh.load(str(path), force="mesh")
    except Exception as exc:  # trimesh raises many kinds for a bad file
        raise _fail(solid, f"cannot read the mesh file {path}: {exc}") from exc
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise _fail(solid, f"the mesh file {path} holds no triangles")
    loaded.merge_vertices()
    m = to_manifold(loaded)
    if m.is_empty():
        raise _fail(solid, f"the mesh in {path} is not a closed, oriented 2-manifold ({m.status()}); repair it")
    if m.volume() < 0.0:
        raise _fail(solid, f"the mesh in {path} is inside out; flip its faces")
    return m.scale([scale, scale, scale])


def solid_manifold(solid: Any, base_dir: Path | None = None) -> Manifold:
    """The manifold3d solid of a CSG tree in the component's base frame (m)."""
    return _build(solid, np.eye(4), True, base_dir).manifold


def solid_mesh(solid: Any, base_dir: Path | None = None) -> trimesh.Trimesh:
    """The closed triangle mesh of a CSG tree, in the component's base frame (m).

    ``base_dir`` is the folder that ``MeshFile`` paths are relative to (the
    model file's folder; the working directory when ``None``). Bad solids
    (non-positive sizes, a missing or broken mesh file, a boolean that gives an
    empty solid, an improper frame) raise :class:`ModelError` located at the
    offending element.
    """
    return to_trimesh(solid_manifold(solid, base_dir))


def model_dir(obj: Any) -> Path | None:
    """The folder of the model file that holds ``obj`` (None when not saved)."""
    resource = getattr(obj, "eResource", None)
    if resource is None or resource.uri is None:
        return None
    plain = resource.uri.plain
    if not plain:
        return None
    return Path(plain).resolve().parent


# --------------------------------------------------------------------------- cache


@dataclass
class _Entry:
    local: trimesh.Trimesh
    pieces: list[trimesh.Trimesh] | None = None
    world_key: tuple[float, ...] | None = None
    world: trimesh.Trimesh | None = None
    world_pieces: list[trimesh.Trimesh] | None = None
    pieces_key: tuple[float, ...] | None = None


# keyed by the component object itself, weakly: an entry goes when its model does
_CACHE: weakref.WeakKeyDictionary[Any, _Entry] = weakref.WeakKeyDictionary()


def clear_cache(component: Any = None) -> None:
    """Forget the cached meshes of ``component`` (of every component when None).

    Call it after editing a component's solid; a changed base frame is noticed
    without it.
    """
    if component is None:
        _CACHE.clear()
    else:
        _CACHE.pop(component, None)


def _entry(component: Any) -> _Entry:
    entry = _CACHE.get(component)
    if entry is not None:
        return entry
    if component.solid is None:
        raise _fail(component, f"component {component.name} has no solid; give it a CSG solid")
    local = solid_mesh(component.solid, model_dir(component))
    entry = _Entry(local)
    _CACHE[component] = entry
    return entry


def _base_key(component: Any) -> tuple[float, ...]:
    b = component.base
    if b is None:
        return (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    return (b.x, b.y, b.z, b.qw, b.qx, b.qy, b.qz)


def _base_matrix(component: Any) -> np.ndarray:
    """The component's base frame B_i in the world frame of the assembled product."""
    return _rigid_matrix(component.base, "give the component a proper base frame")


def _placed(mesh: trimesh.Trimesh, M: np.ndarray) -> trimesh.Trimesh:
    """A new mesh with the vertices of ``mesh`` mapped by the rigid transform ``M``."""
    verts = np.asarray(mesh.vertices) @ M[:3, :3].T + M[:3, 3]
    return trimesh.Trimesh(vertices=verts, faces=np.asarray(mesh.faces).copy(), process=False)


def component_mesh(component: Any, world: bool = True) -> trimesh.Trimesh:
    """The component's solid as a mesh (m): placed in the world frame of the
    assembled product by its base frame when ``world``, else in the base frame.

    The mesh is cached per component and shared: do not modify it (``copy()`` it).
    """
    entry = _entry(component)
    if not world:
        return entry.local
    key = _base_key(component)
    if entry.world is None or entry.world_key != key:
        entry.world, entry.world_key = _placed(entry.local, _base_matrix(component)), key
    return entry.world


def convex_pieces(component: Any, world: bool = True) -> list[trimesh.Trimesh]:
    """The component's solid split into convex meshes whose union is the solid.

    In the world frame of the assembled product when ``world``, else in the
    component's base frame (m). Holes stay open (see the module notes for the
    method and its tolerance). Cached with the component's mesh; do not modify.
    """
    entry = _entry(component)
    if entry.pieces is None:
        built = _pieces(component.solid, np.eye(4), True, model_dir(component))
        entry.pieces = [to_trimesh(p.manifold) for p in built]
    if not world:
        return entry.pieces
    key = _base_key(component)
    if entry.world_pieces is None or entry.pieces_key != key:
        B = _base_matrix(component)
        entry.world_pieces, entry.pieces_key = [_placed(p, B) for p in entry.pieces], key
    return entry.world_pieces


# --------------------------------------------------------------------------- convex pieces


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
