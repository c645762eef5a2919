"""Distances from a component's surface without trimesh: trimesh's own, point for point."""

from pathlib import Path

import numpy as np
import pytest
import trimesh

from highlap_mde.geometry.csg import component_facets, component_mesh
from highlap_mde.geometry.proximity import surface_distances
from highlap_mde.model.resource import ModelSet

REPO = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("model", ["examples/cranfield/cranfield.assembly.xmi", "examples/motor/motor.assembly.xmi"])
def test_surface_distances_are_trimeshs(model):
    """On and near every part (random points around it, points close to its vertices, which
    meet several triangles at once), the distances are those of trimesh's proximity query:
    the same bits, but where several triangles are equally close, whose choice may differ in
    the last bit."""
    assembly = ModelSet().load(REPO / model, expected="assembly.Assembly")
    rng = np.random.default_rng(7)
    exact = total = 0
    for component in assembly.components:
        mesh = component_mesh(component)
        lo, hi = mesh.bounds
        span = hi - lo
        points = np.vstack([lo - 0.1 * span + rng.random((200, 3)) * 1.2 * span,
                            mesh.vertices[rng.integers(0, len(mesh.vertices), 40)] + rng.normal(0, 1e-4, (40, 3)),
                            mesh.triangles_center[:40]])
        want = trimesh.proximity.ProximityQuery(mesh).on_surface(points)[1]
        got = surface_distances(*component_facets(component), points)
        assert got.shape == want.shape
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-15)
        exact += int(np.sum(got == want))
        total += len(points)
    assert exact >= total - 3


def test_a_point_on_a_face_an_edge_and_off_a_corner():
    box = trimesh.creation.box(extents=(1.0, 2.0, 3.0))
    points = np.array([[0.0, 0.0, 1.5], [0.5, 1.0, 0.0], [1.5, 2.0, 2.5], [0.0, 0.0, 0.0]])
    got = surface_distances(box.triangles, box.face_normals, points)
    np.testing.assert_allclose(got, [0.0, 0.0, np.sqrt(1.0 + 1.0 + 1.0), 0.5], atol=1e-15)
    assert surface_distances(box.triangles, box.face_normals, np.zeros((0, 3))).shape == (0,)
