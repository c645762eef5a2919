"""Rotational symmetry of a part, for comparing its pose with the assembled one.

Units: metres, radians; frames are the part's base frame and the world frame.

A part whose simulator pieces are all cylinders on one axis (a screw, a pin) looks
the same turned about that axis: its turn about it is not an error of its pose (a
screw driven home has turned many times). :func:`symmetric_axis` finds the axis and
:func:`untwisted` removes the turn about it from a pose before it is compared.

A part that the model's relations leave free to turn about one axis (its every spatial
relation a ``fits`` on that axis or an ``against`` whose face normal lies along it: a
crank in its bore, a pendulum on its axle) has no assembled turn about it either: the
model does not say where it stops. :func:`free_axis` finds that axis, and its turn is
removed the same way.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from highlap_mde.model.frames import to_matrix
from highlap_mde.sim.shapes import Piece

__all__ = ["axis_angle_matrix", "free_axis", "symmetric_axis", "untwisted"]


def symmetric_axis(pieces: Sequence[Piece]) -> tuple[np.ndarray, np.ndarray] | None:
    """(point, unit axis) in the base frame when every piece is a cylinder on one axis, else None."""
    if not pieces or any(p.kind != "cylinder" for p in pieces):
        return None
    point = np.asarray(pieces[0].pose[:3, 3], float)
    axis = np.asarray(pieces[0].pose[:3, 2], float)
    for p in pieces[1:]:
        if abs(abs(float(p.pose[:3, 2] @ axis)) - 1.0) > 1e-9:
            return None
        off = p.pose[:3, 3] - point
        if float(np.linalg.norm(off - (off @ axis) * axis)) > 1e-9:
            return None
    return point, axis


def free_axis(component: Any, assembly: Any, tol: float = 1e-6) -> tuple[np.ndarray, np.ndarray] | None:
    """(point, unit axis) in ``component``'s base frame when the assembly's relations leave
    it free to turn about one axis: it has at least one ``fits``, all its ``fits`` lie on
    one line and all its ``against`` faces have their normal along it, and it has no other
    kind of spatial relation (``aligned``, ``coplanar`` may fix the turn), and it is not the
    fixed component; else None."""
    if getattr(component, "fixed", False):
        return None  # the fixed component is held on its fixture
    lines: list[tuple[np.ndarray, np.ndarray]] = []
    normals: list[np.ndarray] = []
    for relation in assembly.relations:
        if component not in (relation.p, relation.q):
            continue
        for ssr in relation.ssrs:
            own = [f for f in (ssr.featureP, ssr.featureQ) if f is not None and f.eContainer() is component]
            if not own:
                continue
            kind = ssr.type.name if ssr.type is not None else ""
            for feature in own:
                M = to_matrix(feature.frame) if feature.frame is not None else np.eye(4)
                if kind == "fits":
                    lines.append((M[:3, 3], M[:3, 2]))
                elif kind == "against":
                    normals.append(M[:3, 2])
                else:
                    return None
    if not lines:
        return None
    point, axis = (np.asarray(v, float) for v in lines[0])
    axis = axis / np.linalg.norm(axis)
    for p, d in lines[1:]:
        off = np.asarray(p, float) - point
        if abs(abs(float(d @ axis)) - 1.0) > tol or float(np.linalg.norm(off - (off @ axis) * axis)) > tol:
            return None
    if any(abs(abs(float(n @ axis)) - 1.0) > tol for n in normals):
        return None
    return point, axis


def axis_angle_matrix(axis: np.ndarray, angle: float) -> np.ndarray:
    """The 3x3 rotation by ``angle`` (rad) about the unit vector ``axis`` (Rodrigues)."""
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    C = 1.0 - c
    return np.array([[c + x * x * C, x * y * C - z * s, x * z * C + y * s],
                     [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
                     [z * x * C - y * s, z * y * C + x * s, c + z * z * C]])


def untwisted(pose: np.ndarray, reference: np.ndarray, point: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """``pose`` (4x4, world) turned back about the part's axis (``point``, ``axis`` in its
    base frame) by the twist of its rotation relative to ``reference`` about that axis
    (the swing-twist decomposition), so that a symmetric part is compared by its swing
    and position alone."""
    R = reference[:3, :3].T @ pose[:3, :3]
    w = math.sqrt(max(0.0, 1.0 + float(np.trace(R)))) / 2.0
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    v = v / (4.0 * w) if w > 1e-9 else _axis_of(R)
    twist = 2.0 * math.atan2(float(v @ axis), w)
    T = np.eye(4)
    T[:3, :3] = axis_angle_matrix(axis, -twist)
    T[:3, 3] = point - T[:3, :3] @ point
    return pose @ T


def _axis_of(R: np.ndarray) -> np.ndarray:
    """The (unnormalised, sin-scaled) vector part for a half-turn rotation."""
    i = int(np.argmax(np.diag(R)))
    v = np.zeros(3)
    v[i] = math.sqrt(max(0.0, (1.0 + R[i, i]) / 2.0))
    for j in range(3):
        if j != i:
            v[j] = (R[i, j] + R[j, i]) / (4.0 * v[i]) if v[i] > 1e-12 else 0.0
    return v
