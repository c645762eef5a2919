"""The little geometry the decomposition needs, in the assembled pose (world frame, metres).

A grasp and a hole frame need only extents: the corners of the bounding boxes of
a component's CSG primitives (a difference counts its first operand only, since
what is cut away cannot enlarge the part), and the axis segments of its shaft and
hole features. Exact meshes are :mod:`highlap_mde.geometry`'s business.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from highlap_mde.model import frames

__all__ = ["local_points", "world_points", "feature_matrix", "axis_segment"]


def _box_corners(hx: float, hy: float, hz: float) -> np.ndarray:
    return np.array([[sx * hx, sy * hy, sz * hz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)


def local_points(solid: Any) -> np.ndarray:
    """Bounding-box corners of a CSG tree, in the frame that holds its top (N x 3)."""
    if solid is None:
        return np.zeros((0, 3))
    kind = solid.eClass.name
    if kind == "Box":
        pts = _box_corners(solid.sx / 2, solid.sy / 2, solid.sz / 2)
    elif kind == "Cylinder":
        pts = _box_corners(solid.radius, solid.radius, solid.length / 2)
    elif kind == "Sphere":
        pts = _box_corners(solid.radius, solid.radius, solid.radius)
    elif kind == "Difference":
        pts = local_points(solid.operands[0]) if len(solid.operands) else np.zeros((0, 3))
    elif kind in ("Union", "Intersection"):
        parts = [local_points(o) for o in solid.operands]
        pts = np.vstack(parts) if parts else np.zeros((0, 3))
    elif kind == "MeshFile":
        pts = _mesh_corners(solid)
    else:
        pts = np.zeros((0, 3))
    if len(pts) == 0:
        return pts
    M = frames.to_matrix(solid.frame)
    return np.asarray(pts @ M[:3, :3].T + M[:3, 3])


def _mesh_corners(solid: Any) -> np.ndarray:
    try:
        from pathlib import Path

        import trimesh

        resource = solid.eResource
        base = Path(resource.uri.plain).parent if resource is not None else Path(".")
        mesh = trimesh.load(str(base / solid.path), force="mesh")
        lo, hi = np.asarray(mesh.bounds, float) * float(solid.scale or 1.0)
    except Exception:  # an unreadable mesh gives no extent; the validator reports the file
        return np.zeros((0, 3))
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])], float)


def world_points(component: Any) -> np.ndarray:
    """Bounding-box corners of a component's solid in the world (assembled pose)."""
    pts = local_points(component.solid)
    if len(pts) == 0:
        return pts
    B = frames.world_matrix(component)
    return np.asarray(pts @ B[:3, :3].T + B[:3, 3])


def feature_matrix(feature: Any) -> np.ndarray:
    """World matrix of a feature frame (its component's base times the feature frame)."""
    return frames.world_matrix(feature.eContainer(), feature.frame)


def axis_segment(feature: Any) -> tuple[np.ndarray, np.ndarray]:
    """The two end points (world) of a shaft's or hole's axis: a shaft runs from its
    root along +z for its length, a hole from its entry along -z for its depth."""
    M = feature_matrix(feature)
    origin, z = M[:3, 3], M[:3, 2]
    length = float(feature.length or 0.0)
    if feature.type is not None and feature.type.name == "hole":
        return origin - length * z, origin.copy()
    return origin.copy(), origin + length * z

