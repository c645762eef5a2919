"""Geometry of the assembly model: CSG solids as meshes and convex pieces (m).

See :mod:`highlap_mde.geometry.csg` for the frames and the tessellation,
:mod:`highlap_mde.geometry.convex` for the convex decomposition and
:mod:`highlap_mde.geometry.polygon` for the planar helpers they share.
"""

from highlap_mde.geometry.convex import convex_pieces, solid_pieces
from highlap_mde.geometry.csg import (
    CHORD_TOLERANCE,
    clear_cache,
    component_mesh,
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
    "solid_pieces",
    "to_manifold",
    "to_trimesh",
]

from highlap_mde.geometry.collision import SweepChecker, shrink_convex  # noqa: E402
from highlap_mde.geometry.contacts import (  # noqa: E402
    Contact,
    assembly_contacts,
    check_contacts,
    derive_contacts,
    relation_contacts,
    write_contacts,
)

__all__ += [
    "SweepChecker",
    "shrink_convex",
    "Contact",
    "assembly_contacts",
    "check_contacts",
    "derive_contacts",
    "relation_contacts",
    "write_contacts",
]
