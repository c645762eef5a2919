"""Small CSG solids for the geometry tests (metres), built with the assembly metamodel."""

from __future__ import annotations

import math
from typing import Any

import trimesh
from manifold3d import Manifold, OpType

from highlap_mde.geometry import csg
from highlap_mde.model.metamodel import metamodel

A = metamodel().assembly


def frame(x: float = 0.0, y: float = 0.0, z: float = 0.0, qw: float = 1.0, qx: float = 0.0,
          qy: float = 0.0, qz: float = 0.0) -> Any:
    return A.Frame(x=float(x), y=float(y), z=float(z), qw=float(qw), qx=float(qx), qy=float(qy), qz=float(qz))


def box(sx: float, sy: float, sz: float, **at: float) -> Any:
    b = A.Box(sx=sx, sy=sy, sz=sz)
    if at:
        b.frame = frame(**at)
    return b


def cyl(r: float, length: float, **at: float) -> Any:
    c = A.Cylinder(radius=r, length=length)
    if at:
        c.frame = frame(**at)
    return c


def boolean(kind: str, *operands: Any, **at: float) -> Any:
    s = getattr(A, kind)()
    s.operands.extend(operands)
    if at:
        s.frame = frame(**at)
    return s


def component(solid: Any, name: str = "C", **at: float) -> Any:
    c = A.Component(name=name)
    c.solid = solid
    c.base = frame(**at)
    return c


def polygon_area(r: float, n: int, circumscribed: bool) -> float:
    rho = r / math.cos(math.pi / n) if circumscribed else r
    return 0.5 * n * rho * rho * math.sin(2 * math.pi / n)


def union_volume(pieces: list[trimesh.Trimesh]) -> float:
    return float(Manifold.batch_boolean([csg.to_manifold(p) for p in pieces], OpType.Add).volume())


def plate_with_holes(n_holes: int = 5, r: float = 0.005) -> Any:
    holes = [cyl(r, 0.02, x=-0.08 + 0.04 * i, y=0.01 * (i % 2)) for i in range(n_holes)]
    return boolean("Difference", box(0.2, 0.1, 0.01), *holes)
