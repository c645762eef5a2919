"""Semantic checks of a loaded assembly model (RM = <C, R, H>, paper section III-A).

These run after :mod:`highlap_mde.model.structure` found the file well-formed
against the metamodel, on the pyecore objects, and locate each finding with
:func:`highlap_mde.model.resource.location` (file, line, model path).

What is checked, in the world frame of the assembled product (metres, radians):

* every ``Frame`` is a proper rigid transform (finite, unit quaternion);
* names are unique: components, features within a component, tools, subassemblies;
* a relation joins two different components; a relation's explicit transform
  pTq agrees with the base frames;
* each symbolic spatial relation (SSR) joins a feature of its relation's ``p``
  (``featureP``) and one of its ``q`` (``featureQ``), and its feature types and
  geometry agree with its type:

  - ``fits``: a shaft and a hole (either order), collinear axes, hole radius at
    least the shaft radius (less :data:`PRESSURE_FIT_INTERFERENCE` when the
    relation has a ``pressure_fit`` contact) and at most
    :data:`FIT_MAX_CLEARANCE` larger;
  - ``against``: two faces with opposite normals (frame z) in one plane;
  - ``coplanar``: two faces with the same normal in one plane;
  - ``aligned``: two axial features (shaft, hole: axis z; edge: axis x) with
    collinear axes;

* the hierarchy H is a tree (containment makes it one) in which no component
  belongs to two sibling subassemblies and every component is one of the
  assembly's;
* every component has its tool, a positive mass, a friction coefficient >= 0;
  feature sizes are finite and not negative, shafts and holes have a radius, CSG
  primitives have dimensions between :data:`MIN_SIZE` and :data:`MAX_SIZE`
  (a warning above :data:`LARGE_SIZE`: millimetres typed as metres); a contact
  normal is a unit vector; gravity has 3 values;
* warnings: the relations leave the components, or the components of a
  subassembly, in unconnected groups (the planner joins connected halves only);

Whether each feature frame lies on its component's solid needs the solid's mesh:
the geometry stage checks it, for the components that :func:`meshable` lets through
(:mod:`highlap_mde.geometry.validation`, which also holds
:func:`~highlap_mde.geometry.validation.validate`, every check of a file).

Other roots (AND/OR graphs, task programs) have no semantic checks here: their
structure is all this module-level validator knows.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator
from typing import Any

import numpy as np

from highlap_mde.errors import Diagnostic
from highlap_mde.model import frames
from highlap_mde.model.resource import location

__all__ = [
    "check_semantics",
    "ANGLE_TOLERANCE",
    "POSITION_TOLERANCE",
    "FIT_MAX_CLEARANCE",
    "PRESSURE_FIT_INTERFERENCE",
    "SURFACE_TOLERANCE",
    "UNIT_TOLERANCE",
    "MIN_SIZE",
    "MAX_SIZE",
    "LARGE_SIZE",
    "meshable",
]

ANGLE_TOLERANCE: float = math.radians(1.0)
"""Largest angle (rad) between two axes or normals that count as parallel or opposite."""

POSITION_TOLERANCE: float = 1e-4
"""Largest distance (m) between two axes that count as collinear, or two planes as one."""

FIT_MAX_CLEARANCE: float = 1e-3
"""Largest radial clearance (m) of a ``fits`` SSR: hole radius minus shaft radius <= 1 mm."""

PRESSURE_FIT_INTERFERENCE: float = 1e-4
"""Largest radial interference (m) of a ``fits`` SSR whose relation has a ``pressure_fit``
contact: there the shaft may be up to 0.1 mm larger than the hole; otherwise the hole
radius must be at least the shaft radius."""

SURFACE_TOLERANCE: float = 5e-4
"""Largest distance (m) of a feature frame's checked points from the component's solid surface."""

UNIT_TOLERANCE: float = 1e-6
"""Largest deviation of a contact normal's length from 1."""

MIN_SIZE: float = 1e-6
"""Smallest dimension (m) of a CSG primitive (1 micrometre): anything smaller is a typing
mistake, and meshing it would degenerate."""

MAX_SIZE: float = 1e3
"""Largest dimension (m) of a CSG primitive (1 km): anything larger is a typing mistake."""

LARGE_SIZE: float = 10.0
"""A CSG dimension above this (m) gets a warning: sizes are in metres, not millimetres."""


def _diag(obj: Any, message: str, severity: str = "error") -> Diagnostic:
    file, line, path = location(obj)
    return Diagnostic(file, line, severity, message, path)


def _is(obj: Any, class_name: str) -> bool:
    return obj is not None and any(c.name == class_name for c in [obj.eClass, *obj.eClass.eAllSuperTypes()])


def _all(root: Any) -> Iterator[Any]:
    yield root
    yield from root.eAllContents()


def check_semantics(root: Any) -> list[Diagnostic]:
    """Every semantic finding of the model under ``root`` (``[]`` for a non-assembly root)."""
    if root is None or root.eClass.name != "Assembly":
        return []
    found: list[Diagnostic] = []
    found += _check_frames(root)
    found += _check_names(root)
    found += _check_components(root)
    found += _check_relations(root)
    found += _check_hierarchy(root)
    found += _check_connected(root)
    return sorted(found, key=lambda d: (d.file, d.line))


# --------------------------------------------------------------------------- frames and names


def _check_frames(root: Any) -> list[Diagnostic]:
    found = []
    for obj in _all(root):
        if obj.eClass.name == "Frame":
            why = frames.rigidity_error(obj)
            if why is not None:
                found.append(_diag(obj, f"not a proper rigid transform: {why}; "
                                        "normalise (qw, qx, qy, qz)"))
    return found


def _duplicates(objects: Iterable[Any], what: str, scope: str) -> list[Diagnostic]:
    seen: dict[str, Any] = {}
    found = []
    for obj in objects:
        name = obj.name
        if name in seen:
            first_line = location(seen[name])[1]
            found.append(_diag(obj, f"duplicate {what} name '{name}' {scope} (first at line {first_line}); "
                                    "names must be unique because references and plans use them"))
        else:
            seen[name] = obj
    return found


def _check_names(root: Any) -> list[Diagnostic]:
    found = _duplicates(root.components, "component", "in the assembly")
    for c in root.components:
        found += _duplicates(c.features, "feature", f"in component '{c.name}'")
    found += _duplicates(root.tools, "tool", "in the assembly")
    if root.hierarchy is not None:
        subs = [s for s in _all(root.hierarchy) if s.eClass.name == "Subassembly"]
        found += _duplicates(subs, "subassembly", "in the hierarchy")
    return found


# --------------------------------------------------------------------------- components


def _check_components(root: Any) -> list[Diagnostic]:
    found = []
    tools = list(root.tools)
    if len(root.gravity) not in (0, 3):
        found.append(_diag(root, f"gravity has {len(root.gravity)} value(s); give all three "
                                 "(x y z, m/s^2, world frame) or none for (0 0 -9.81)"))
    for c in root.components:
        if c.tool is None:
            names = ", ".join(t.name for t in tools) or "none defined: add a <tools> element"
            found.append(_diag(c, f"component '{c.name}' has no tool; set its 'tool' to the tool that "
                                  f"handles it (the assembly's tools: {names})"))
        if not (math.isfinite(c.mass) and c.mass > 0):
            found.append(_diag(c, f"component '{c.name}' has mass {c.mass:g} kg; the mass must be positive and finite"))
        if not (math.isfinite(c.friction) and c.friction >= 0):
            found.append(_diag(c, f"component '{c.name}' has friction coefficient {c.friction:g}; "
                                  "it must be 0 or more"))
        for f in c.features:
            for attr in ("radius", "length", "width", "height"):
                v = getattr(f, attr)
                if not (math.isfinite(v) and v >= 0):
                    found.append(_diag(f, f"feature '{c.name}.{f.name}' has {attr} {v:g} m; "
                                          "sizes must be finite and 0 or more"))
            if f.type is not None and f.type.name in ("shaft", "hole") and not f.radius > 0:
                found.append(_diag(f, f"the {f.type.name} '{c.name}.{f.name}' needs a positive radius (m)"))
    for obj in _all(root):
        name = obj.eClass.name
        for attr in _DIMENSIONS.get(name, ()):
            v = getattr(obj, attr)
            if not _good_size(v):
                found.append(_diag(obj, f"the {name} has {attr} {v:g} m; it must be a length between "
                                        f"{MIN_SIZE * 1e6:g} micrometre and {MAX_SIZE:g} m"))
            elif v > LARGE_SIZE:
                found.append(_diag(obj, f"the {name} has {attr} {v:g} m: sizes are in metres (is this "
                                        "millimetres?)", "warning"))
        if name == "MeshFile" and not (math.isfinite(obj.scale) and obj.scale > 0):
            found.append(_diag(obj, f"the MeshFile has scale {obj.scale:g}; it must be positive"))
        if name == "PhysicalContact" and len(obj.normal) == 3:
            n = float(np.linalg.norm(np.array(list(obj.normal), dtype=float)))
            if not abs(n - 1.0) <= UNIT_TOLERANCE:
                found.append(_diag(obj, f"the contact normal has length {n:.6g}; it must be a unit vector"))
    return found


_DIMENSIONS = {"Box": ("sx", "sy", "sz"), "Cylinder": ("radius", "length"), "Sphere": ("radius",)}


def _good_size(v: float) -> bool:
    return MIN_SIZE <= v <= MAX_SIZE  # False for NaN


def meshable(component: Any) -> bool:
    """Whether the component's CSG tree has proper sizes and frames (else :func:`check_semantics`
    says why), so that the geometry stage can mesh it."""
    for obj in _all(component):
        name = obj.eClass.name
        if name == "Frame" and frames.rigidity_error(obj) is not None:
            return False
        if any(not _good_size(getattr(obj, a)) for a in _DIMENSIONS.get(name, ())):
            return False
        if name == "MeshFile" and not (math.isfinite(obj.scale) and obj.scale > 0):
            return False
    return True


# --------------------------------------------------------------------------- relations and SSRs


def _world(feature: Any) -> np.ndarray:
    """World matrix of a feature frame (its component's base frame times the feature frame)."""
    return frames.world_matrix(feature.eContainer(), feature.frame)


def _axis(feature: Any, M: np.ndarray) -> np.ndarray:
    """The feature's axis in the world frame: x for an edge, z otherwise."""
    return np.asarray(M[:3, 0] if feature.type.name == "edge" else M[:3, 2])


def _angle(u: np.ndarray, v: np.ndarray) -> float:
    c = float(np.dot(u, v) / (np.linalg.norm(u) * np.linalg.norm(v)))
    return math.acos(max(-1.0, min(1.0, c)))


def _line_distance(p: np.ndarray, a: np.ndarray, q: np.ndarray) -> float:
    """Distance of point q from the line through p along the unit vector a."""
    d = q - p
    return float(np.linalg.norm(d - np.dot(d, a) * a))


def _name(feature: Any) -> str:
    return f"{feature.eContainer().name}.{feature.name}"


def _rigid_ok(*features: Any) -> bool:
    for f in features:
        for fr in (f.frame, f.eContainer().base):
            if fr is not None and frames.rigidity_error(fr) is not None:
                return False
    return True


def _check_relations(root: Any) -> list[Diagnostic]:
    found: list[Diagnostic] = []
    for rel in root.relations:
        p, q = rel.p, rel.q
        if p is None or q is None:
            continue
        if p is q:
            found.append(_diag(rel, f"the relation joins component '{p.name}' with itself; "
                                    "p and q must be two different components"))
            continue
        if rel.transform is not None and _rigid_ok(*p.features, *q.features) \
                and frames.rigidity_error(rel.transform) is None \
                and p.base is not None and q.base is not None \
                and frames.rigidity_error(p.base) is None and frames.rigidity_error(q.base) is None:
            derived = np.linalg.inv(frames.world_matrix(p)) @ frames.world_matrix(q)
            given = frames.to_matrix(rel.transform)
            dpos = float(np.linalg.norm(derived[:3, 3] - given[:3, 3]))
            drot = _angle_between_rotations(derived[:3, :3], given[:3, :3])
            if dpos > POSITION_TOLERANCE or drot > ANGLE_TOLERANCE:
                found.append(_diag(rel.transform, f"the transform pTq disagrees with the base frames of "
                                                  f"'{p.name}' and '{q.name}' by {dpos * 1e3:.3g} mm and "
                                                  f"{math.degrees(drot):.3g} deg; fix it or remove it "
                                                  "(it is derived from the base frames when absent)"))
        pressure = any(c.attachment is not None and c.attachment.name == "pressure_fit" for c in rel.contacts)
        for ssr in rel.ssrs:
            found += _check_ssr(ssr, p, q, pressure)
    return found


def _angle_between_rotations(R1: np.ndarray, R2: np.ndarray) -> float:
    c = (float(np.trace(R1.T @ R2)) - 1.0) / 2.0
    return math.acos(max(-1.0, min(1.0, c)))


def _check_ssr(ssr: Any, p: Any, q: Any, pressure_fit: bool) -> list[Diagnostic]:
    fp, fq = ssr.featureP, ssr.featureQ
    if fp is None or fq is None or ssr.type is None:
        return []
    found = []
    if fp.eContainer() is not p:
        found.append(_diag(ssr, f"featureP '{_name(fp)}' is not a feature of the relation's p '{p.name}'; "
                                f"an SSR joins a feature of p (featureP) and one of q (featureQ)"))
    if fq.eContainer() is not q:
        found.append(_diag(ssr, f"featureQ '{_name(fq)}' is not a feature of the relation's q '{q.name}'; "
                                f"an SSR joins a feature of p (featureP) and one of q (featureQ)"))
    if found or fp.type is None or fq.type is None:
        return found
    kind = ssr.type.name
    types = {fp.type.name, fq.type.name}
    pair = f"'{_name(fp)}' ({fp.type.name}) and '{_name(fq)}' ({fq.type.name})"
    if kind == "fits" and types != {"shaft", "hole"}:
        return [_diag(ssr, f"fits needs a shaft and a hole, but joins {pair}")]
    if kind in ("against", "coplanar") and types != {"face"}:
        return [_diag(ssr, f"{kind} needs two faces, but joins {pair}")]
    if kind == "aligned" and not types <= {"shaft", "hole", "edge"}:
        return [_diag(ssr, f"aligned needs two axial features (shaft, hole or edge), but joins {pair}")]
    if not _rigid_ok(fp, fq):
        return []  # the frame diagnostics say what is wrong; the geometry is meaningless
    Mp, Mq = _world(fp), _world(fq)
    op, oq = Mp[:3, 3], Mq[:3, 3]
    ap, aq = _axis(fp, Mp), _axis(fq, Mq)
    angle = _angle(ap, aq)
    deg = math.degrees(angle)
    if kind in ("fits", "aligned"):
        if min(angle, math.pi - angle) > ANGLE_TOLERANCE:
            found.append(_diag(ssr, f"{kind}: the axes of {pair} are not parallel ({deg:.3g} deg apart, "
                                    f"world frame); they must be collinear"))
        else:
            dist = _line_distance(op, ap, oq)
            if dist > POSITION_TOLERANCE:
                found.append(_diag(ssr, f"{kind}: the axes of {pair} are parallel but {dist * 1e3:.3g} mm "
                                        f"apart (tolerance {POSITION_TOLERANCE * 1e3:g} mm); they must be collinear"))
    if kind == "fits":
        shaft, hole = (fp, fq) if fp.type.name == "shaft" else (fq, fp)
        clearance = hole.radius - shaft.radius
        low = -PRESSURE_FIT_INTERFERENCE if pressure_fit else 0.0
        if clearance < low - 1e-12:
            found.append(_diag(ssr, f"fits: the shaft '{_name(shaft)}' (radius {shaft.radius * 1e3:g} mm) is "
                                    f"larger than the hole '{_name(hole)}' (radius {hole.radius * 1e3:g} mm)"
                                    + ("" if not pressure_fit else
                                       f" by more than the pressure-fit allowance of "
                                       f"{PRESSURE_FIT_INTERFERENCE * 1e3:g} mm")))
        elif clearance > FIT_MAX_CLEARANCE + 1e-12:
            found.append(_diag(ssr, f"fits: the radii do not match: hole '{_name(hole)}' "
                                    f"{hole.radius * 1e3:g} mm, shaft '{_name(shaft)}' {shaft.radius * 1e3:g} mm, "
                                    f"radial clearance {clearance * 1e3:.3g} mm > "
                                    f"{FIT_MAX_CLEARANCE * 1e3:g} mm allowed"))
    if kind in ("against", "coplanar"):
        want_opposite = kind == "against"
        off = math.pi - angle if want_opposite else angle
        if off > ANGLE_TOLERANCE:
            how = "opposite directions" if want_opposite else "the same direction"
            found.append(_diag(ssr, f"{kind}: the normals (frame z, world frame) of {pair} must point in {how}, "
                                    f"but are {deg:.3g} deg apart"))
        else:
            dist = abs(float(np.dot(oq - op, ap)))
            if dist > POSITION_TOLERANCE:
                found.append(_diag(ssr, f"{kind}: the planes of {pair} are {dist * 1e3:.3g} mm apart "
                                        f"(tolerance {POSITION_TOLERANCE * 1e3:g} mm); they must coincide"))
    return found


# --------------------------------------------------------------------------- hierarchy


def _check_hierarchy(root: Any) -> list[Diagnostic]:
    top = root.hierarchy
    if top is None:
        return []
    found: list[Diagnostic] = []
    members = {id(c) for c in root.components}

    def scope(sub: Any, visiting: set[int]) -> dict[int, Any]:
        """The components of ``sub`` and of all its descendants, by id."""
        if id(sub) in visiting:  # cannot happen through containment; kept as a guard
            found.append(_diag(sub, f"the subassembly '{sub.name}' contains itself"))
            return {}
        visiting = visiting | {id(sub)}
        result: dict[int, Any] = {}
        for c in sub.components:
            if id(c) not in members:
                found.append(_diag(sub, f"the subassembly '{sub.name}' lists '{c.name}', which is not a "
                                        "component of this assembly"))
            result[id(c)] = c
        owner: dict[int, Any] = {}
        for child in sub.children:
            for key, c in scope(child, visiting).items():
                if key in owner:
                    found.append(_diag(child, f"component '{c.name}' is in two sibling subassemblies, "
                                              f"'{owner[key].name}' and '{child.name}' (both in "
                                              f"'{sub.name}'); a component belongs to at most one"))
                else:
                    owner[key] = child
                result[key] = c
        return result

    scope(top, set())
    return found


# --------------------------------------------------------------------------- liaison graph


def _groups(members: list[Any], root: Any) -> list[list[Any]]:
    """The connected groups of ``members`` under the assembly's relations (in model order)."""
    index = {id(c): i for i, c in enumerate(members)}
    parent = list(range(len(members)))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for rel in root.relations:
        if rel.p is not None and rel.q is not None and id(rel.p) in index and id(rel.q) in index:
            parent[find(index[id(rel.p)])] = find(index[id(rel.q)])
    groups: dict[int, list[Any]] = {}
    for i, c in enumerate(members):
        groups.setdefault(find(i), []).append(c)
    return list(groups.values())


def _shown(groups: list[list[Any]]) -> str:
    return "; ".join("{" + ", ".join(c.name for c in g) + "}" for g in groups)


def _check_connected(root: Any) -> list[Diagnostic]:
    """Warnings: the planner joins connected halves only (section III-B), so every component
    and every subassembly of H must be connected through relations."""
    found = []
    groups = _groups(list(root.components), root)
    if len(groups) > 1:
        found.append(_diag(root, f"the relations split the assembly into {len(groups)} unconnected groups "
                                 f"{_shown(groups)}; the planner can only join components that a relation "
                                 "connects", "warning"))
    if root.hierarchy is not None:
        for sub in _all(root.hierarchy):
            if sub.eClass.name != "Subassembly":
                continue
            members: dict[int, Any] = {}
            for s in _all(sub):
                if s.eClass.name == "Subassembly":
                    for c in s.components:
                        members.setdefault(id(c), c)
            order = [c for c in root.components if id(c) in members]
            parts = _groups(order, root)
            if len(parts) > 1:
                found.append(_diag(sub, f"the subassembly '{sub.name}' is not connected by relations: "
                                        f"{_shown(parts)}; the plan cannot build it as one subtree", "warning"))
    return found
