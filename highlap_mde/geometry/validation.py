"""Geometric checks of an assembly model, and :func:`validate`, every check of a model file.

The model stage checks what needs no solid (:mod:`highlap_mde.model.structure` on
the XML, :mod:`highlap_mde.model.semantics` on the loaded model); what needs the
solid's mesh is checked here, in the world frame of the assembled product (metres):

* each feature frame lies on its component's solid (within
  :data:`~highlap_mde.model.semantics.SURFACE_TOLERANCE`): a face has a facet of the
  solid in its plane with its outward normal within its extent, a shaft's or hole's
  cylinder wall is on the solid at the root/entry and at mid-length, an edge's
  midpoint is on the surface. The solid is meshed by
  :func:`highlap_mde.geometry.csg.component_mesh`. The axis point of a shaft lies
  inside the material and that of a hole in the air, so for these two the points
  checked are on the cylinder wall (radius r from the axis), which also checks the
  radius and the direction of z;
* the assembled solids do not interpenetrate (:mod:`highlap_mde.geometry.interference`),
  once the other checks pass.

Validators collect all diagnostics rather than stopping at the first.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from typing import Any, TypeAlias

import numpy as np

from highlap_mde._fork import can_fork, in_child
from highlap_mde.errors import Diagnostic, HighlapError
from highlap_mde.geometry.csg import component_mesh
from highlap_mde.model import frames
from highlap_mde.model.resource import ModelSet, location
from highlap_mde.model.semantics import ANGLE_TOLERANCE, SURFACE_TOLERANCE, check_semantics, meshable

__all__ = ["validate", "validate_in_child", "checks_in_child", "has_errors", "check_model", "check_on_solid"]


def validate(path: str | os.PathLike[str], models: ModelSet | None = None) -> list[Diagnostic]:
    """All diagnostics of the model in ``path`` (an empty list for a clean model):
    structural ones when it does not load, else :func:`check_model`'s."""
    models = models or ModelSet()
    try:
        root = models.load(path)
    except HighlapError as exc:
        return exc.as_diagnostics()
    return check_model(root)


def validate_in_child(path: str | os.PathLike[str], models: ModelSet) -> tuple[Callable[[], list[Diagnostic]], bool]:
    """:func:`validate` with the checks of the loaded model (:func:`check_model`) run in a
    forked child process while the caller goes on, where one can be forked
    (:func:`highlap_mde._fork.in_child`), else here and now. The model is loaded here,
    into ``models``, first. Returns the function that gives the diagnostics (waiting for
    the child) and whether a child computes them (if not, they are known already)."""
    pending, in_background = checks_in_child(path, models)
    return (lambda: pending()[0]), in_background


#: what :func:`checks_in_child` finds: the diagnostics of :func:`check_model` and the
#: warnings of the contact check (None when it was not run)
Checks: TypeAlias = tuple[list[Diagnostic], list[Diagnostic] | None]


def checks_in_child(path: str | os.PathLike[str], models: ModelSet,
                    contacts: bool = False) -> tuple[Callable[[], Checks], bool]:
    """:func:`validate_in_child`, and with ``contacts`` the child also compares the
    assembly's derived contacts with the meshes
    (:func:`~highlap_mde.geometry.contacts.check_contacts`, the planner's warnings), so
    that the caller, which plans meanwhile, needs no meshes of its own. The function
    returned gives (diagnostics, contact warnings); the warnings are None where no child
    ran them (no child, a model with errors, or a check that failed: the caller then
    checks the contacts itself, and meets the same failure)."""
    try:
        root = models.load(path)
    except HighlapError as exc:
        found = exc.as_diagnostics()
        return (lambda: (found, None)), False
    if not can_fork():
        found = check_model(root)
        return (lambda: (found, None)), False
    return in_child(_checks, root, contacts), True


def _checks(root: Any, contacts: bool) -> Checks:
    found = check_model(root)
    if not contacts or has_errors(found) or root is None or root.eClass.name != "Assembly":
        return found, None
    from highlap_mde.geometry.contacts import assembly_contacts, check_contacts

    try:
        warnings = check_contacts(assembly_contacts(root))
    except Exception:  # the planner derives the contacts too and reports what fails there
        return found, None
    return found, warnings


def has_errors(diagnostics: list[Diagnostic]) -> bool:
    return any(d.severity == "error" for d in diagnostics)


def check_model(root: Any) -> list[Diagnostic]:
    """The semantic and the geometric findings of a loaded model, by file and line
    (``[]`` for a root that is not an assembly)."""
    found = check_semantics(root) + check_on_solid(root)
    if root is not None and root.eClass.name == "Assembly" and not has_errors(found):
        # the solids are sound: do they interpenetrate where they are assembled?
        from highlap_mde.geometry.interference import interference_diagnostics

        found += interference_diagnostics(root)
    return sorted(found, key=lambda d: (d.file, d.line))


def _diag(obj: Any, message: str) -> Diagnostic:
    file, line, path = location(obj)
    return Diagnostic(file, line, "error", message, path)


def _surface_distances(mesh: Any, points: np.ndarray) -> np.ndarray:
    """Distance (m) of each point (n, 3) from the surface of the mesh, in the mesh's frame.

    Exact: the triangles that can hold the nearest surface point come from trimesh's
    r-tree (those whose bounding box is within the distance of the nearest vertex),
    and the least exact point-triangle distance among them is taken. Not
    ``trimesh.proximity.closest_point``'s distance: where two candidates are within
    ``trimesh.tol.merge`` (1e-8) in *squared* distance it prefers the one whose normal
    faces the point, which near a millimetre-sized surface can be the farther by tens
    of micrometres (up to 0.1 mm at the surface)."""
    import trimesh  # with the meshes (see highlap_mde.geometry.csg)
    from trimesh.triangles import closest_point

    points = np.asarray(points, dtype=float).reshape(-1, 3)
    every = np.arange(len(mesh.faces))
    # a point always has the faces around its nearest vertex; all faces should that fail
    candidates = [c if len(c) else every for c in trimesh.proximity.nearby_faces(mesh, points)]
    counts = np.array([len(c) for c in candidates])
    faces = np.concatenate(candidates).astype(np.int64)
    query = np.repeat(points, counts, axis=0)
    near = closest_point(np.asarray(mesh.triangles, dtype=float)[faces], query)
    dist = np.linalg.norm(near - query, axis=1)
    return np.minimum.reduceat(dist, np.concatenate([[0], np.cumsum(counts)[:-1]]))


def _face_support(mesh: Any, M: np.ndarray) -> float:
    """Distance (m) from the face origin to the nearest facet of the solid that lies in the
    face's plane with the face's outward normal (inf when there is none)."""
    from trimesh.triangles import closest_point

    origin, normal = M[:3, 3], M[:3, 2]
    normals = np.asarray(mesh.face_normals, dtype=float)
    tris = np.asarray(mesh.triangles, dtype=float)
    aligned = normals @ normal >= math.cos(ANGLE_TOLERANCE)
    in_plane = np.abs((tris[:, 0, :] - origin) @ normal) <= SURFACE_TOLERANCE
    candidates = tris[aligned & in_plane]
    if len(candidates) == 0:
        return math.inf
    near = closest_point(candidates, np.repeat(origin[None, :], len(candidates), axis=0))
    return float(np.min(np.linalg.norm(near - origin, axis=1)))


def _wall_points(M: np.ndarray, radius: float, along: float) -> np.ndarray:
    """Four points on a cylinder wall of the given radius around the frame's z axis, at
    ``along`` (m) on z from the origin (frame given as a world matrix)."""
    o, x, y, z = M[:3, 3], M[:3, 0], M[:3, 1], M[:3, 2]
    c = o + along * z
    return np.array([c + radius * x, c + radius * y, c - radius * x, c - radius * y])


def check_on_solid(root: Any) -> list[Diagnostic]:
    """Every feature frame of the assembly ``root`` that is off its component's solid
    (errors, located at the feature; a solid that cannot be meshed at the solid)."""
    if root is None or root.eClass.name != "Assembly":
        return []
    found: list[Diagnostic] = []
    for comp in root.components:
        if not comp.features or comp.solid is None:
            continue
        if not meshable(comp):
            continue  # the frame and size checks report why
        try:
            mesh = component_mesh(comp, world=True)
        except Exception as exc:  # a solid that cannot be meshed is reported, not raised
            message = getattr(exc, "message", None) or str(exc)
            found.append(_diag(comp.solid, f"cannot build the solid of '{comp.name}': {message}"))
            continue
        if mesh is None or len(mesh.faces) == 0:
            found.append(_diag(comp.solid, f"the solid of '{comp.name}' is empty"))
            continue
        for f in comp.features:
            if f.type is None or f.frame is None:
                continue
            found += _feature_on_solid(f, comp, mesh)
    return found


def _feature_on_solid(f: Any, comp: Any, mesh: Any) -> list[Diagnostic]:
    M = frames.world_matrix(comp, f.frame)
    kind = f.type.name
    tol_mm = SURFACE_TOLERANCE * 1e3
    label = f"the {kind} '{comp.name}.{f.name}'"
    if kind == "face":
        if f.radius > 0:
            reach = f.radius
        elif f.width > 0 or f.height > 0:
            reach = math.hypot(f.width, f.height) / 2
        else:
            reach = math.inf
        d = _face_support(mesh, M)
        if d > reach + SURFACE_TOLERANCE:
            where = ("no facet of the solid lies in its plane with its normal" if math.isinf(d)
                     else f"the nearest facet in its plane with its normal is {d * 1e3:.3g} mm from its centre")
            return [_diag(f, f"feature frame off the solid: {label}: {where} (tolerance {tol_mm:g} mm); "
                             "put the frame's origin on the face and its z along the outward normal")]
        return []
    if kind in ("shaft", "hole"):
        sign = 1.0 if kind == "shaft" else -1.0  # a shaft extends along +z, a hole into -z
        levels = [0.0] + ([sign * f.length / 2] if f.length > 0 else [])
        points = np.vstack([_wall_points(M, f.radius, a) for a in levels])
        worst = float(np.max(_surface_distances(mesh, points)))
        if worst > SURFACE_TOLERANCE:
            toward = "toward its free end" if kind == "shaft" else "out of the hole"
            return [_diag(f, f"feature frame off the solid: {label}: its cylinder wall (radius "
                             f"{f.radius * 1e3:g} mm) is up to {worst * 1e3:.3g} mm from the solid's surface "
                             f"(tolerance {tol_mm:g} mm); check the frame's position, its z ({toward}), "
                             "the radius and the length")]
        return []
    d = float(_surface_distances(mesh, M[:3, 3][None, :])[0])
    if d > SURFACE_TOLERANCE:
        return [_diag(f, f"feature frame off the solid: {label}: its origin is {d * 1e3:.3g} mm from the "
                         f"solid's surface (tolerance {tol_mm:g} mm)")]
    return []
