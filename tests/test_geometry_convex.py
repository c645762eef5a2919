"""Convex pieces of CSG solids (highlap_mde.geometry.convex)."""

from __future__ import annotations

import doctest
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import trimesh
from manifold3d import Manifold, OpType
from solids import A, boolean, box, component, cyl, frame, plate_with_holes, union_volume

from highlap_mde.errors import ModelError
from highlap_mde.geometry import convex, csg


@pytest.fixture(autouse=True)
def _fresh_cache() -> None:
    csg.clear_cache()


# --------------------------------------------------------------------------- convex pieces


def _check_pieces(solid: Any, rel: float = 1e-6) -> list[trimesh.Trimesh]:
    c = component(solid)
    mesh = csg.component_mesh(c)
    pieces = convex.convex_pieces(c)
    assert pieces and all(p.is_convex and p.is_watertight for p in pieces)
    assert union_volume(pieces) == pytest.approx(mesh.volume, rel=rel)
    # no piece reaches outside the solid
    outside = Manifold.batch_boolean([csg.to_manifold(p) for p in pieces], OpType.Add) - csg.to_manifold(mesh)
    assert outside.volume() <= rel * mesh.volume
    return pieces


def test_union_splits_into_primitives() -> None:
    spacer = boolean("Union", cyl(0.004, 0.01, z=-0.005), cyl(0.006, 0.03, z=0.015))
    pieces = _check_pieces(spacer)
    assert len(pieces) == 2


def test_plate_with_holes_keeps_holes_open() -> None:
    pieces = _check_pieces(plate_with_holes(), rel=1e-6)
    centres = np.array([[-0.08 + 0.04 * i, 0.01 * (i % 2), z] for i in range(5) for z in (-0.004, 0.0, 0.004)])
    for p in pieces:
        assert not p.contains(centres).any()
    # a point near the hole wall, inside the hole, is outside every piece too
    r_in = 0.005 - 1e-4
    near = np.array([[-0.08 + r_in * math.cos(a), r_in * math.sin(a), 0.0] for a in np.linspace(0, 6.2, 40)])
    for p in pieces:
        assert not p.contains(near).any()
    # bisector cells: each hole splits only its own cell, about one piece per polygon side
    assert len(pieces) <= 5 * csg.cylinder_segments(0.005) + 10


def test_pieces_of_blind_hole_tilted_hole_and_intersection() -> None:
    _check_pieces(boolean("Difference", box(0.05, 0.05, 0.02), cyl(0.005, 0.02, z=0.01)))
    c = math.cos(math.pi / 8)
    s = math.sin(math.pi / 8)
    _check_pieces(boolean("Difference", box(0.05, 0.05, 0.02), cyl(0.004, 0.1, qw=c, qx=s)))
    _check_pieces(boolean("Intersection", box(0.05, 0.05, 0.05), A.Sphere(radius=0.03)))
    sphere_cut = A.Sphere(radius=0.008)
    sphere_cut.frame = frame(z=0.01)
    _check_pieces(boolean("Difference", box(0.05, 0.05, 0.02), sphere_cut))


def test_pieces_of_nested_difference() -> None:
    body = boolean("Union", box(0.05, 0.05, 0.01), box(0.01, 0.01, 0.03))
    cutters = boolean("Union", cyl(0.003, 0.05, x=0.015), cyl(0.003, 0.05, x=-0.015))
    pieces = _check_pieces(boolean("Difference", body, cutters))
    for p in pieces:
        assert not p.contains(np.array([[0.015, 0.0, 0.0], [-0.015, 0.0, 0.0]])).any()


def test_world_pieces_follow_the_base_frame() -> None:
    c = component(plate_with_holes(2), x=0.5)
    local = convex.convex_pieces(c, world=False)
    world = convex.convex_pieces(c)
    assert len(local) == len(world)
    assert np.allclose(world[0].vertices - local[0].vertices, [0.5, 0.0, 0.0])
    assert convex.convex_pieces(c) is world


def test_mesh_file_convex_and_not(tmp_path: Path) -> None:
    trimesh.creation.box(extents=(0.01, 0.02, 0.03)).export(tmp_path / "box.stl")
    mf = A.MeshFile(path="box.stl", scale=2.0)
    m = csg.solid_mesh(mf, base_dir=tmp_path)
    assert m.volume == pytest.approx(8 * 6e-6, rel=1e-6)  # STL stores float32
    ring = trimesh.creation.annulus(r_min=0.01, r_max=0.02, height=0.01)
    ring.export(tmp_path / "ring.stl")
    c = component(A.MeshFile(path=str(tmp_path / "ring.stl")))
    pieces = convex.convex_pieces(c)
    assert len(pieces) > 1
    # a ring is its hull minus one convex pocket: exact, and the hole stays open
    vol = csg.component_mesh(c).volume
    assert union_volume(pieces) == pytest.approx(vol, rel=1e-6)
    assert not any(p.contains(np.array([[0.0, 0.0, 0.0]])).any() for p in pieces)


def test_mesh_cutter_keeps_holes_open(tmp_path: Path) -> None:
    trimesh.creation.cylinder(radius=0.004, height=0.05, sections=32).export(tmp_path / "pin.stl")
    plate = boolean("Difference", box(0.04, 0.04, 0.01), A.MeshFile(path=str(tmp_path / "pin.stl")))
    pieces = _check_pieces(plate)
    assert len(pieces) <= 40  # found to be a prism: one wedge per side
    assert not any(p.contains(np.array([[0.0, 0.0, 0.0]])).any() for p in pieces)




def test_solid_pieces_are_in_the_frame_of_the_top_solid() -> None:
    solid = plate_with_holes(2)
    c = component(solid, x=0.5)
    ours = convex.solid_pieces(solid)
    cached = convex.convex_pieces(c, world=False)
    assert len(ours) == len(cached)
    for a, b in zip(ours, cached, strict=True):
        assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.faces, b.faces)
    assert convex.solid_pieces(solid) is not ours  # not cached
    world = convex.convex_pieces(c)
    assert np.allclose(world[0].vertices - ours[0].vertices, [0.5, 0.0, 0.0])


def test_solid_pieces_of_a_bad_solid_is_a_model_error() -> None:
    with pytest.raises(ModelError, match="Box.sx"):
        convex.solid_pieces(box(0.0, 0.01, 0.01))
    with pytest.raises(ModelError, match="empty solid"):
        convex.solid_pieces(boolean("Difference", box(0.01, 0.01, 0.01), box(0.1, 0.1, 0.1)))
    with pytest.raises(ModelError, match="missing"):
        convex.solid_pieces(None)


def test_module_examples() -> None:
    assert doctest.testmod(convex).failed == 0


@pytest.mark.parametrize("name", ["cranfield", "motor"])
def test_convex_vertices_are_the_pieces_vertices_bit_for_bit(name: str) -> None:
    """The sweep tests' vertex arrays are those of the convex pieces, in both frames."""
    from highlap_mde.model.resource import ModelSet

    root = Path(__file__).resolve().parent.parent
    assembly = ModelSet().load(root / "examples" / name / f"{name}.assembly.xmi", expected="assembly.Assembly")
    for comp in assembly.components:
        for world in (True, False):
            meshes = convex.convex_pieces(comp, world=world)
            arrays = convex.convex_vertices(comp, world=world)
            assert len(meshes) == len(arrays)
            for m, v in zip(meshes, arrays, strict=True):
                assert np.asarray(m.vertices).tobytes() == v.tobytes()
    csg.clear_cache()
