"""Frames: the model's ``Frame`` (position + unit quaternion) and 4x4 matrices.

Convention (the metamodel documents the same): position (x, y, z) in metres,
orientation the unit quaternion (qw, qx, qy, qz), Hamilton, scalar first. A frame
maps coordinates given in the frame to coordinates in its parent frame, so the
matrix of a point ``p`` in the world is ``B @ F @ p`` for a feature frame ``F`` of
a component with base frame ``B``.

>>> import numpy as np
>>> M = matrix(0.1, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0)   # 180 degrees about y, shifted in x
>>> np.allclose(to_matrix(from_matrix(M)), M)
True
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = [
    "to_matrix",
    "from_matrix",
    "assign",
    "matrix",
    "quat_to_rot",
    "rot_to_quat",
    "rigidity_error",
    "world_matrix",
    "IDENTITY",
]

IDENTITY = np.eye(4)


def quat_to_rot(qw: float, qx: float, qy: float, qz: float) -> np.ndarray:
    """The rotation matrix of a quaternion (normalised first; a zero quaternion is an error)."""
    n = math.hypot(qw, qx, qy, qz)  # hypot: no overflow for huge values
    if n == 0.0 or not math.isfinite(n):
        raise ValueError("the quaternion (qw, qx, qy, qz) is zero or not finite")
    w, x, y, z = qw / n, qx / n, qy / n, qz / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def rot_to_quat(R: np.ndarray) -> tuple[float, float, float, float]:
    """The unit quaternion (qw >= 0) of a rotation matrix (Shepperd's method)."""
    R = np.asarray(R, dtype=float)
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        w, x, y, z = 0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2]) * 2
        w, x, y, z = (R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s
    elif R[1, 1] > R[2, 2]:
        s = math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2]) * 2
        w, x, y, z = (R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s
    else:
        s = math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1]) * 2
        w, x, y, z = (R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s
    if w < 0:
        w, x, y, z = -w, -x, -y, -z
    n = math.sqrt(w * w + x * x + y * y + z * z)
    return w / n, x / n, y / n, z / n


def matrix(x: float, y: float, z: float, qw: float = 1.0, qx: float = 0.0, qy: float = 0.0,
           qz: float = 0.0) -> np.ndarray:
    """The 4x4 matrix of a position and quaternion."""
    M = np.eye(4)
    M[:3, :3] = quat_to_rot(qw, qx, qy, qz)
    M[:3, 3] = (x, y, z)
    return M


def to_matrix(frame: Any) -> np.ndarray:
    """The 4x4 matrix of a model ``Frame``; ``None`` is the identity."""
    if frame is None:
        return np.eye(4)
    return matrix(frame.x, frame.y, frame.z, frame.qw, frame.qx, frame.qy, frame.qz)


def assign(frame: Any, M: np.ndarray) -> Any:
    """Set a model ``Frame`` from a 4x4 matrix; values within 1e-12 of 0 or +-1 are snapped."""
    M = np.asarray(M, dtype=float)
    qw, qx, qy, qz = rot_to_quat(M[:3, :3])
    values = dict(x=M[0, 3], y=M[1, 3], z=M[2, 3], qw=qw, qx=qx, qy=qy, qz=qz)
    for key, v in values.items():
        v = float(v)
        for snap in (0.0, 1.0, -1.0):
            if abs(v - snap) < 1e-12:
                v = snap
        setattr(frame, key, v + 0.0)
    return frame


def from_matrix(M: np.ndarray, mm: Any = None) -> Any:
    """A new model ``Frame`` with the value of a 4x4 matrix."""
    if mm is None:
        from highlap_mde.model.metamodel import metamodel

        mm = metamodel()
    return assign(mm.assembly.Frame(), M)


def rigidity_error(frame: Any) -> str | None:
    """Why a model ``Frame`` is not a proper rigid transform, or ``None`` when it is.

    The quaternion must be finite and of unit length within 1e-6; positions finite.
    """
    values = [frame.x, frame.y, frame.z, frame.qw, frame.qx, frame.qy, frame.qz]
    if not all(math.isfinite(v) for v in values):
        return "a frame value is not a finite number"
    n = math.hypot(frame.qw, frame.qx, frame.qy, frame.qz)
    if abs(n - 1.0) > 1e-6:
        return f"the orientation quaternion has length {n:.6g}, not 1 (it must be a unit quaternion)"
    return None


def world_matrix(component: Any, local: Any = None) -> np.ndarray:
    """World matrix of a component's base frame, times ``local`` (a Frame or matrix) if given."""
    B = to_matrix(component.base)
    if local is None:
        return B
    L = local if isinstance(local, np.ndarray) else to_matrix(local)
    return B @ L
