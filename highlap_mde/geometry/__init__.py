"""Geometry of the assembly model: CSG solids as meshes and convex pieces (m).

See :mod:`highlap_mde.geometry.csg` for the frames, the tessellation and the
convex decomposition.
"""

from highlap_mde.geometry.csg import (
    CHORD_TOLERANCE,
    clear_cache,
    component_mesh,
    convex_pieces,
    cylinder_segments,
    intersection_volume,
    solid_manifold,
    solid_mesh,
    to_manifold,
    to_trimesh,
)

__all__ = [
    "CHORD_TOLERANCE",
    "clear_cache",
    "component_mesh",
    "convex_pieces",
    "cylinder_segments",
    "intersection_volume",
    "solid_manifold",
    "solid_mesh",
    "to_manifold",
    "to_trimesh",
]
