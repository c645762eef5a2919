"""The runtime's pure-Python frames agree with the model's numpy frames."""

from __future__ import annotations

import math

import numpy as np
import pytest

from highlap_mde.runtime import Frame
from highlap_mde.runtime.geometry import spiral


def _matrix(f: Frame) -> np.ndarray:
    w, x, y, z = f.quaternion
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    m = np.eye(4)
    m[:3, :3] = r
    m[:3, 3] = f.position
    return m


A = Frame(0.1, -0.2, 0.3, math.cos(0.3), math.sin(0.3), 0.0, 0.0)
B = Frame(0.0, 0.5, -0.1, math.cos(0.7), 0.0, 0.0, math.sin(0.7))


def test_compose_and_inverse_match_matrices() -> None:
    assert np.allclose(_matrix(A @ B), _matrix(A) @ _matrix(B))
    assert np.allclose(_matrix(A.inverse()), np.linalg.inv(_matrix(A)))
    assert np.allclose(A.apply((1.0, 2.0, 3.0)), (_matrix(A) @ [1.0, 2.0, 3.0, 1.0])[:3])


def test_interpolate_ends_and_angle() -> None:
    assert A.interpolate(B, 1.0) == B
    mid = A.interpolate(B, 0.5)
    assert mid.angle(A) == pytest.approx(mid.angle(B), abs=1e-9)
    assert A.angle(A) == pytest.approx(0.0, abs=1e-6)


def test_square_spiral_order() -> None:
    it = spiral()
    assert [next(it) for _ in range(9)] == [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1),
                                            (1, -1), (2, -1)]
