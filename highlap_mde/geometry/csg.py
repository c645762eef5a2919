"""CSG solids of the assembly model as triangle meshes, built and cached per component.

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
* :func:`cached` / :func:`world_cached` -- what else derives from a component's
  solid (its convex pieces, :mod:`highlap_mde.geometry.convex`), kept in the same
  cache.
* :func:`component_centre`, :func:`component_facets` -- the centre of mass, the
  triangles and their normals of the component's solid placed in the world, as trimesh
  gives them for :func:`component_mesh`, without making the mesh.

trimesh is imported when a mesh is made: the planner needs the solids, their convex
pieces and centres of mass only, and pays for no trimesh (nor its scipy modules) then.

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

The convex decomposition of the same solids is :mod:`highlap_mde.geometry.convex`.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np
from manifold3d import Manifold, Mesh64

from highlap_mde._fork import note_native_threads
from highlap_mde.errors import ModelError
from highlap_mde.model.frames import rigidity_error, to_matrix
from highlap_mde.model.resource import location

if TYPE_CHECKING:
    import trimesh

__all__ = [
    "CHORD_TOLERANCE",
    "MIN_SEGMENTS",
    "MAX_SEGMENTS",
    "cylinder_segments",
    "solid_mesh",
    "solid_manifold",
    "component_mesh",
    "component_centre",
    "component_facets",
    "clear_cache",
    "cached",
    "world_cached",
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
# a solid (or a convex piece of one) smaller than this (m^3) is empty: a sliver of a cut
_EMPTY_VOLUME = 1e-15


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
    verts, faces = _arrays(m)
    return _trimesh(verts, faces)


def _arrays(m: Manifold) -> tuple[np.ndarray, np.ndarray]:
    """The vertices (n, 3) and triangles (k, 3) of a manifold3d solid, as
    :func:`to_trimesh` hands them to trimesh (double precision, own copies)."""
    mesh = m.to_mesh64()
    verts = np.asarray(mesh.vert_properties, dtype=float)[:, :3]
    faces = np.asarray(mesh.tri_verts, dtype=np.int64)
    return verts.copy(), faces.copy()


def _trimesh(vertices: np.ndarray, faces: np.ndarray) -> trimesh.Trimesh:
    import trimesh  # imported when a mesh is made (see the module notes)

    return trimesh.Trimesh(vertices=vertices, faces=faces, process=False)


def _vertices(m: Manifold) -> np.ndarray:
    """The vertex positions (n, 3) of a manifold3d solid, in double precision."""
    return np.asarray(m.to_mesh64().vert_properties, dtype=float)[:, :3]


def to_manifold(mesh: trimesh.Trimesh) -> Manifold:
    """A closed trimesh as a manifold3d solid; an empty Manifold when it is not closed."""
    note_native_threads("manifold3d")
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
    note_native_threads("manifold3d")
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
    note_native_threads("manifold3d")  # the kernel's first operation starts its worker thread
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
        import trimesh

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
    # the solid's vertices (n, 3) and triangles (k, 3) in the base frame (see _arrays)
    vertices: np.ndarray
    faces: np.ndarray
    # name -> a value derived from the solid alone (base frame)
    derived: dict[str, Any] = field(default_factory=dict)
    # name -> (the base frame it was placed by, the value in the world)
    placed: dict[str, tuple[tuple[float, ...], Any]] = field(default_factory=dict)
    _mesh: trimesh.Trimesh | None = None

    @property
    def local(self) -> trimesh.Trimesh:
        """The solid as a trimesh in the base frame (made on first use: see the module notes)."""
        if self._mesh is None:
            self._mesh = _trimesh(self.vertices.copy(), self.faces.copy())
        return self._mesh


# keyed by the component object itself, weakly: an entry goes when its model does
_CACHE: weakref.WeakKeyDictionary[Any, _Entry] = weakref.WeakKeyDictionary()

_T = TypeVar("_T")


def clear_cache(component: Any = None) -> None:
    """Forget the cached meshes (and whatever else is :func:`cached` from them) of
    ``component``, of every component when None.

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
    vertices, faces = _arrays(solid_manifold(component.solid, model_dir(component)))
    entry = _Entry(vertices, faces)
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
    return _trimesh(verts, np.asarray(mesh.faces).copy())


def cached(component: Any, name: str, make: Callable[[], _T]) -> _T:
    """``make()``, computed once per component and kept with its mesh under ``name``.

    For values that follow from the component's solid alone (so in its base frame);
    :func:`clear_cache` forgets them with the mesh. The component's solid is meshed
    (and checked) first, so a bad solid is reported as by :func:`component_mesh`.
    """
    entry = _entry(component)
    if name not in entry.derived:
        entry.derived[name] = make()
    return entry.derived[name]


def world_cached(component: Any, name: str, place: Callable[[np.ndarray], _T]) -> _T:
    """``place(B)`` for the component's base frame B_i (a 4x4 rigid matrix, base frame
    to world), kept under ``name`` until B_i changes (or :func:`clear_cache`).

    An improper base frame is a :class:`ModelError` located at the frame.
    """
    entry = _entry(component)
    key = _base_key(component)
    hit = entry.placed.get(name)
    if hit is None or hit[0] != key:
        hit = entry.placed[name] = (key, place(_base_matrix(component)))
    return hit[1]


def component_mesh(component: Any, world: bool = True) -> trimesh.Trimesh:
    """The component's solid as a mesh (m): placed in the world frame of the
    assembled product by its base frame when ``world``, else in the base frame.

    The mesh is cached per component and shared: do not modify it (``copy()`` it).
    """
    local = _entry(component).local
    if not world:
        return local
    return world_cached(component, "mesh", lambda B: _placed(local, B))


def component_centre(component: Any) -> np.ndarray:
    """The centre of mass (m, world frame) of the component's solid placed by its base
    frame: what ``component_mesh(component)`` gives as ``center_mass`` when it
    ``is_volume``, else the centre of its bounding box -- the same values, bit for bit
    (the same arithmetic as trimesh's), without making a trimesh. Cached with the mesh."""
    entry = _entry(component)
    return world_cached(component, "centre", lambda B: _centre(_world_vertices(component), entry.faces))


def component_facets(component: Any) -> tuple[np.ndarray, np.ndarray]:
    """The triangles (k, 3, 3) of the component's solid placed by its base frame and
    their unit normals (k, 3; zero for a degenerate triangle): ``component_mesh(component)``'s
    ``triangles`` and ``face_normals``, bit for bit, without making a trimesh. Cached with
    the mesh and shared: do not modify them."""
    entry = _entry(component)

    def place(B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        triangles = _world_vertices(component)[entry.faces]
        vectors = triangles[:, 1:, :] - triangles[:, :2, :]
        crosses = np.cross(vectors[:, 0], vectors[:, 1])
        # trimesh.util.unitize(crosses, check_valid=True), padded with zeros where invalid
        norm = np.sqrt(np.dot(crosses * crosses, [1.0] * 3))
        valid = norm > _TOL_ZERO
        norm[valid] **= -1
        unit = crosses * norm.reshape((-1, 1))
        normals = unit[valid]
        if not valid.all():
            padded = np.zeros((len(triangles), 3), dtype=np.float64)
            padded[valid] = normals
            normals = padded
        return triangles, normals

    return world_cached(component, "facets", place)


#: trimesh's zero of a vector's length (``trimesh.util.TOL_ZERO``)
_TOL_ZERO = float(np.finfo(np.float64).resolution * 100)


def _world_vertices(component: Any) -> np.ndarray:
    """The vertices of the component's solid placed by its base frame, as
    :func:`component_mesh` places them."""
    entry = _entry(component)
    return world_cached(component, "vertices", lambda B: entry.vertices @ B[:3, :3].T + B[:3, 3])


def _centre(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """``mesh.center_mass if mesh.is_volume else mesh.bounds.mean(axis=0)`` of the trimesh
    of ``vertices`` and ``faces``, computed as trimesh 4 does it (``triangles.mass_properties``:
    the surface integrals about the centre of the bounding box of a sample of triangles;
    ``is_volume``: watertight, consistently wound, a finite centre and a positive volume)."""
    triangles = vertices.view(np.ndarray)[faces]
    vectors = triangles[:, 1:, :] - triangles[:, :2, :]
    crosses = np.cross(vectors[:, 0], vectors[:, 1])  # of the triangles before the offset
    centre = None
    volume = 0.0
    if len(triangles):
        sample = triangles[:: len(triangles) // 10 + 1].reshape((-1, 3))
        offset = (sample.min(axis=0) + sample.max(axis=0)) / 2.0
        t = triangles - offset
        f1 = t[:, 0, :] + t[:, 1, :] + t[:, 2, :]
        squares = t[:, 0, :] ** 2 + t[:, 1, :] ** 2
        f2 = squares + t[:, 0, :] * t[:, 1, :] + t[:, 2, :] * f1
        integral = np.zeros((4, len(f1)))
        integral[0] = crosses[:, 0] * f1[:, 0]
        integral[1:4] = (crosses * f2).T
        integrated = integral.sum(axis=1) / np.array([6, 24, 24, 24], dtype=np.float64)
        volume = integrated[0]
        centre = integrated[1:4] / volume + offset
    if centre is not None and _closed(faces) and np.isfinite(centre).all() and volume > 0.0:
        return centre
    used = np.zeros(len(vertices), dtype=bool)
    used[faces] = True
    in_mesh = vertices[used]
    return np.array([in_mesh.min(axis=0), in_mesh.max(axis=0)]).mean(axis=0)


def _closed(faces: np.ndarray) -> bool:
    """trimesh's ``is_watertight and is_winding_consistent``: every edge is in exactly two
    triangles, once in each direction."""
    directed = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2).astype(np.int64)
    n = int(directed.max(initial=0)) + 1
    codes = np.sort(directed[:, 0] * n + directed[:, 1])
    if len(codes) == 0 or np.any(codes[1:] == codes[:-1]):
        return False  # an edge twice in one direction (or no triangles)
    undirected = np.sort(np.sort(directed, axis=1) @ np.array([n, 1], dtype=np.int64))
    _, counts = np.unique(undirected, return_counts=True)
    return bool(np.all(counts == 2))
