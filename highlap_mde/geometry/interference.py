"""Interpenetration of the assembled solids: the geometric half of ``validate``.

The semantic checks compare feature frames and radii, not the solids: a CSG hole
made smaller than its shaft, with the hole *feature* left alone, passes them and
only shows up later as a plan that cannot be found. Here every pair of components
whose bounding boxes overlap is intersected exactly (manifold3d) in the assembled
pose (world frame, m). A pair is an error when the common volume is above
:data:`VOLUME_TOLERANCE` or its depth is above :data:`DEPTH_FRACTION` of the
smallest radial clearance of the model's ``fits`` SSRs (:data:`DEFAULT_CLEARANCE`
when there are none). The depth is estimated as 2 V / A, V the common volume and
A its surface area: exact for a thin layer (a ring between a shaft and a smaller
hole, a face pressed into another), an underestimate for a thick blob, which the
volume bound catches. Relations with a ``pressure_fit`` contact are meant to
overlap and are left out; so are touching faces (no volume).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

from highlap_mde.errors import Diagnostic, HighlapError
from highlap_mde.geometry.csg import component_mesh, to_manifold
from highlap_mde.model.resource import location

__all__ = ["Interpenetration", "interpenetrations", "interference_diagnostics", "smallest_clearance",
           "VOLUME_TOLERANCE", "DEPTH_FRACTION", "DEFAULT_CLEARANCE", "NOISE_VOLUME"]

#: common volume (m^3) above which two solids interpenetrate: 0.1 mm^3
VOLUME_TOLERANCE = 1e-10
#: a depth above this fraction of the smallest clearance is an interpenetration
DEPTH_FRACTION = 0.25
#: the clearance (m) the depth is compared with when the model has no fits SSR: 0.1 mm
DEFAULT_CLEARANCE = 1e-4
#: common volumes (m^3) below this are rounding of touching faces, not overlap
NOISE_VOLUME = 1e-13


@dataclass(frozen=True)
class Interpenetration:
    """Two components that overlap in the assembled pose: common volume (m^3), depth (m)."""

    p: Any
    q: Any
    volume: float
    depth: float


def smallest_clearance(assembly: Any) -> float:
    """The smallest positive radial clearance (m) of the ``fits`` SSRs (hole radius minus
    shaft radius of the features), else :data:`DEFAULT_CLEARANCE`."""
    found = []
    for r in assembly.relations:
        for s in r.ssrs:
            if s.type is None or s.type.name != "fits" or s.featureP is None or s.featureQ is None:
                continue
            gap = abs(float(s.featureP.radius or 0.0) - float(s.featureQ.radius or 0.0))
            if gap > 0:
                found.append(gap)
    return min(found, default=DEFAULT_CLEARANCE)


def _pressure_fitted(assembly: Any) -> set[frozenset[int]]:
    out = set()
    for r in assembly.relations:
        if any(c.attachment is not None and c.attachment.name == "pressure_fit" for c in r.contacts):
            out.add(frozenset((id(r.p), id(r.q))))
    return out


def interpenetrations(assembly: Any) -> list[Interpenetration]:
    """Every pair of components whose solids overlap beyond the tolerances (see the module)."""
    depth_limit = DEPTH_FRACTION * smallest_clearance(assembly)
    skip = _pressure_fitted(assembly)
    meshes = [(c, component_mesh(c)) for c in assembly.components if c.solid is not None]
    found = []
    for (a, ma), (b, mb) in itertools.combinations(meshes, 2):
        if frozenset((id(a), id(b))) in skip:
            continue
        if not ((ma.bounds[0] <= mb.bounds[1]).all() and (mb.bounds[0] <= ma.bounds[1]).all()):
            continue
        common = to_manifold(ma) ^ to_manifold(mb)
        volume = float(common.volume())
        if volume <= NOISE_VOLUME:
            continue
        area = float(common.surface_area())
        depth = 2 * volume / area if area > 0 else 0.0
        if volume > VOLUME_TOLERANCE or depth > depth_limit:
            found.append(Interpenetration(a, b, volume, depth))
    return found


def _relation(assembly: Any, a: Any, b: Any) -> Any:
    for r in assembly.relations:
        if {id(r.p), id(r.q)} == {id(a), id(b)}:
            return r
    return None


def interference_diagnostics(assembly: Any) -> list[Diagnostic]:
    """Located errors for :func:`interpenetrations`, each at the relation between the two
    components (else at the second component); a solid that cannot be built is its error."""
    try:
        found = interpenetrations(assembly)
    except HighlapError as exc:
        return exc.as_diagnostics()
    clearance = smallest_clearance(assembly)
    out = []
    for hit in found:
        where = _relation(assembly, hit.p, hit.q) or hit.q
        file, line, path = location(where)
        out.append(Diagnostic(
            file, line, "error",
            f"the solids of {hit.p.name} and {hit.q.name} interpenetrate in the assembled pose: "
            f"{hit.volume * 1e9:.3g} mm^3 in common, about {hit.depth * 1e3:.3g} mm deep (smallest clearance "
            f"{clearance * 1e3:.3g} mm); check the CSG dimensions and the base frames of both, or mark a "
            f"press fit with a pressure_fit contact", path))
    return out
