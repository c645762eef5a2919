import math

import numpy as np
import pytest

from highlap_mde.model import frames
from highlap_mde.model.metamodel import metamodel


@pytest.mark.parametrize("axis", [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 1)])
@pytest.mark.parametrize("angle", [0.0, 0.3, math.pi / 2, math.pi, 3.0])
def test_matrix_round_trip(axis, angle):
    a = np.array(axis, float) / np.linalg.norm(axis)
    q = (math.cos(angle / 2), *(a * math.sin(angle / 2)))
    M = frames.matrix(0.1, -0.2, 0.3, *q)
    back = frames.to_matrix(frames.from_matrix(M))
    assert np.allclose(back, M, atol=1e-12)
    assert np.allclose(M[:3, :3] @ M[:3, :3].T, np.eye(3), atol=1e-12)


def test_rigidity_error():
    f = metamodel().assembly.Frame(qw=2.0)
    assert "unit quaternion" in frames.rigidity_error(f)
    assert frames.rigidity_error(metamodel().assembly.Frame()) is None
