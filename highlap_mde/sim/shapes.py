"""Collision shapes for the simulator, built from a component's CSG solid.

Units are metres; every piece is placed in the component's base frame B_i.

The planner's exact convex decomposition (``geometry``) keeps every hole open but
gives hundreds of pieces per part, and contact count is what a physics step costs
(``docs/simulation.md``). Here the pieces are built for the simulator instead:

* a ``Box`` or ``Cylinder`` is one primitive piece (pybullet ``GEOM_BOX`` /
  ``GEOM_CYLINDER``, which keep their outer size under the collision margin);
* a ``Union`` is the pieces of its operands (overlaps inside one rigid body do not
  matter to the contact solver);
* a ``Difference`` of a box and cylinders parallel to one of its axes (plates with
  holes and counterbores) becomes boxes: the plate is cut into z layers at every
  cylinder end; each hole axis owns a square *cell*; outside the cells the plate is
  a few merged boxes, and inside a cell each layer with a hole is a **ring of N box
  tiles** whose inner faces lie exactly at the hole's radius (their planes are the
  edges of a regular N-gon circumscribed about the hole). A shaft of radius r_s in a
  hole of radius r_h therefore keeps the model's radial clearance r_h - r_s toward
  every face and at most r_h / cos(pi / N) - r_s toward a corner of the N-gon;
* anything else falls back to the exact convex decomposition (``mesh`` pieces).

Mass properties never come from the pieces: :func:`mass_properties` integrates
the exact solid mesh.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from highlap_mde.geometry.convex import convex_pieces
from highlap_mde.geometry.csg import component_mesh
from highlap_mde.model.frames import rot_to_quat, to_matrix

__all__ = ["Piece", "MassProperties", "sim_pieces", "mass_properties", "ring_tiles", "hole_tiles_extra_mm",
           "URDF_MESH_MARGIN", "shrunk_hull"]

#: The collision margin (m) pybullet's URDF loader gives every convex hull of a mesh; in a
#: link of several collision pieces (a compound) ``changeDynamics(collisionMargin=...)`` does
#: not reach it (measured: a 10 mm mesh box beside a box piece reports its top at 11 mm before
#: and after setting 0.1 mm; alone it takes the 0.1 mm). Mesh pieces are written shrunk by the
#: margin that will inflate them (:func:`shrunk_hull`).
URDF_MESH_MARGIN = 0.001


@dataclass(frozen=True)
class Piece:
    """One convex collision piece in the component's base frame.

    ``kind`` is ``box`` (``size`` = half extents), ``cylinder`` (``size`` =
    (radius, length), axis along the piece's z) or ``mesh`` (``vertices`` and
    ``faces`` of a convex hull); ``pose`` is the 4x4 placement of the piece in the
    base frame (m).
    """

    kind: str
    size: tuple[float, ...]
    pose: np.ndarray
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None

    @property
    def position(self) -> tuple[float, float, float]:
        p = self.pose[:3, 3]
        return (float(p[0]), float(p[1]), float(p[2]))

    @property
    def quaternion_xyzw(self) -> tuple[float, float, float, float]:
        """The orientation in pybullet's (x, y, z, w) order."""
        w, x, y, z = rot_to_quat(self.pose[:3, :3])
        return (x, y, z, w)


@dataclass(frozen=True)
class MassProperties:
    """Mass (kg), centre of mass (m, base frame), principal moments (kg m^2) and the
    rotation whose columns are the principal axes (base frame)."""

    mass: float
    com: np.ndarray
    principal: np.ndarray
    axes: np.ndarray


def hole_tiles_extra_mm(radius: float, n: int) -> float:
    """How much farther (mm) a corner of the N-gon of tiles lies than the hole's radius."""
    return 1000.0 * radius * (1.0 / math.cos(math.pi / n) - 1.0)


def _solid_matrix(solid: Any) -> np.ndarray:
    if isinstance(solid, _Placed):
        return solid.T
    return to_matrix(solid.frame) if solid.frame is not None else np.eye(4)


def _kind(solid: Any) -> str:
    return str(solid.eClass.name)


def sim_pieces(component: Any, tiles: int = 16, recess: float = 0.0) -> list[Piece]:
    """The simulator's collision pieces of ``component`` (base frame), ``tiles``
    boxes per hole ring (a multiple of 4, at least 8); a ring's small tiles end ``recess``
    metres short of a plate's face (see :func:`_plate`)."""
    if tiles < 8 or tiles % 4:
        raise ValueError(f"hole rings need a multiple of 4 tiles, at least 8 (got {tiles})")
    if not 0.0 <= recess < 1e-3:
        raise ValueError(f"a hole ring's recess must lie in [0, 1 mm) (got {recess})")
    pieces = _pieces(component.solid, np.eye(4), tiles, recess)
    if pieces is None:
        return [Piece("mesh", (), np.eye(4), np.asarray(m.vertices, float), np.asarray(m.faces, int))
                for m in convex_pieces(component, world=False)]
    return pieces


def shrunk_hull(vertices: np.ndarray, by: float) -> np.ndarray:
    """The vertices of the convex hull of ``vertices`` with every face moved ``by`` metres
    inward along its normal (what Bullet's ``btConvexHullComputer`` calls shrinking):
    the hull inflated by a collision margin ``by`` then has the original faces, its
    convex edges rounded. A piece thinner than that shrinks by at most 45 % of its
    inradius, so it never vanishes."""
    from scipy.optimize import linprog
    from scipy.spatial import ConvexHull, HalfspaceIntersection

    hull = ConvexHull(np.asarray(vertices, float))
    eq = hull.equations  # n . x + d <= 0 inside, |n| = 1
    # the Chebyshev centre: the deepest interior point and its depth (the inradius)
    res = linprog(np.r_[np.zeros(3), -1.0], A_ub=np.c_[eq[:, :3], np.ones(len(eq))], b_ub=-eq[:, 3],
                  bounds=[(None, None)] * 3 + [(0.0, None)], method="highs")
    if not res.success or res.x[3] <= 0.0:
        return np.asarray(vertices, float)
    centre, inradius = res.x[:3], float(res.x[3])
    shift = min(by, 0.45 * inradius)
    moved = eq.copy()
    moved[:, 3] += shift
    points = HalfspaceIntersection(moved, centre).intersections
    return np.asarray(ConvexHull(points).points[ConvexHull(points).vertices], float)


def _pieces(solid: Any, parent: np.ndarray, tiles: int, recess: float = 0.0) -> list[Piece] | None:
    M = parent @ _solid_matrix(solid)
    kind = _kind(solid)
    if kind == "Box":
        return [Piece("box", (solid.sx / 2, solid.sy / 2, solid.sz / 2), M)]
    if kind == "Cylinder":
        return [Piece("cylinder", (solid.radius, solid.length), M)]
    if kind == "Union":
        out: list[Piece] = []
        for op in solid.operands:
            sub = _pieces(op, M, tiles, recess)
            if sub is None:
                return None
            out.extend(sub)
        return out
    if kind == "Difference":
        plate = _plate(solid, M, tiles, recess)
        return plate if plate is not None else _cut_union(solid, M, tiles, recess)
    return None


@dataclass
class _Cut:
    """A Difference of one positive operand and the cylinders that cut it (the shape
    :func:`_plate` reads: ``operands``, ``frame``, ``eClass.name``)."""

    operands: list[Any]
    frame: Any = None

    class eClass:  # noqa: N801 - mirrors the metamodel's reflective name
        name = "Difference"


def _flat_union(solid: Any) -> list[Any]:
    """The boxes and cylinders of ``solid`` (itself or its nested Union operands), each
    with its frame made relative to ``solid``'s parent; [] if any other kind is in it."""
    if _kind(solid) in ("Box", "Cylinder"):
        return [(solid, _solid_matrix(solid))]
    if _kind(solid) != "Union":
        return []
    out: list[tuple[Any, np.ndarray]] = []
    U = _solid_matrix(solid)
    for op in solid.operands:
        sub = _flat_union(op)
        if not sub:
            return []
        out.extend((leaf, U @ T) for leaf, T in sub)
    return out


def _extent(kind: str, solid: Any, T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The axis-aligned bounds of a box or cylinder placed by ``T``."""
    half = (np.array([solid.sx, solid.sy, solid.sz]) / 2 if kind == "Box"
            else np.array([solid.radius, solid.radius, solid.length / 2]))
    corners = np.array([[x, y, z, 1.0] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * np.r_[half, 1.0]
    pts = (T @ corners.T)[:3].T
    return pts.min(axis=0), pts.max(axis=0)


def _cut_union(solid: Any, M: np.ndarray, tiles: int, recess: float = 0.0) -> list[Piece] | None:
    """A Union of boxes and cylinders minus cylinders (a housing with a bored boss), cut
    operand by operand: a box with the cylinders through it is a plate (:func:`_plate`),
    a cylinder with coaxial ones is an annulus of box tiles (:func:`_annulus`), an operand
    no cylinder reaches is its own piece; None when a cylinder cuts an operand otherwise."""
    ops = list(solid.operands)
    cutters = ops[1:]
    if not ops or any(_kind(c) != "Cylinder" for c in cutters):
        return None
    leaves = _flat_union(ops[0])
    if not leaves:
        return None
    cuts = [(c, _solid_matrix(c)) for c in cutters]
    out: list[Piece] = []
    for leaf, T in leaves:
        lo, hi = _extent(_kind(leaf), leaf, T)
        hitting = []
        for c, C in cuts:
            clo, chi = _extent("Cylinder", c, C)
            if np.all(clo < hi - 1e-12) and np.all(chi > lo + 1e-12):
                hitting.append((c, C))
        if not hitting:
            out.extend(_pieces(_Placed(leaf, T), M, tiles, recess) or [])
            continue
        if _kind(leaf) == "Box":
            # the plate in the leaf's frame: the cylinders' frames relative to it
            Tinv = np.linalg.inv(T)
            shim = _Cut([_Placed(leaf, np.eye(4))] + [_Placed(c, Tinv @ C) for c, C in hitting])
            sub = _plate(shim, M @ T, tiles)
        else:
            sub = _annulus(leaf, T, hitting, M, tiles)
        if sub is None:
            return None
        out.extend(sub)
    return out


class _Placed:
    """A box or cylinder of the model at another frame (``frame`` a 4x4 matrix)."""

    def __init__(self, solid: Any, T: np.ndarray) -> None:
        self.solid = solid
        self.T = T
        self.eClass = solid.eClass

    def __getattr__(self, name: str) -> Any:
        return getattr(self.solid, name)


def _annulus(cyl: Any, T: np.ndarray, cutters: list[tuple[Any, np.ndarray]], M: np.ndarray,
             tiles: int) -> list[Piece] | None:
    """A cylinder minus coaxial cylinders, per layer along its axis: a full cylinder where
    nothing cuts it, else N boxes whose inner faces touch the hole's circle (the regular
    N-gon circumscribed about it, as in a plate's ring) and whose outer corners lie on the
    cylinder's circle (the inscribed N-gon); None when a cutter is not coaxial or not narrower."""
    Tinv = np.linalg.inv(T)
    half = cyl.length / 2
    holes: list[tuple[float, float, float]] = []
    for c, C in cutters:
        L = Tinv @ C
        if abs(abs(L[2, 2]) - 1.0) > 1e-9 or np.hypot(L[0, 3], L[1, 3]) > 1e-9 or c.radius >= cyl.radius:
            return None
        lo, hi = max(L[2, 3] - c.length / 2, -half), min(L[2, 3] + c.length / 2, half)
        if hi > lo:
            holes.append((float(lo), float(hi), float(c.radius)))
    cuts = sorted({-half, half, *[h[0] for h in holes], *[h[1] for h in holes]})
    out: list[Piece] = []
    R = cyl.radius
    step = 2.0 * math.pi / tiles
    for w0, w1 in zip(cuts, cuts[1:], strict=False):
        if w1 - w0 <= 1e-12:
            continue
        mid, sw = (w0 + w1) / 2, (w1 - w0) / 2
        radius = max((h[2] for h in holes if h[0] <= mid <= h[1]), default=None)
        L = np.eye(4)
        L[2, 3] = mid
        if radius is None:
            out.append(Piece("cylinder", (R, 2 * sw), M @ T @ L))
            continue
        outer = R * math.cos(step / 2)
        if outer <= radius:
            return None
        for i in range(tiles):
            theta = i * step
            B = np.eye(4)
            ca, sa = math.cos(theta), math.sin(theta)
            B[:3, :3] = [[ca, -sa, 0.0], [sa, ca, 0.0], [0.0, 0.0, 1.0]]
            centre = (radius + outer) / 2
            B[:3, 3] = (centre * ca, centre * sa, mid)
            out.append(Piece("box", ((outer - radius) / 2, R * math.sin(step / 2), sw), M @ T @ B))
    return out


@dataclass
class _Hole:
    centre: tuple[float, float]
    radius: float
    lo: float
    hi: float


def _plate(solid: Any, M: np.ndarray, tiles: int, recess: float = 0.0) -> list[Piece] | None:
    """A box minus cylinders parallel to one of its axes, as boxes (None: not that shape).

    In a layer of ring tiles that reaches one of the plate's two faces, the small tiles
    between the ring's four strips and the hole's N-gon end ``recess`` metres short of
    that face: a flat face lying on the plate then touches the few large boxes around the
    cells and the strips, not every tile of every ring (two tiled faces on each other make
    a contact manifold per touching pair of boxes, hundreds of points). The strips stay
    flush so that a face pressed over a cell does not rock on its edge."""
    ops = list(solid.operands)
    if not ops or _kind(ops[0]) != "Box" or any(_kind(c) != "Cylinder" for c in ops[1:]):
        return None
    box = ops[0]
    B = _solid_matrix(box)  # box in the Difference's frame
    half = np.array([box.sx / 2, box.sy / 2, box.sz / 2])
    Binv = np.linalg.inv(B)
    axis: int | None = None
    holes: list[_Hole] = []
    for cyl in ops[1:]:
        C = Binv @ _solid_matrix(cyl)  # cylinder in box coordinates
        d = C[:3, 2]
        k = int(np.argmax(np.abs(d)))
        if abs(abs(d[k]) - 1.0) > 1e-9 or (axis is not None and k != axis):
            return None
        axis = k
        c = C[:3, 3]
        u, v = (k + 1) % 3, (k + 2) % 3
        lo, hi = c[k] - cyl.length / 2, c[k] + cyl.length / 2
        lo, hi = max(lo, -half[k]), min(hi, half[k])
        if hi <= lo:
            continue
        holes.append(_Hole((float(c[u]), float(c[v])), float(cyl.radius), float(lo), float(hi)))
    if axis is None:
        return [Piece("box", tuple(half), M @ B)]
    k = axis
    u, v = (k + 1) % 3, (k + 2) % 3  # a cyclic permutation: (u, v, w = k) stays right-handed
    P = np.zeros((4, 4))  # plate coordinates (u, v, w) -> box coordinates
    P[3, 3] = 1.0
    P[u, 0] = P[v, 1] = P[k, 2] = 1.0
    hu, hv, hw = half[u], half[v], half[k]
    # group coaxial holes (a counterbore and its hole) into one cell
    cells: dict[tuple[float, float], list[_Hole]] = {}
    for h in holes:
        key = (round(h.centre[0], 9), round(h.centre[1], 9))
        cells.setdefault(key, []).append(h)
    centres = list(cells)
    sizes: dict[tuple[float, float], float] = {}
    for c in centres:
        rmax = max(h.radius for h in cells[c])
        need = rmax * math.sqrt(2.0) / math.cos(math.pi / tiles)
        room = min(hu - abs(c[0]), hv - abs(c[1]))
        for o in centres:
            if o != c:
                room = min(room, max(abs(o[0] - c[0]), abs(o[1] - c[1])) / 2)
        a = min(room, 2.0 * rmax)
        if a < need - 1e-12:
            return None  # a hole too close to an edge or to another hole for a ring of boxes
        sizes[c] = a
    out: list[Piece] = []
    to_parent = M @ B @ P

    def add_box(cu: float, cv: float, cw: float, su: float, sv: float, sw: float, angle: float = 0.0) -> None:
        R = np.eye(4)
        ca, sa = math.cos(angle), math.sin(angle)
        R[:3, :3] = [[ca, -sa, 0.0], [sa, ca, 0.0], [0.0, 0.0, 1.0]]
        R[:3, 3] = (cu, cv, cw)
        out.append(Piece("box", (su, sv, sw), to_parent @ R))

    # outside the cells: the plate's rectangle minus the cell squares, as merged boxes
    for (u0, u1, v0, v1) in _rectangles((-hu, hu, -hv, hv), [(c[0] - sizes[c], c[0] + sizes[c],
                                                                c[1] - sizes[c], c[1] + sizes[c]) for c in centres]):
        add_box((u0 + u1) / 2, (v0 + v1) / 2, 0.0, (u1 - u0) / 2, (v1 - v0) / 2, hw)
    # inside each cell: per layer, a solid square or a ring of tiles
    for c in centres:
        a = sizes[c]
        cuts = sorted({-hw, hw, *[h.lo for h in cells[c]], *[h.hi for h in cells[c]]})
        layers: list[tuple[float, float, float | None]] = []
        for w0, w1 in zip(cuts, cuts[1:], strict=False):
            if w1 - w0 <= 1e-12:
                continue
            mid = (w0 + w1) / 2
            radius = max((h.radius for h in cells[c] if h.lo <= mid <= h.hi), default=None)
            if layers and layers[-1][2] == radius:
                layers[-1] = (layers[-1][0], w1, radius)
            else:
                layers.append((w0, w1, radius))
        for w0, w1, radius in layers:
            cw, sw = (w0 + w1) / 2, (w1 - w0) / 2
            if radius is None:
                add_box(c[0], c[1], cw, a, a, sw)
                continue
            lo = w0 + recess if abs(w0 + hw) < 1e-12 else w0
            hi = w1 - recess if abs(w1 - hw) < 1e-12 else w1
            if hi - lo < 1e-6:  # a layer thinner than the recesses: keep it whole
                lo, hi = w0, w1
            for k, (du, dv, su, sv, angle) in enumerate(ring_tiles(radius, a, tiles)):
                if k < 4:  # the four strips carry the face around the hole: flush
                    add_box(c[0] + du, c[1] + dv, (w0 + w1) / 2, su, sv, (w1 - w0) / 2, angle)
                else:
                    add_box(c[0] + du, c[1] + dv, (lo + hi) / 2, su, sv, (hi - lo) / 2, angle)
    return out


def ring_tiles(radius: float, a: float, n: int) -> list[tuple[float, float, float, float, float]]:
    """The N boxes (centre u, v; half extents radial, tangential; angle of the radial
    axis) that fill the square [-a, a]^2 outside the regular N-gon whose edges touch
    the circle of ``radius``: four strips beyond the faces at 0, 90, 180, 270 degrees
    and one box on each other face, covering the corners of the square [-r, r]^2."""
    r = radius
    tiles: list[tuple[float, float, float, float, float]] = [
        ((r + a) / 2, 0.0, (a - r) / 2, a, 0.0),
        (-(r + a) / 2, 0.0, (a - r) / 2, a, 0.0),
        (0.0, (r + a) / 2, r, (a - r) / 2, 0.0),
        (0.0, -(r + a) / 2, r, (a - r) / 2, 0.0),
    ]
    step = 2.0 * math.pi / n
    for i in range(n):
        theta = i * step
        if i % (n // 4) == 0:
            continue
        # the farthest point of the square [-r, r]^2 inside this face's sector
        angles = [theta - step / 2, theta + step / 2]
        diag = math.pi / 4 + (math.pi / 2) * math.floor(theta / (math.pi / 2))
        if angles[0] <= diag <= angles[1]:
            angles.append(diag)
        reach = max(r / max(abs(math.cos(p)), abs(math.sin(p))) for p in angles)
        depth = reach - r
        width = reach * math.tan(step / 2)
        centre = r + depth / 2
        tiles.append((centre * math.cos(theta), centre * math.sin(theta), depth / 2, width, theta))
    return tiles


def _rectangles(outer: tuple[float, float, float, float],
                holes: list[tuple[float, float, float, float]]) -> list[tuple[float, float, float, float]]:
    """``outer`` minus the axis-aligned ``holes`` (disjoint, inside it) as few
    rectangles: a grid at every hole edge, cells merged along u, then equal strips
    merged along v."""
    u0, u1, v0, v1 = outer
    us = sorted({u0, u1, *[h[0] for h in holes], *[h[1] for h in holes]})
    vs = sorted({v0, v1, *[h[2] for h in holes], *[h[3] for h in holes]})

    def free(a: float, b: float, c: float, d: float) -> bool:
        mu, mv = (a + b) / 2, (c + d) / 2
        return not any(h[0] <= mu <= h[1] and h[2] <= mv <= h[3] for h in holes)

    rows: list[tuple[float, float, list[tuple[float, float]]]] = []
    for c, d in zip(vs, vs[1:], strict=False):
        runs: list[tuple[float, float]] = []
        for a, b in zip(us, us[1:], strict=False):
            if not free(a, b, c, d):
                continue
            if runs and abs(runs[-1][1] - a) < 1e-12:
                runs[-1] = (runs[-1][0], b)
            else:
                runs.append((a, b))
        rows.append((c, d, runs))
    out: list[tuple[float, float, float, float]] = []
    open_: dict[tuple[float, float], float] = {}
    previous: list[tuple[float, float]] = []
    for c, _d, runs in rows:
        for run in previous:
            if run not in runs:
                out.append((run[0], run[1], open_.pop(run), c))
        for run in runs:
            if run not in open_:
                open_[run] = c
        previous = runs
    for run, start in open_.items():
        out.append((run[0], run[1], start, v1))
    return out


def mass_properties(component: Any) -> MassProperties:
    """Mass properties of ``component`` from its exact solid and the model's mass
    (uniform density), in its base frame."""
    mesh = component_mesh(component, world=False)
    volume = float(mesh.volume)
    if not volume > 0.0:
        raise ValueError(f"component {component.name}: its solid has no volume")
    mass = float(component.mass)
    com = np.asarray(mesh.center_mass, float)
    inertia = np.asarray(mesh.moment_inertia, float) * (mass / volume)  # trimesh: density 1, about the COM
    values, vectors = np.linalg.eigh(inertia)
    if np.linalg.det(vectors) < 0:
        vectors[:, 0] = -vectors[:, 0]
    return MassProperties(mass, com, values, vectors)
