"""The simulator's collision shapes: primitive pieces from the CSG, holes as rings of box tiles."""

from __future__ import annotations

import math

import numpy as np
import pybullet
import pytest
import trimesh
from manifold3d import Manifold, OpType

from highlap_mde._resources import data_dir
from highlap_mde.geometry.csg import component_mesh, to_manifold
from highlap_mde.model.resource import load
from highlap_mde.sim.config import SimulationConfigError, load_config
from highlap_mde.sim.shapes import hole_tiles_extra_mm, mass_properties, ring_tiles, sim_pieces
from highlap_mde.sim.urdf import part_urdf

CRANFIELD = load(data_dir("examples") / "cranfield" / "cranfield.assembly.xmi")
PARTS = {c.name: c for c in CRANFIELD.components}


def _union(pieces: list) -> Manifold:
    meshes = []
    for p in pieces:
        if p.kind == "box":
            m = trimesh.creation.box(extents=2 * np.asarray(p.size))
        else:
            m = trimesh.creation.cylinder(radius=p.size[0], height=p.size[1], sections=256)
        m.apply_transform(p.pose)
        meshes.append(to_manifold(m))
    return Manifold.batch_boolean(meshes, OpType.Add)


@pytest.mark.parametrize("name", sorted(PARTS))
def test_pieces_are_the_solid_with_its_holes_open(name: str) -> None:
    comp = PARTS[name]
    pieces = sim_pieces(comp, 16)
    assert all(p.kind in ("box", "cylinder") for p in pieces), "Cranfield's CSG is primitive: no mesh pieces"
    exact = to_manifold(component_mesh(comp, world=False))
    union = _union(pieces)
    extra = (union - exact).volume() * 1e9  # mm^3 of pieces outside the solid
    missing = (exact - union).volume() * 1e9
    # the exact mesh circumscribes each hole with many sides, the tiles with 16: the corners of the
    # 16-gon are the only material the pieces leave out; cylinders are meshed finer here than there
    corner_area = sum(r * r * (16 * math.tan(math.pi / 16) - math.pi) for r in _hole_radii(comp))
    assert extra < 12.0, f"{name}: {extra:.2f} mm^3 of pieces outside the solid"
    assert missing <= corner_area * 1e6 * 12.0 + 0.5, f"{name}: {missing:.2f} mm^3 of the solid not covered"


def _hole_radii(comp) -> list[float]:
    if comp.solid.eClass.name != "Difference":
        return []
    return [op.radius for op in list(comp.solid.operands)[1:]]


def test_piece_counts_stay_small() -> None:
    counts = {n: len(sim_pieces(c, 16)) for n, c in PARTS.items()}
    assert counts["Spacer1"] == 3 and counts["Axis"] == 4 and counts["Base"] == 4
    assert counts["Sideplate1"] == 5 * 16 + 12  # five rings and the plate around them
    assert sum(counts.values()) < 400  # the exact decomposition gives 664


def test_ring_tiles_end_short_of_a_plates_faces_and_the_rest_stays_flush() -> None:
    """With ``recess`` the small tiles of every ring stop that far inside the plate's faces;
    the ring's four strips and the boxes around the cells keep the faces, and the pieces
    still cover the solid (less the recessed slivers)."""
    recess = 2e-5
    comp = PARTS["Sideplate1"]
    flush, short = sim_pieces(comp, 16), sim_pieces(comp, 16, recess)
    assert len(flush) == len(short)

    def z_extent(p) -> tuple[float, float]:
        corners = np.array([[x, y, z, 1.0] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * np.r_[p.size, 1.0]
        z = (p.pose @ corners.T)[2]
        return float(z.min()), float(z.max())

    lo = min(z_extent(p)[0] for p in flush)
    hi = max(z_extent(p)[1] for p in flush)
    reaching = [p for p in short if abs(z_extent(p)[0] - lo) < 1e-9 and abs(z_extent(p)[1] - hi) < 1e-9]
    recessed = [p for p in short if all(p is not q for q in reaching)]
    assert len(recessed) == 5 * 12, "the twelve small tiles of each of the five rings, and nothing else, end short"
    for p in recessed:
        z0, z1 = z_extent(p)
        assert abs(z0 - (lo + recess)) < 1e-9 and abs(z1 - (hi - recess)) < 1e-9
    missing = (to_manifold(component_mesh(comp, world=False)) - _union(short)).volume() * 1e9
    ring_area = sum(16 * (2 * r) ** 2 - math.pi * r * r for r in _hole_radii(comp))  # the cells' squares, mm^2 / 1e6
    assert missing < ring_area * 1e6 * 2 * recess * 1e3 * 1.5 + 12.0
    with pytest.raises(ValueError, match="recess"):
        sim_pieces(comp, 16, 2e-3)


@pytest.mark.parametrize("n", [8, 12, 16, 24])
def test_ring_tiles_touch_the_hole_and_stay_in_their_cell(n: int) -> None:
    r, a = 0.0043, 0.0086
    tiles = ring_tiles(r, a, n)
    assert len(tiles) == n
    normals = np.array([[math.cos(2 * math.pi * k / n), math.sin(2 * math.pi * k / n)] for k in range(n)])
    grid = np.linspace(-1.0, 1.0, 41)
    touching = np.zeros(n, bool)
    for cu, cv, hr, ht, angle in tiles:
        radial = np.array([math.cos(angle), math.sin(angle)])
        tangent = np.array([-math.sin(angle), math.cos(angle)])
        pts = np.array([[cu, cv] + sr * hr * radial + st * ht * tangent for sr in grid for st in grid])
        support = pts @ normals.T  # every point of a tile lies outside the n-gon ...
        assert (support.max(axis=1) >= r - 1e-12).all()
        assert np.abs(pts).max() <= a + 1e-12  # ... and inside its square cell
        touching |= np.isclose(support, r, atol=1e-12).any(axis=0) & (np.abs(pts @ np.array([[0, -1], [1, 0]]) @ normals.T) <= r * math.tan(math.pi / n) + 1e-12).any(axis=0)
    assert touching.all(), "every face of the n-gon is a tile's face"
    # the faces' planes: the hole is the regular n-gon circumscribed about the circle
    assert hole_tiles_extra_mm(r, n) == pytest.approx(1000 * r * (1 / math.cos(math.pi / n) - 1))


def test_a_part_urdf_keeps_every_piece_and_the_solids_inertia(tmp_path) -> None:
    comp = PARTS["Sideplate1"]
    pieces = sim_pieces(comp, 16)
    mp = mass_properties(comp)
    assert mp.mass == pytest.approx(0.8021)
    urdf = tmp_path / "plate.urdf"
    urdf.write_text(part_urdf("plate", pieces, mp, [], (1, 1, 1, 1), static=False), encoding="utf-8")
    client = pybullet.connect(pybullet.DIRECT)
    try:
        body = pybullet.loadURDF(str(urdf), flags=pybullet.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client)
        # createCollisionShapeArray silently keeps only 16 children; the URDF loader keeps all
        assert len(pybullet.getCollisionShapeData(body, -1, physicsClientId=client)) == len(pieces) > 16
        info = pybullet.getDynamicsInfo(body, -1, physicsClientId=client)
        assert info[0] == pytest.approx(0.8021)
        assert sorted(info[2]) == pytest.approx(sorted(mp.principal), rel=1e-6)
    finally:
        pybullet.disconnect(client)


def test_a_workcell_description_without_a_block_is_a_located_error(tmp_path) -> None:
    bad = tmp_path / "workcell.json"
    data = load_config()
    del data["physics"]
    import json

    bad.write_text(json.dumps(data), encoding="utf-8")
    with pytest.raises(SimulationConfigError) as err:
        load_config(bad)
    assert str(bad) in str(err.value) and "physics" in str(err.value)
    bad.write_text("{", encoding="utf-8")
    with pytest.raises(SimulationConfigError) as err:
        load_config(bad)
    assert f"{bad}:1" in str(err.value)


def test_a_coarse_time_step_is_refused() -> None:
    data = load_config()
    data["physics"]["time_step"] = 1 / 240
    with pytest.raises(SimulationConfigError, match="time_step"):
        load_config(data)


def test_a_part_turned_about_its_axis_of_symmetry_is_compared_without_the_turn() -> None:
    """A screw driven home has turned about its axis: the pose compared with the assembled one
    keeps its swing and position and drops that turn (highlap_mde/sim/symmetry.py)."""
    from highlap_mde.sim.shapes import Piece
    from highlap_mde.sim.symmetry import symmetric_axis, untwisted

    def cyl(z: float) -> Piece:
        pose = np.eye(4)
        pose[2, 3] = z
        return Piece("cylinder", (0.002, 0.01), pose)

    axis = symmetric_axis([cyl(-0.005), cyl(0.0015)])
    assert axis is not None and np.allclose(axis[1], [0, 0, 1])
    off = cyl(0.0)
    off.pose[0, 3] = 0.001
    assert symmetric_axis([cyl(0.0), off]) is None  # not on one axis
    assert symmetric_axis([cyl(0.0), Piece("box", (0.01, 0.01, 0.01), np.eye(4))]) is None
    ref = np.eye(4)
    ref[:3, 3] = [0.1, 0.2, 0.01]
    c, s = math.cos(1.3), math.sin(1.3)
    turned = ref.copy()
    turned[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])  # 75 degrees about the axis
    assert np.allclose(untwisted(turned, ref, *axis), ref)
    tilt = np.eye(4)
    tilt[:3, :3] = np.array([[1, 0, 0], [0, math.cos(0.02), -math.sin(0.02)], [0, math.sin(0.02), math.cos(0.02)]])
    swung = untwisted(turned @ tilt, ref, *axis)  # the tilt (swing) stays an error
    angle = math.acos((np.trace(ref[:3, :3].T @ swung[:3, :3]) - 1) / 2)
    assert angle == pytest.approx(0.02, abs=1e-6)


MOTOR = load(data_dir("examples") / "motor" / "motor.assembly.xmi")


def test_a_part_the_relations_leave_free_to_turn_has_that_axis() -> None:
    """The motor's crank turns in its bore (a fits and an against face, nothing else): its
    turn about the bore's axis is no error of its pose; a part held by fits on several axes,
    the fixed component and a part with another kind of relation have no such axis."""
    from highlap_mde.model.resource import ModelSet
    from highlap_mde.sim.symmetry import free_axis

    motor = {c.name: c for c in MOTOR.components}
    point, axis = free_axis(motor["crank"], MOTOR)
    assert np.allclose(point, 0.0) and np.allclose(np.abs(axis), [0, 0, 1])
    assert free_axis(motor["case_right"], MOTOR) is None  # fixed
    assert free_axis(PARTS["Sideplate2"], CRANFIELD) is None  # five pegs on five axes
    assert free_axis(PARTS["SpacingPiece"], CRANFIELD) is None
    assert free_axis(PARTS["Pendulum"], CRANFIELD) is not None  # it swings on the Axis
    model = ModelSet().load(data_dir("examples") / "motor" / "motor.assembly.xmi")
    crank = next(c for c in model.components if c.name == "crank")
    ssr = next(s for r in model.relations if crank in (r.p, r.q) for s in r.ssrs if s.type.name == "against")
    ssr.type = ssr.type.eEnum.getEEnumLiteral("aligned")
    assert free_axis(crank, model) is None


@pytest.mark.parametrize("name", ["case_right", "gear"])
def test_a_bored_boss_and_a_bored_disc_are_box_tiles_with_the_hole_open(name: str) -> None:
    """The motor's housing (a Union of a plate, a boss and walls, minus the bore) and its
    gear (a disc minus its bore) are cut operand by operand into boxes: no convex hulls,
    whose margin pybullet's URDF loader sets on its own."""
    comp = next(c for c in MOTOR.components if c.name == name)
    pieces = sim_pieces(comp, 16)
    assert pieces and all(p.kind in ("box", "cylinder") for p in pieces)
    exact = to_manifold(component_mesh(comp, world=False))
    union = _union(pieces)
    extra = (union - exact).volume() * 1e9
    missing = (exact - union).volume() * 1e9
    # left out: the 16-gon corners of the bore (r 10.3 mm: 4.4 mm^2 of section) and the segments
    # between the boss's or disc's circle and its inscribed 16-gon (r 20 mm: 32 mm^2): the gear,
    # 8 mm thick, 290 mm^3; the housing's r 22 boss, 6 mm, and its 16 mm bore, 300 mm^3
    assert extra < 5.0, f"{name}: {extra:.2f} mm^3 of pieces outside the solid"
    assert missing < 320.0, f"{name}: {missing:.2f} mm^3 of the solid not covered"
    bore = next(f for f in comp.features if f.name.startswith("hole"))
    clearance = (union ^ Manifold.cylinder(0.2, float(bore.radius) - 1e-5, float(bore.radius) - 1e-5, 64)
                 .translate((0.0, 0.0, -0.1)))
    assert clearance.volume() * 1e9 < 1e-3, "a piece reaches into the bore"


def test_a_mesh_piece_is_shrunk_by_the_margin_the_urdf_loader_adds(tmp_path) -> None:
    """A convex hull loaded from a URDF is inflated by the loader's own margin, which
    changeDynamics does not change: written shrunk by it, its faces lie where the model's do."""
    from highlap_mde.sim.shapes import URDF_MESH_MARGIN, shrunk_hull

    cube = trimesh.creation.box(extents=(0.02, 0.02, 0.01))
    cube.apply_translation((0.0, 0.0, 0.005))
    # a part of several pieces is a compound: the margin set on it does not reach the hulls in it
    beside = '<collision><origin xyz="0.1 0 0"/><geometry><box size="0.01 0.01 0.01"/></geometry></collision>'

    def top(vertices: np.ndarray) -> float:
        hull = trimesh.Trimesh(vertices, process=True).convex_hull
        obj = tmp_path / f"p{len(list(tmp_path.iterdir()))}.obj"
        hull.export(obj)
        urdf = obj.with_suffix(".urdf")
        urdf.write_text(f'<robot name="p"><link name="p"><inertial><mass value="0"/><inertia ixx="0" ixy="0" '
                        f'ixz="0" iyy="0" iyz="0" izz="0"/></inertial><collision><geometry><mesh filename="{obj}"/>'
                        f'</geometry></collision>{beside}</link></robot>', encoding="utf-8")
        client = pybullet.connect(pybullet.DIRECT)
        try:
            body = pybullet.loadURDF(str(urdf), useFixedBase=True, physicsClientId=client)
            pybullet.changeDynamics(body, -1, collisionMargin=1e-4, physicsClientId=client)
            return float(pybullet.rayTest([0.003, 0.002, 0.05], [0.003, 0.002, -0.05], physicsClientId=client)[0][3][2])
        finally:
            pybullet.disconnect(client)

    assert top(cube.vertices) == pytest.approx(0.01 + URDF_MESH_MARGIN, abs=5e-5)  # what the loader does
    assert top(shrunk_hull(cube.vertices, URDF_MESH_MARGIN)) == pytest.approx(0.01, abs=5e-5)
    thin = trimesh.creation.box(extents=(0.02, 0.02, 0.001)).vertices
    kept = shrunk_hull(thin, URDF_MESH_MARGIN)
    assert np.ptp(kept[:, 2]) == pytest.approx(0.001 - 2 * 0.45 * 0.0005)  # at most 45 % of its inradius: kept
