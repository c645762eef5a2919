"""Rigid frames for the runtime, in pure Python (no numpy, no simulator).

A :class:`Frame` is a position in metres plus a unit quaternion (Hamilton
convention, scalar first), the same convention as the model's ``assembly.Frame``.
``a @ b`` composes (``a`` then ``b`` expressed in ``a``): a point ``p`` given in
``b``'s coordinates is ``(a @ b).apply(p)`` in ``a``'s parent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Frame", "Vec", "IDENTITY", "dot", "sub", "add", "scale", "norm", "unit"]

Vec = tuple[float, float, float]


def dot(a: Vec, b: Vec) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def sub(a: Vec, b: Vec) -> Vec:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def add(a: Vec, b: Vec) -> Vec:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def scale(a: Vec, s: float) -> Vec:
    return (a[0] * s, a[1] * s, a[2] * s)


def norm(a: Vec) -> float:
    return math.sqrt(dot(a, a))


def cross(a: Vec, b: Vec) -> Vec:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def unit(a: Vec) -> Vec:
    n = norm(a)
    if n == 0.0:
        raise ValueError("cannot normalise the zero vector")
    return scale(a, 1.0 / n)


@dataclass(frozen=True)
class Frame:
    """A rigid transform: position (m) and unit quaternion (qw, qx, qy, qz)."""

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    qw: float = 1.0
    qx: float = 0.0
    qy: float = 0.0
    qz: float = 0.0

    @property
    def position(self) -> Vec:
        return (self.x, self.y, self.z)

    @property
    def quaternion(self) -> tuple[float, float, float, float]:
        return (self.qw, self.qx, self.qy, self.qz)

    def rotate(self, v: Vec) -> Vec:
        """Rotate the vector ``v`` by this frame's orientation."""
        w, x, y, z = self.qw, self.qx, self.qy, self.qz
        # v' = v + 2 w (q x v) + 2 q x (q x v)
        q = (x, y, z)
        t = scale(cross(q, v), 2.0)
        return add(add(v, scale(t, w)), cross(q, t))

    def apply(self, p: Vec) -> Vec:
        """The point ``p`` (in this frame) in the parent frame."""
        return add(self.rotate(p), self.position)

    def __matmul__(self, other: Frame) -> Frame:
        w1, x1, y1, z1 = self.quaternion
        w2, x2, y2, z2 = other.quaternion
        p = self.apply(other.position)
        return Frame(p[0], p[1], p[2],
                     w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                     w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2)

    def inverse(self) -> Frame:
        conj = Frame(0.0, 0.0, 0.0, self.qw, -self.qx, -self.qy, -self.qz)
        p = conj.rotate(self.position)
        return Frame(-p[0], -p[1], -p[2], self.qw, -self.qx, -self.qy, -self.qz)

    def translated(self, v: Vec) -> Frame:
        """The same orientation, the position moved by ``v`` (parent frame)."""
        return Frame(self.x + v[0], self.y + v[1], self.z + v[2], self.qw, self.qx, self.qy, self.qz)

    def with_position(self, p: Vec) -> Frame:
        return Frame(p[0], p[1], p[2], self.qw, self.qx, self.qy, self.qz)

    def distance(self, other: Frame) -> float:
        """Distance of the origins (m)."""
        return norm(sub(self.position, other.position))

    def angle(self, other: Frame) -> float:
        """Rotation angle between the two orientations (rad, in [0, pi])."""
        d = abs(self.qw * other.qw + self.qx * other.qx + self.qy * other.qy + self.qz * other.qz)
        return 2.0 * math.acos(min(1.0, d))

    def interpolate(self, other: Frame, s: float) -> Frame:
        """The frame at fraction ``s`` in [0, 1] from this one to ``other``
        (linear in position, spherical in orientation)."""
        if s >= 1.0:
            return other
        p = add(self.position, scale(sub(other.position, self.position), s))
        a = self.quaternion
        b = other.quaternion
        d = sum(i * j for i, j in zip(a, b, strict=True))
        if d < 0.0:
            b = (-b[0], -b[1], -b[2], -b[3])
            d = -d
        if d > 0.9995:
            q = [i + (j - i) * s for i, j in zip(a, b, strict=True)]
        else:
            theta = math.acos(d)
            sa = math.sin((1.0 - s) * theta) / math.sin(theta)
            sb = math.sin(s * theta) / math.sin(theta)
            q = [sa * i + sb * j for i, j in zip(a, b, strict=True)]
        n = math.sqrt(sum(c * c for c in q))
        return Frame(p[0], p[1], p[2], q[0] / n, q[1] / n, q[2] / n, q[3] / n)


IDENTITY = Frame()
