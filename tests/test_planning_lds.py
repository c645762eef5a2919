"""Local depart space: every kind from hand-built normal sets (passive -> active)."""

import math

import numpy as np
import pytest

from highlap_mde.planning.lds import KINDS, depart_space


def radial(k=8, axis=2):
    out = []
    for i in range(k):
        a = 2 * math.pi * i / k
        v = [0.0, 0.0, 0.0]
        u, w = [j for j in range(3) if j != axis]
        v[u], v[w] = math.cos(a), math.sin(a)
        out.append(v)
    return out


X, Y, Z = (1, 0, 0), (0, 1, 0), (0, 0, 1)
NX, NY, NZ = (-1, 0, 0), (0, -1, 0), (0, 0, -1)

CASES = {
    "space": [],
    "halfspace": [Z, Z, (0, 0, 2.0)],  # three pads under a plate
    "quadrant": [X, Z],  # a floor and a wall
    "polygon": [X, Y, Z],  # a corner
    "plane": [Z, NZ],  # sandwiched between two plates
    "halfplane": [Z, NZ, X],  # sandwiched, against one wall
    "sector": [Z, NZ, X, Y],  # sandwiched, in a corner
    "line": radial(),  # shaft in a through hole
    "halfline": radial() + [Z],  # shaft with a shoulder
    "point": radial() + [Z, NZ],  # shaft clamped both ways
}


@pytest.mark.parametrize("kind", list(CASES))
def test_kind(kind):
    assert depart_space(CASES[kind]).kind == kind


def test_every_cone_kind_is_covered():
    # "empty" is decided by the geometry (interpenetration), tested in test_planning_plan
    assert set(CASES) == set(KINDS) - {"empty"}


def test_central_directions():
    assert np.allclose(depart_space(CASES["halfline"]).central, Z)
    assert np.allclose(depart_space(CASES["halfspace"]).central, Z)
    d = depart_space(CASES["quadrant"]).central
    assert d @ np.array(X) > 0.5 and d @ np.array(Z) > 0.5
    line = depart_space(CASES["line"]).central
    assert abs(abs(line[2]) - 1) < 1e-9
    assert np.allclose(depart_space(CASES["point"]).central, 0)
    plane = depart_space(CASES["plane"]).central
    assert abs(plane[2]) < 1e-9 and abs(np.linalg.norm(plane) - 1) < 1e-9


def test_dimension_and_lineality():
    ds = depart_space(CASES["sector"])
    assert (ds.dimension, ds.lineality) == (2, 0)
    assert ds.contains((1, 1, 0)) and not ds.contains((0, 0, 1))


def test_tilted_frame_gives_same_kind():
    rng = np.random.default_rng(3)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    for kind, normals in CASES.items():
        rotated = [q @ np.array(n, float) for n in normals]
        assert depart_space(rotated).kind == kind
