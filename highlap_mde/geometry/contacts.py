"""Physical contacts PC_pq derived from the symbolic spatial relations (section III-A).

Where a relation gives no contacts, each SSR yields them (world frame of the
assembled product, metres; normals are unit vectors from c_p toward c_q):

* ``against`` (face F_p on face F_q): one ``face_face`` contact whose region is the
  overlap of the two face outlines (rectangles of width x height, or discs of the
  given radius drawn as inscribed octagons) in F_p's plane; the normal is F_p's outward normal
  (z of its frame), which points from p toward q.
* ``fits`` (a shaft of one part in a hole of the other): the cylindrical contact
  as :data:`FIT_NORMALS` line contacts spaced evenly around the axis (four,
  at right angles: their non-negative combinations cover every lateral direction), each a segment
  on the shaft's surface over the axial overlap of shaft and hole, with the radial
  normal (outward from the shaft into the hole's wall, negated when p holds the
  hole). These normals constrain every lateral direction, so the depart space of a
  shaft in a through hole is the axis line.
* ``aligned`` and ``coplanar`` relate features without touching: no contact.

:func:`check_contacts` then compares every derived region with the meshes: some
vertex (or the centroid) must lie within :data:`PROXIMITY_TOLERANCE` of both surfaces
(plus the radial clearance of a fit): the parts touch there. The
region of an ``against`` is also clipped to the convex hull of each solid's facets in
the face plane, so it never claims support where a part has no material.
Disagreements are warnings that name the SSR: the symbolic model and the geometry
tell different stories.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from highlap_mde.errors import Diagnostic
from highlap_mde.geometry.polygon import clip_convex, convex_hull
from highlap_mde.model.frames import to_matrix, world_matrix
from highlap_mde.model.resource import location

__all__ = [
    "Contact",
    "FIT_NORMALS",
    "DISC_SIDES",
    "PROXIMITY_TOLERANCE",
    "derive_contacts",
    "relation_contacts",
    "assembly_contacts",
    "check_contacts",
    "write_contacts",
    "ssr_text",
]

#: line contacts around the axis of a fit
FIT_NORMALS = 4
#: sides of the polygon that stands for a disc-shaped face
DISC_SIDES = 8
#: how far (m) a derived contact vertex may be from either part's surface
PROXIMITY_TOLERANCE = 2e-4


@dataclass
class Contact:
    """One physical contact between components ``p`` and ``q`` (model objects).

    ``region``: (k, 3) vertices, world frame, m; ``normal``: unit, p toward q;
    ``ssr``: the spatial relation it was derived from (None for a user contact);
    ``clearance``: radial clearance of a fit (m), 0 otherwise."""

    p: Any
    q: Any
    region: np.ndarray
    normal: np.ndarray
    type: str = "face_face"
    attachment: str = "no_attach"
    derived: bool = True
    ssr: Any = None
    relation: Any = None
    clearance: float = 0.0
    frictionless: bool = False
    notes: list[str] = field(default_factory=list)


def ssr_text(ssr: Any) -> str:
    """``"Spacer1.Shaft1 fits Sideplate1.Hole1"``."""
    fp, fq = ssr.featureP, ssr.featureQ
    return f"{fp.eContainer().name}.{fp.name} {ssr.type.name} {fq.eContainer().name}.{fq.name}"


def _feature_world(feature: Any) -> np.ndarray:
    return world_matrix(feature.eContainer(), to_matrix(feature.frame))


def _outline(feature: Any) -> np.ndarray | None:
    """The face outline in its own frame (k, 2), or None when it has no extent."""
    if feature.radius and feature.radius > 0:
        a = np.linspace(0, 2 * math.pi, DISC_SIDES, endpoint=False)
        return np.stack([feature.radius * np.cos(a), feature.radius * np.sin(a)], axis=1)
    if feature.width and feature.height and feature.width > 0 and feature.height > 0:
        w, h = feature.width / 2, feature.height / 2
        return np.array([[-w, -h], [w, -h], [w, h], [-w, h]])
    return None


def _footprint(feature: Any, Mp: np.ndarray) -> np.ndarray | None:
    """The convex hull (k, 2) of the facets of the feature's solid that lie in the face's
    plane with its outward normal, in the coordinates of the frame ``Mp``; None when the
    solid cannot be meshed or has no such facet."""
    try:
        from highlap_mde.geometry.csg import component_facets

        tri, normals = component_facets(feature.eContainer())  # those of its mesh, without trimesh
    except Exception:
        return None
    Mf = _feature_world(feature)
    n, o = Mf[:3, 2] / np.linalg.norm(Mf[:3, 2]), Mf[:3, 3]
    sel = (normals @ n > 1 - 1e-6) & np.all(np.abs((tri - o) @ n) < 1e-6, axis=1)
    if not sel.any():
        return None
    pts = tri[sel].reshape(-1, 3)
    local = (np.linalg.inv(Mp) @ np.vstack([pts.T, np.ones(len(pts))]))[:2].T
    return convex_hull(local)


def _against(ssr: Any, relation: Any) -> list[Contact]:
    fp, fq = ssr.featureP, ssr.featureQ
    Mp, Mq = _feature_world(fp), _feature_world(fq)
    normal = Mp[:3, 2] / np.linalg.norm(Mp[:3, 2])
    notes = []
    if float(normal @ Mq[:3, 2]) > -0.99:
        notes.append("the two faces of an 'against' relation are not opposite")
    op, oq = _outline(fp), _outline(fq)
    # q's outline in p's face plane
    if oq is not None:
        pts = Mq[:3, :3] @ np.vstack([oq.T, np.zeros(len(oq))]) + Mq[:3, 3:4]
        local = np.linalg.inv(Mp) @ np.vstack([pts, np.ones(pts.shape[1])])
        oq_in_p = local[:2].T
    else:
        oq_in_p = None
    if op is not None and oq_in_p is not None:
        region2 = clip_convex(op, oq_in_p)
        if len(region2) == 0:
            notes.append("the outlines of the two faces do not overlap")
            region2 = op
    elif op is not None:
        region2 = op
    elif oq_in_p is not None:
        region2 = oq_in_p
    else:
        notes.append("neither face has an extent (width x height or radius): the contact is a point")
        region2 = np.zeros((1, 2))
    # the faces touch only where both solids have material in the plane
    for feature in (fp, fq):
        foot = _footprint(feature, Mp)
        if foot is not None and len(foot) >= 3 and len(region2) >= 3:
            clipped = clip_convex(region2, foot)
            if len(clipped) >= 3:
                region2 = clipped
    region = (Mp @ np.vstack([region2.T, np.zeros(len(region2)), np.ones(len(region2))]))[:3].T
    return [Contact(relation.p, relation.q, region, normal, "face_face", ssr=ssr, relation=relation,
                    notes=notes)]


def _fits(ssr: Any, relation: Any) -> list[Contact]:
    fp, fq = ssr.featureP, ssr.featureQ
    kinds = (fp.type.name, fq.type.name)
    if kinds == ("shaft", "hole"):
        shaft, hole, sign = fp, fq, 1.0
    elif kinds == ("hole", "shaft"):
        shaft, hole, sign = fq, fp, -1.0
    else:
        return []
    Ms, Mh = _feature_world(shaft), _feature_world(hole)
    axis = Ms[:3, 2] / np.linalg.norm(Ms[:3, 2])
    origin = Ms[:3, 3]
    notes = []
    if abs(float(axis @ Mh[:3, 2])) < 0.999:
        notes.append("the shaft and hole axes of a 'fits' relation are not parallel")
    entry = Mh[:3, 3]
    bottom = entry - (hole.length or 0.0) * Mh[:3, 2] / np.linalg.norm(Mh[:3, 2])
    t_hole = sorted(((entry - origin) @ axis, (bottom - origin) @ axis))
    lo, hi = max(0.0, t_hole[0]), min(shaft.length or 0.0, t_hole[1])
    if hi <= lo + 1e-9:
        if (shaft.length or 0) > 0 and (hole.length or 0) > 0:
            notes.append("the shaft and the hole of a 'fits' relation do not overlap along the axis")
        lo, hi = 0.0, max(shaft.length or 0.0, hole.length or 0.0, 1e-3)
    radius = shaft.radius or hole.radius or 0.0
    clearance = max(0.0, (hole.radius or radius) - radius)
    u = Ms[:3, 0] / np.linalg.norm(Ms[:3, 0])
    v = np.cross(axis, u)
    out = []
    for k in range(FIT_NORMALS):
        a = 2 * math.pi * k / FIT_NORMALS
        radial = math.cos(a) * u + math.sin(a) * v
        base = origin + radius * radial
        region = np.array([base + lo * axis, base + hi * axis])
        out.append(Contact(relation.p, relation.q, region, sign * radial, "face_face", ssr=ssr,
                           relation=relation, clearance=clearance, frictionless=True, notes=list(notes)))
    return out


def derive_contacts(relation: Any) -> list[Contact]:
    """The contacts of one relation derived from its SSRs (none for aligned/coplanar)."""
    out: list[Contact] = []
    for ssr in relation.ssrs:
        if ssr.featureP is None or ssr.featureQ is None or ssr.type is None:
            continue
        kind = ssr.type.name
        if kind == "against":
            out.extend(_against(ssr, relation))
        elif kind == "fits":
            out.extend(_fits(ssr, relation))
    return out


def _model_contacts(relation: Any) -> list[Contact]:
    out = []
    for pc in relation.contacts:
        region = np.array([[pt.x, pt.y, pt.z] for pt in pc.region]).reshape(-1, 3)
        n = np.array(list(pc.normal), float)
        if len(n) != 3 or np.linalg.norm(n) == 0:
            continue
        out.append(Contact(relation.p, relation.q, region, n / np.linalg.norm(n),
                           pc.type.name if pc.type is not None else "face_face",
                           pc.attachment.name if pc.attachment is not None else "no_attach",
                           derived=bool(pc.derived), relation=relation))
    return out


def relation_contacts(relation: Any) -> list[Contact]:
    """The user's contacts of a relation when it gives any, else the ones derived from its
    SSRs. Contacts marked ``derived`` in the model (written back by the tool) are a view
    of the SSRs, so they are derived afresh rather than read."""
    given = _model_contacts(relation)
    if given and not all(c.derived for c in given):
        return [c for c in given if not c.derived]
    derived = derive_contacts(relation)
    return derived if derived or not given else given


def assembly_contacts(assembly: Any) -> list[Contact]:
    """Every contact of the assembly, relation by relation."""
    return [c for r in assembly.relations for c in relation_contacts(r)]


def check_contacts(contacts: Iterable[Contact], tolerance: float = PROXIMITY_TOLERANCE) -> list[Diagnostic]:
    """Warnings for derived contacts whose region is not on both parts' surfaces.

    The distances from each part's surface are those of trimesh's proximity query on its
    mesh, computed from the placed triangles without making the mesh
    (:func:`highlap_mde.geometry.proximity.surface_distances`)."""
    from highlap_mde.geometry.csg import component_facets
    from highlap_mde.geometry.proximity import surface_distances

    diags: list[Diagnostic] = []

    checked = [c for c in contacts if c.derived and c.ssr is not None]
    # the distances of every checked point from each component's surface, one query per
    # component (a point's distance does not depend on the other points of the query)
    points = [np.vstack([c.region, c.region.mean(axis=0, keepdims=True)]) for c in checked]
    asked: dict[int, list[int]] = {}
    owner: dict[int, Any] = {}
    for k, c in enumerate(checked):
        for who in (c.p, c.q):
            asked.setdefault(id(who), []).append(k)
            owner[id(who)] = who
    distances: dict[tuple[int, int], float] = {}
    for key, ks in asked.items():
        ks = list(dict.fromkeys(ks))
        found = surface_distances(*component_facets(owner[key]), np.vstack([points[k] for k in ks]))
        start = 0
        for k in ks:
            distances[(k, key)] = float(np.min(found[start:start + len(points[k])]))
            start += len(points[k])
    reported: set[tuple[int, str]] = set()
    for k, c in enumerate(checked):
        file, line, path = location(c.ssr)
        for note in c.notes:
            if (id(c.ssr), note) not in reported:
                reported.add((id(c.ssr), note))
                diags.append(Diagnostic(file, line, "warning", f"{ssr_text(c.ssr)}: {note}", path))
        allowance = tolerance + c.clearance
        for who, allowed in ((c.p, allowance), (c.q, allowance)):
            dist = distances[(k, id(who))]
            if dist > allowed:
                msg = (f"{ssr_text(c.ssr)}: the derived contact lies {dist * 1000:.3f} mm from the "
                       f"surface of {who.name} (allowed {allowed * 1000:.3f} mm); the parts do not touch "
                       f"there: check the feature frames against the solids")
                if (id(c.ssr), msg) not in reported:
                    reported.add((id(c.ssr), msg))
                    diags.append(Diagnostic(file, line, "warning", msg, path))
    return diags


def write_contacts(assembly: Any, contacts: Sequence[Contact] | None = None) -> int:
    """Store derived contacts in the model (``derived = true``) for relations without
    contacts, so a user sees them in Eclipse; returns the number written."""
    from highlap_mde.model.metamodel import metamodel

    mm = metamodel()
    contacts = list(contacts) if contacts is not None else assembly_contacts(assembly)
    written = 0
    touched: set[int] = set()
    for c in contacts:
        rel = c.relation
        if rel is None or not c.derived:
            continue
        if rel.contacts and id(rel) not in touched:
            continue  # the relation has contacts already (the user's or written before)
        touched.add(id(rel))
        pc = mm.assembly.PhysicalContact()
        for v in c.region:
            pc.region.append(mm.assembly.Point(x=float(v[0]), y=float(v[1]), z=float(v[2])))
        pc.normal.extend([float(x) + 0.0 for x in np.round(c.normal, 12)])
        pc.type = getattr(mm.assembly.ContactType, c.type)
        pc.attachment = getattr(mm.assembly.AttachmentType, c.attachment)
        pc.derived = True
        rel.contacts.append(pc)
        written += 1
    return written
