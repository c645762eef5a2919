"""CSG solids to meshes, the mesh cache and located errors (highlap_mde.geometry.csg)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import trimesh
from solids import A, boolean, box, component, cyl, plate_with_holes, polygon_area

from highlap_mde.errors import ModelError
from highlap_mde.geometry import convex, csg
from highlap_mde.model.resource import ModelSet


@pytest.fixture(autouse=True)
def _fresh_cache() -> None:
    csg.clear_cache()


# --------------------------------------------------------------------------- tessellation


def test_segments_meet_the_chord_tolerance() -> None:
    for r in (0.001, 0.003, 0.005, 0.01, 0.05):
        n = csg.cylinder_segments(r)
        assert n % 4 == 0 and csg.MIN_SEGMENTS <= n <= csg.MAX_SEGMENTS
        if n < csg.MAX_SEGMENTS:
            assert r * (1 - math.cos(math.pi / n)) <= csg.CHORD_TOLERANCE + 1e-15
    assert csg.cylinder_segments(0.005) == 36


def test_shaft_inscribed_hole_circumscribed() -> None:
    r = 0.005
    shaft = csg.solid_mesh(cyl(r, 0.02))
    radial = np.linalg.norm(shaft.vertices[:, :2], axis=1)
    assert radial.max() <= r + 1e-12  # a shaft never grows
    plate = csg.solid_mesh(boolean("Difference", box(0.04, 0.04, 0.01), cyl(r, 0.02)))
    inner = plate.vertices[np.linalg.norm(plate.vertices[:, :2], axis=1) < 0.015]
    n = csg.cylinder_segments(r)
    assert np.linalg.norm(inner[:, :2], axis=1).min() >= r - 1e-12  # a hole never shrinks
    # the edge midpoints of the hole polygon are tangent to the true circle
    assert np.linalg.norm(inner[:, :2], axis=1).max() == pytest.approx(r / math.cos(math.pi / n), rel=1e-9)


# --------------------------------------------------------------------------- volumes


def test_box_volume_and_centring() -> None:
    m = csg.solid_mesh(box(0.1, 0.2, 0.3, x=1.0))
    assert m.is_watertight
    assert m.volume == pytest.approx(0.006, rel=1e-12)
    assert np.allclose(m.bounds, [[0.95, -0.1, -0.15], [1.05, 0.1, 0.15]])


def test_cylinder_volume_axis_and_centring() -> None:
    r, length = 0.004, 0.03
    m = csg.solid_mesh(cyl(r, length))
    n = csg.cylinder_segments(r)
    assert m.volume == pytest.approx(polygon_area(r, n, False) * length, rel=1e-9)
    assert m.volume == pytest.approx(math.pi * r * r * length, rel=2 * (math.pi / n) ** 2)
    assert np.allclose(m.bounds[:, 2], [-length / 2, length / 2])
    # rotated 90 degrees about x: the axis becomes -y
    s = math.sqrt(0.5)
    m2 = csg.solid_mesh(cyl(r, length, qw=s, qx=s))
    assert np.allclose(m2.bounds[:, 1], [-length / 2, length / 2])


def test_sphere_volume() -> None:
    m = csg.solid_mesh(A.Sphere(radius=0.01))
    assert m.volume == pytest.approx(4 / 3 * math.pi * 1e-6, rel=0.01)
    assert m.volume < 4 / 3 * math.pi * 1e-6


def test_boolean_volumes() -> None:
    r = 0.005
    n = csg.cylinder_segments(r)
    plate = csg.solid_mesh(boolean("Difference", box(0.04, 0.04, 0.01), cyl(r, 0.02)))
    assert plate.is_watertight
    assert plate.volume == pytest.approx(0.04 * 0.04 * 0.01 - polygon_area(r, n, True) * 0.01, rel=1e-9)
    # union of two overlapping boxes: inclusion-exclusion
    u = csg.solid_mesh(boolean("Union", box(0.02, 0.02, 0.02), box(0.02, 0.02, 0.02, x=0.01)))
    assert u.volume == pytest.approx(2 * 8e-6 - 4e-6, rel=1e-9)
    i = csg.solid_mesh(boolean("Intersection", box(0.02, 0.02, 0.02), box(0.02, 0.02, 0.02, x=0.01)))
    assert i.volume == pytest.approx(4e-6, rel=1e-9)
    # nested frames compose: a union shifted by 1 m holds a box shifted by 0.5 m more
    nested = csg.solid_mesh(boolean("Union", box(0.1, 0.1, 0.1, x=0.5), box(0.1, 0.1, 0.1, x=0.5), x=1.0))
    assert nested.centroid[0] == pytest.approx(1.5)


def test_hole_is_really_open() -> None:
    m = csg.solid_mesh(plate_with_holes())
    centres = np.array([[-0.08 + 0.04 * i, 0.01 * (i % 2), 0.0] for i in range(5)])
    assert not m.contains(centres).any()
    assert m.contains(np.array([[0.0, -0.04, 0.0]])).all()
    assert m.euler_number == 2 - 2 * 5  # genus 5: five through holes


# --------------------------------------------------------------------------- component meshes, cache


def test_component_mesh_world_and_cache() -> None:
    c = component(box(0.1, 0.1, 0.1), x=1.0, z=2.0)
    local = csg.component_mesh(c, world=False)
    world = csg.component_mesh(c)
    assert np.allclose(local.centroid, 0.0)
    assert np.allclose(world.centroid, [1.0, 0.0, 2.0])
    assert csg.component_mesh(c) is world
    assert csg.component_mesh(c, world=False) is local
    # a moved base frame is noticed
    c.base.x = 3.0
    assert csg.component_mesh(c).centroid[0] == pytest.approx(3.0)
    assert csg.component_mesh(c, world=False) is local
    # an edited solid needs clear_cache
    c.solid.sx = 0.2
    assert csg.component_mesh(c, world=False) is local
    csg.clear_cache(c)
    assert csg.component_mesh(c, world=False).volume == pytest.approx(0.002)


# --------------------------------------------------------------------------- located errors


def _saved(tmp_path: Path, solid: Any) -> Any:
    """An assembly with one component holding ``solid``, saved and loaded again."""
    asm = A.Assembly(name="bad")
    asm.components.append(component(solid, name="Part"))
    path = tmp_path / "bad.assembly.xmi"
    ModelSet().save(asm, path)
    return ModelSet().load(path).components[0], path


@pytest.mark.parametrize(
    "solid, words, element",
    [
        (lambda: box(0.0, 0.1, 0.1), "sx", "Box"),
        (lambda: cyl(-0.01, 0.1), "radius", "Cylinder"),
        (lambda: boolean("Union", box(0.1, 0.1, 0.1), cyl(0.01, 0.0)), "length", "Cylinder"),
        (lambda: A.MeshFile(path="missing.stl"), "does not exist", "MeshFile"),
        (lambda: boolean("Difference", box(0.01, 0.01, 0.01), box(0.1, 0.1, 0.1)), "empty solid", "Difference"),
        (lambda: boolean("Intersection", box(0.01, 0.01, 0.01), box(0.01, 0.01, 0.01, x=1.0)), "empty solid",
         "Intersection"),
    ],
)
def test_bad_solids_raise_located_errors(tmp_path: Path, solid: Any, words: str, element: str) -> None:
    comp, path = _saved(tmp_path, solid())
    with pytest.raises(ModelError) as info:
        csg.component_mesh(comp)
    err = info.value
    assert words in err.message
    assert err.file is not None and Path(err.file).name == path.name
    assert err.path.startswith("/components[Part]/solid")
    lines = path.read_text().splitlines()
    assert err.line > 0
    assert f'xsi:type="assembly:{element}"' in lines[err.line - 1]


def test_improper_solid_frame_is_a_located_error(tmp_path: Path) -> None:
    comp, path = _saved(tmp_path, box(0.01, 0.01, 0.01, qw=2.0))
    with pytest.raises(ModelError, match="unit quaternion") as info:
        csg.component_mesh(comp)
    assert info.value.path == "/components[Part]/solid/frame"
    assert "<frame" in path.read_text().splitlines()[info.value.line - 1]


def test_mesh_file_path_is_relative_to_the_model(tmp_path: Path) -> None:
    trimesh.creation.box(extents=(0.01, 0.01, 0.01)).export(tmp_path / "cube.stl")
    comp, _ = _saved(tmp_path, A.MeshFile(path="cube.stl"))
    assert csg.component_mesh(comp).volume == pytest.approx(1e-6, rel=1e-6)


def test_broken_mesh_file_is_a_located_error(tmp_path: Path) -> None:
    open_box = trimesh.creation.box(extents=(0.01, 0.01, 0.01))
    open_box.update_faces(np.arange(len(open_box.faces)) > 1)  # drop two triangles: not closed
    open_box.export(tmp_path / "open.stl")
    comp, _ = _saved(tmp_path, A.MeshFile(path="open.stl"))
    with pytest.raises(ModelError, match="not a closed"):
        csg.component_mesh(comp)


def test_intersection_volume_zero_when_touching() -> None:
    a = csg.solid_mesh(box(0.01, 0.01, 0.01))
    b = csg.solid_mesh(box(0.01, 0.01, 0.01, x=0.01))
    c = csg.solid_mesh(box(0.01, 0.01, 0.01, x=0.005))
    assert csg.intersection_volume(a, b) == pytest.approx(0.0, abs=1e-18)
    assert csg.intersection_volume(a, c) == pytest.approx(0.5e-6, rel=1e-9)


def test_cache_does_not_keep_models_alive() -> None:
    import gc

    c = component(box(0.01, 0.01, 0.01))
    csg.component_mesh(c)
    convex.convex_pieces(c)
    assert len(csg._CACHE) == 1
    del c
    gc.collect()
    assert len(csg._CACHE) == 0
