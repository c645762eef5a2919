"""Decomposition of robot tasks into skill primitives (§IV-B, Table II).

Each classified task is bound to the library's template of its type: every
``PrimitiveTemplate`` is copied into a ``SkillPrimitive`` (``template`` is the
trace link, ``successors`` are mapped to the copies), its sensors are mapped to
the program's sensors, and the task gets

* its **frames** (``RobotTask.frames``): TCP poses in the world frame of the
  workcell, bound from the geometry by the binder of its type (:data:`BINDERS`):
  the grasp from the grasped part and its tool, where the part is supplied
  (:func:`supply_layout`; ``init``, ``approach_grasp``, ``grasp`` and
  ``depart_grasp`` are mapped from the assembled pose to the supply pose), the
  hole from the fitted
  features in the assembled pose, the place from the AGAINST faces, approach and
  depart offsets along the depart direction, the tilted approach by
  ``tilt_angle``; every ``Move``/``HybridMove`` gets the numeric value of its
  target, every compliance frame the value of the frame it names;
* its **parameters** (``RobotTask.parameters``): the library's defaults, then the
  values derived from the geometry (``clearance``, ``search_step``,
  ``searcharea_xy``, ``all_engaged_z``), then the assembly's parameters of the
  same name, which win;
* the **centre of compliance**: for ``Tip``, the tip of the held part relative to
  the TCP (``centreOfComplianceFrame``).

Frames, conventions and the vocabulary: ``docs/skill-primitives.md``; the design
of every template: ``docs/skill-library.md``. Units: metres, radians, newtons.
"""

from __future__ import annotations

import json
import math
import re
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from highlap_mde._resources import data_dir
from highlap_mde.errors import Diagnostic, TransformError
from highlap_mde.geometry.polygon import orthonormal_to
from highlap_mde.model import frames
from highlap_mde.model.metamodel import metamodel
from highlap_mde.model.resource import collector_paused, location
from highlap_mde.runtime.vocabulary import COMPUTED_FRAMES, STATE_LITERALS, TOOL_KINDS
from highlap_mde.transform.classify import TYPE_NAMES, TransformWarning, oriented_ssr, real
from highlap_mde.transform.expressions import comparisons, copy_condition
from highlap_mde.transform.geometry import axis_segment, feature_matrix, world_points
from highlap_mde.transform.handwritten import is_handwritten
from highlap_mde.transform.library import load_library, template_for

__all__ = ["decompose", "Binding", "BINDERS", "bind_task", "grasp_pose", "REQUIRED_PARAMETERS", "SUPPLY_FRAMES", "supply_area", "supply_layout", "supply_transform"]

#: the parameters the binders read (the library must define them; an assembly may override them)
REQUIRED_PARAMETERS = ("approach_offset", "depart_offset", "tilt_angle", "grasp_depth", "guard_overtravel",
                       "search_clearances", "hole_topz", "insertion_force")
#: the frames bound where the part is picked up (mapped to its supply pose); all others stay assembled
SUPPLY_FRAMES = ("init", "approach_grasp", "grasp", "depart_grasp")
_NUMBER = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


@dataclass
class Binding:
    """What a binder computes for one task: frames (4x4, world), derived parameters,
    the tip relative to the TCP, the ordered AGAINST relations (for ``forEach``) and
    the force (N, in that frame's axes) that a HybridMove without a wrench of its own
    applies when its compliance frame is one of ``wrenches``."""

    frames: dict[str, np.ndarray] = field(default_factory=dict)
    derived: dict[str, tuple[float, str, str]] = field(default_factory=dict)
    tip: np.ndarray | None = None
    against: list[Any] = field(default_factory=list)
    wrenches: dict[str, np.ndarray] = field(default_factory=dict)


def _translate(M: np.ndarray, v: np.ndarray) -> np.ndarray:
    out = np.array(M, dtype=float)
    out[:3, 3] = out[:3, 3] + v
    return out


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    a = axis / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.asarray(np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * (K @ K))


def _depart(task: Any) -> np.ndarray:
    d = np.array(list(task.departDirection) or (0.0, 0.0, 1.0), dtype=float)
    n = float(np.linalg.norm(d))
    return d / n if n > 0 else np.array([0.0, 0.0, 1.0])


def grasp_pose(component: Any, d: np.ndarray, tool: Any, depth: float,
               diagnostics: list[Diagnostic] | None = None, obstacles: Sequence[Any] = ()) -> np.ndarray:
    """The grasp TCP pose (world, the part in its assembled pose): on the line through
    the centre of the part's extent along ``d``, ``depth`` below its top (at most half
    its height; 0 for a screw driver, whose bit meets the top), z = -d, the jaws
    closing (TCP y) across the narrowest extent of the part normal to ``d`` whose jaws,
    with the part assembled, meet none of the primitives of ``obstacles`` (the passive
    components: the motor's gear is held across its pin-free side); the narrowest when
    every side is blocked."""
    pts = world_points(component)
    B = frames.world_matrix(component)
    if len(pts) == 0:
        pts = B[:3, 3][None, :]
    heights = pts @ d
    top, bottom = float(heights.max()), float(heights.min())
    centre = (pts.max(axis=0) + pts.min(axis=0)) / 2.0
    if tool is not None and tool.kind is not None and tool.kind.name == "screw_driver":
        depth = 0.0
    depth = min(depth, (top - bottom) / 2.0)
    position = centre - (centre @ d) * d + (top - depth) * d
    candidates: list[tuple[float, int, np.ndarray]] = []
    for i in range(3):
        axis = B[:3, i]
        if abs(axis @ d) > 0.7:
            continue
        candidates.append((round(float(np.ptp(pts @ axis)), 12), i, axis))
    candidates.sort(key=lambda c: (c[0], c[1]))
    best: tuple[float, np.ndarray] | None = (candidates[0][0], candidates[0][2]) if candidates else None
    jaw_tool = tool is not None and tool.kind is not None and tool.kind.name != "screw_driver"
    if jaw_tool and obstacles and len(candidates) > 1:
        for width, _i, axis in candidates:
            if width > float(tool.maxOpening) + 1e-9:
                break
            if _jaws_clear(position, d, axis, width, pts, tool, obstacles):
                best = (width, axis)
                break
    y = orthonormal_to(d, best[1] if best is not None else None)
    z = -d
    x = np.cross(y, z)
    if best is not None and tool is not None and tool.kind is not None and tool.kind.name != "screw_driver" \
            and best[0] > float(tool.maxOpening) + 1e-9 and diagnostics is not None:
        file, line, path = location(real(component))
        diagnostics.append(Diagnostic(file, line, "warning",
                                      f"{component.name} is {best[0]:.4g} m wide across the jaws, more than "
                                      f"the largest opening {float(tool.maxOpening):.4g} m of {tool.name}", path))
    M = np.eye(4)
    M[:3, 0], M[:3, 1], M[:3, 2], M[:3, 3] = x, y, z, position
    return M


def _jaws_clear(position: np.ndarray, d: np.ndarray, axis: np.ndarray, width: float, pts: np.ndarray, tool: Any,
                obstacles: Sequence[Any]) -> bool:
    """Whether the two jaws of ``tool`` closing along ``axis`` on a part ``width`` wide,
    its TCP at ``position`` (z = -d), stay clear of every primitive's bounding box of
    ``obstacles`` (world): each jaw ``jawThickness`` thick beyond the part's side,
    ``jawWidth`` wide, ``jawLength`` long from the TCP back toward the flange."""
    y = axis / float(np.linalg.norm(axis))
    x = np.cross(y, -d)
    along = float(np.mean(pts @ y))
    thick = float(getattr(tool, "jawThickness", 0.008) or 0.008)
    half_w = float(getattr(tool, "jawWidth", 0.02) or 0.02) / 2.0
    length = float(getattr(tool, "jawLength", 0.05) or 0.05)
    base = float(position @ d)
    for other in obstacles:
        corners = world_points(other)
        for box in corners.reshape(-1, 8, 3) if len(corners) % 8 == 0 else [corners]:
            bx, by, bz = box @ x - float(position @ x), box @ y - along, box @ d - base
            if bx.max() <= -half_w or bx.min() >= half_w or bz.max() <= 0.0 or bz.min() >= length:
                continue
            for side in (1.0, -1.0):
                lo, hi = sorted((side * width / 2.0, side * (width / 2.0 + thick)))
                if by.max() > lo and by.min() < hi:
                    return False
    return True


def _common(task: Any, params: dict[str, float], binding: Binding,
            diagnostics: list[Diagnostic] | None) -> tuple[np.ndarray, np.ndarray]:
    """Grasp frames; returns (d, G) with G the grasp TCP pose."""
    d = _depart(task)
    G = grasp_pose(task.active[0], d, task.tool, params["grasp_depth"], diagnostics, obstacles=list(task.passive))
    off = params["approach_offset"]
    binding.frames["approach_grasp"] = _translate(G, off * d)
    binding.frames["grasp"] = G
    binding.frames["depart_grasp"] = binding.frames["approach_grasp"].copy()
    binding.frames["init"] = _translate(G, 2 * off * d)
    return d, G


@dataclass(frozen=True)
class _Fit:
    tip: np.ndarray
    entry: np.ndarray
    engagement: float
    clearance: float


def _fits(task: Any, d: np.ndarray) -> list[_Fit]:
    out: list[_Fit] = []
    for ssr in task.ssrs:
        if ssr.type.name != "fits":
            continue
        fa, fp = oriented_ssr(ssr, task.active)
        a0, a1 = axis_segment(fa)
        p0, p1 = axis_segment(fp)
        tip = a0 if a0 @ d <= a1 @ d else a1
        top = p0 if p0 @ d >= p1 @ d else p1
        e = max(0.0, float((top - tip) @ d))
        hole, shaft = (fa, fp) if fa.type.name == "hole" else (fp, fa)
        out.append(_Fit(tip, tip + e * d, e, float(hole.radius) - float(shaft.radius)))
    return out


def _bind_fits(task: Any, params: dict[str, float], diagnostics: list[Diagnostic] | None,
               tilted: bool = True) -> Binding:
    """Peg-In-Hole (Table II) and Peg-In-Hole n-times: the hole frame of the peg that
    engages first (the largest insertion depth), the tilted approach about the hole
    frame's x axis through the tip, the search from the clearance."""
    binding = Binding()
    d, G = _common(task, params, binding, diagnostics)
    fits = _fits(task, d)
    if not fits:
        raise TransformError(f"{task.name} has no FITS relation to bind a hole frame")
    # the pegs that engage first (the largest insertion depth) lead; with several, their
    # centre is the tip, so the centre of compliance sits between them
    depth = max(f.engagement for f in fits)
    leaders = [f for f in fits if f.engagement >= depth - 1e-6]
    tip = np.mean([f.tip for f in leaders], axis=0)
    lead = _Fit(tip, tip + depth * d, depth, min(f.clearance for f in leaders))
    hole = _translate(G, lead.engagement * d)
    off = params["approach_offset"]
    theta = params["tilt_angle"] if tilted else 0.0
    R = np.eye(4)
    R[:3, :3] = _rotation(G[:3, 0], theta)
    about_tip = np.eye(4)
    about_tip[:3, 3] = lead.entry
    back = np.eye(4)
    back[:3, 3] = -lead.entry
    approach = _translate(about_tip @ R @ back @ hole, off * d)
    binding.frames.update({
        "approach_hole": approach,
        "approach_hole_tilt": approach.copy(),
        "depart_hole_tilt": approach.copy(),
        "hole": hole,
        "assembly": G.copy(),
        # the approach's target: guard_overtravel past the seat, so that a part that enters without
        # touching the rim still ends its approach on the seat's contact force, not at rest above it
        "assembly_guard": _translate(G, -params["guard_overtravel"] * d),
        "depart_assembly": _translate(G, params["depart_offset"] * d),
    })
    binding.tip = np.eye(4)
    binding.tip[:3, 3] = G[:3, :3].T @ (lead.tip - G[:3, 3])
    clearance = min(f.clearance for f in fits)
    binding.derived["clearance"] = (clearance, "m", "hole radius minus shaft radius (the tightest fit of the task)")
    if clearance > 0:
        binding.derived["search_step"] = (clearance, "m", "spiral search step: the clearance")
        binding.derived["searcharea_xy"] = (params["search_clearances"] * clearance, "m",
                                            "search area: search_clearances times the clearance")
    spread = max(f.engagement for f in fits) - min(f.engagement for f in fits)
    binding.derived["all_engaged_z"] = (params["hole_topz"] - spread, "m",
                                        "tip height at which every peg of the task has entered its hole")
    return binding


def _bind_screw(task: Any, params: dict[str, float], diagnostics: list[Diagnostic] | None) -> Binding:
    """Screwing: as Peg-In-Hole, but the approach is straight (a thread starts untilted)."""
    return _bind_fits(task, params, diagnostics, tilted=False)


def _bind_place(task: Any, params: dict[str, float], diagnostics: list[Diagnostic] | None) -> Binding:
    """Put-Down: the place is the assembled pose; the guarded target lies beyond it."""
    binding = Binding()
    d, G = _common(task, params, binding, diagnostics)
    binding.frames.update({
        "approach_place": _translate(G, params["approach_offset"] * d),
        "place": G.copy(),
        "place_guard": _translate(G, -params["guard_overtravel"] * d),
        "depart_assembly": _translate(G, params["depart_offset"] * d),
    })
    return binding


def _gravity_up(task: Any) -> np.ndarray:
    assembly = task.eContainer().assembly if task.eContainer() is not None else None
    g = np.array(list(assembly.gravity) if assembly is not None and len(assembly.gravity) == 3
                 else (0.0, 0.0, -9.81), dtype=float)
    n = float(np.linalg.norm(g))
    return -g / n if n > 0 else np.array([0.0, 0.0, 1.0])


def _bind_alignment(task: Any, params: dict[str, float], diagnostics: list[Diagnostic] | None) -> Binding:
    """Alignment: one guarded move per AGAINST face, the support first. The face normals
    are made orthonormal in that order (u_k), so closing face k along -u_k keeps the
    faces before it closed: against_k is the place raised by approach_offset along
    every later u_j, approach_place along all of them."""
    binding = Binding()
    d, G = _common(task, params, binding, diagnostics)
    up = _gravity_up(task)
    pairs = [(s, *oriented_ssr(s, task.active)) for s in task.ssrs if s.type.name == "against"]
    normals = {id(s): feature_matrix(fp)[:3, 2] for s, _, fp in pairs}
    pairs.sort(key=lambda p: -float(normals[id(p[0])] @ up))
    binding.against = [p[0] for p in pairs]
    units: list[np.ndarray] = []
    for s, _, _ in pairs:
        u = normals[id(s)].copy()
        for v in units:
            u = u - (u @ v) * v
        n = float(np.linalg.norm(u))
        units.append(u / n if n > 1e-9 else np.zeros(3))
    off, guard = params["approach_offset"], params["guard_overtravel"]
    binding.frames["approach_place"] = _translate(G, off * sum(units, np.zeros(3)))
    binding.frames["place"] = G.copy()
    for k, (_s, _fa, fp) in enumerate(pairs, start=1):
        later = sum(units[k:], np.zeros(3))
        against = _translate(G, off * later)
        binding.frames[f"against_{k}"] = against
        binding.frames[f"against_{k}_guard"] = _translate(against, -guard * units[k - 1])
        binding.frames[f"face_{k}"] = feature_matrix(fp)
        # the compliance frame of the slide against face k; the part presses on every face
        # j <= k with align_force along -u_j, so the faces closed before stay closed while it
        # slides. Its x and y are the axes the template leaves free in rotation: for the
        # support (z = u_1) the two tilts, so that the part settles flat; then x = u_1 and
        # y = u_2 (z their cross product, u_3 for a third face): the part turns about the
        # support's normal and about face 2's normal, which keeps it flat on the support and
        # lets it settle flat on face 2, never about the edge where the two faces meet
        if k == 1:
            z = units[0]
            x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
            x = x / np.linalg.norm(x)
            y = np.cross(z, x)
        else:
            x, y = units[0], units[1]
            z = np.cross(x, y)
        slide = np.eye(4)
        slide[:3, :3] = np.column_stack([x, y, z])
        slide[:3, 3] = G[:3, 3]
        binding.frames[f"slide_{k}"] = slide
        push = params.get("align_force", params.get("insertion_force", 10.0))
        binding.wrenches[f"slide_{k}"] = slide[:3, :3].T @ (-push * sum(units[:k], np.zeros(3)))
    binding.frames["depart_assembly"] = _translate(G, params["depart_offset"] * d)
    return binding


#: task type -> binder of its frames and derived parameters
BINDERS: dict[str, Callable[[Any, dict[str, float], list[Diagnostic] | None], Binding]] = {
    "PegInHole": _bind_fits,
    "PegInHoleN": _bind_fits,
    "Screwing": _bind_screw,
    "PutDown": _bind_place,
    "Alignment": _bind_alignment,
}


def supply_area() -> dict[str, Any]:
    """The ``supply`` area of the workcell description (``sim/workcell.json``): origin,
    row, next_row (unit, horizontal), row_length, spacing, clearance, min_distance (0 when
    not given) and the arm's ``robot_base`` (m, world)."""
    try:
        workcell = json.loads((data_dir("sim") / "workcell.json").read_text(encoding="utf-8"))
        area = dict(workcell["supply"])
        for key in ("origin", "row", "next_row"):
            area[key] = np.array(area[key], dtype=float)
            if area[key].shape != (3,):
                raise ValueError(f"supply.{key} is not a 3-vector")
        for key in ("row_length", "spacing", "clearance"):
            area[key] = float(area[key])
        area["min_distance"] = float(area.get("min_distance", 0.0))
        area["robot_base"] = np.array(workcell.get("robot", {}).get("base", (0.0, 0.0, 0.0)), dtype=float)
        if area["robot_base"].shape != (3,):
            raise ValueError("robot.base is not a 3-vector")
    except (OSError, KeyError, TypeError, ValueError) as exc:
        raise TransformError(f"the workcell description {data_dir('sim') / 'workcell.json'} has no usable "
                             f"supply area ({exc}): give supply.origin, row, next_row, row_length, spacing "
                             "and clearance") from None
    return area


def supply_layout(assembly: Any, area: dict[str, Any] | None = None) -> dict[int, np.ndarray]:
    """The supply pose (4x4 base frame, world) of every non-fixed component of
    ``assembly``, keyed by ``id`` of the component: its ``supply`` frame when given,
    else a slot of the supply area (:func:`supply_area`).

    Slots follow the order of the components in the model. A part keeps its
    assembled orientation (so its grasp stays valid) and is translated so that its
    bounding box (assembled orientation, world axes) rests with its lowest point on
    the supply plane (z of ``origin``), starts at the row's cursor along ``row`` and
    is centred on the row's middle line; boxes are ``spacing`` apart, a row holds at
    most ``row_length`` (a longer part gets a row of its own), the next row begins
    ``spacing`` beyond the deepest box of the row along ``next_row``. The first row
    starts at ``origin`` along ``row``; its near edge lies at ``origin`` along
    ``next_row``, or ``clearance`` beyond the assembled product's footprint if that is
    farther. A slot whose box centre would lie nearer than ``min_distance`` (horizontal)
    to the arm's base moves on along the row until it does not: nearer than that the arm
    cannot point the jaws down at the table (``sim/workcell.json`` gives what was measured)."""
    area = supply_area() if area is None else area
    origin, row, nxt = area["origin"], area["row"], area["next_row"]
    spacing, length = area["spacing"], area["row_length"]
    components = [real(c) for c in assembly.components]
    boxes = {id(c): world_points(c) for c in components}
    product = [b for b in boxes.values() if len(b)]
    near = float(origin @ nxt)
    if product:
        near = max(near, float(np.max(np.concatenate(product) @ nxt)) + area["clearance"])
    out: dict[int, np.ndarray] = {}
    cursor, depth, used = 0.0, 0.0, 0
    for c in components:
        if c.fixed:
            continue
        B = frames.world_matrix(c)
        if c.supply is not None:
            out[id(c)] = frames.to_matrix(c.supply)
            continue
        pts = boxes[id(c)]
        if len(pts) == 0:
            pts = B[:3, 3][None, :]
        along, across, up = pts @ row, pts @ nxt, pts[:, 2]
        width, deep = float(np.ptp(along)), float(np.ptp(across))
        centre = (pts.min(axis=0) + pts.max(axis=0)) / 2.0
        while True:
            if used and cursor + width > length + 1e-12:
                near += depth + spacing
                cursor, depth, used = 0.0, 0.0, 0
            start = float(origin @ row) + cursor
            target = start * row + (near + deep / 2.0) * nxt
            current = float(along.min()) * row + (float(across.min()) + deep / 2.0) * nxt
            shift = target - current
            skip = _skip_to_distance((centre + shift - area["robot_base"])[:2], row[:2], area["min_distance"])
            if skip <= 1e-9:
                break
            cursor += skip
            used += 1  # the gap left open counts as used: the part moves on or to the next row
        shift[2] = float(origin[2]) - float(up.min())
        out[id(c)] = _translate(B, shift)
        cursor += width + spacing
        depth = max(depth, deep)
        used += 1
    return out


def _skip_to_distance(offset: np.ndarray, row: np.ndarray, distance: float) -> float:
    """How far (m, >= 0) a point at ``offset`` (horizontal, from the arm's base) moves along
    ``row`` until it lies at least ``distance`` from the base; 0 when it does already."""
    if float(offset @ offset) >= distance * distance:
        return 0.0
    along = float(offset @ row) / float(row @ row)
    rest = float(offset @ offset) - along * along * float(row @ row)  # squared distance from the row's line
    return max(0.0, -along + float(np.sqrt(max(distance * distance - rest, 0.0) / float(row @ row))))


def supply_transform(task: Any, layout: dict[int, np.ndarray] | None = None) -> np.ndarray:
    """The rigid transform (world) from the grasped part's assembled pose to its supply
    pose: supply base times the inverse of the assembled base. The identity for a
    multi-part active half (the program built it where it is assembled, so it is
    picked there) and for a part without a supply pose (a fixed one)."""
    active = [real(c) for c in task.active]
    if len(active) != 1:
        return np.eye(4)
    program = task.eContainer()
    assembly = program.assembly if program is not None else None
    if layout is None:
        if assembly is None:
            return np.eye(4)
        layout = supply_layout(assembly)
    S = layout.get(id(active[0]))
    if S is None:
        return np.eye(4)
    return np.asarray(S @ np.linalg.inv(frames.world_matrix(active[0])))


def _parameters(library: Any, assembly: Any, derived: dict[str, tuple[float, str, str]]
                ) -> dict[str, tuple[float, str | None, str | None]]:
    values: dict[str, tuple[float, str | None, str | None]] = {
        p.name: (float(p.value), p.unit, p.description) for p in library.parameters}
    for name, (value, unit, desc) in derived.items():
        values[name] = (float(value), unit, desc)
    for p in (assembly.parameters if assembly is not None else []):
        old = values.get(p.name)
        values[p.name] = (float(p.value), p.unit or (old[1] if old else None),
                          p.description or (old[2] if old else None))
    return values


def bind_task(task: Any, library: Any, diagnostics: list[Diagnostic] | None = None,
              layout: dict[int, np.ndarray] | None = None) -> tuple[Binding, dict[str, Any]]:
    """The binding and parameters of one classified task (no model changes). The
    binders bind every frame at the assembled pose; the :data:`SUPPLY_FRAMES` are then
    mapped to where the part is picked up (:func:`supply_transform`, ``layout`` from
    :func:`supply_layout`, computed when None)."""
    program = task.eContainer()
    assembly = program.assembly if program is not None else None
    base = {n: v for n, (v, _, _) in _parameters(library, assembly, {}).items()}
    missing = [name for name in REQUIRED_PARAMETERS if name not in base]
    if missing:
        file, line, path = location(real(library))
        raise TransformError(f"the skill library defines no parameter {', '.join(missing)}, which binding the "
                             f"frames of {task.name} needs: add it to the library (or to the assembly)",
                             file, line, path)
    binding = BINDERS[task.type.name](task, base, diagnostics)
    T = supply_transform(task, layout)
    for name in SUPPLY_FRAMES:
        if name in binding.frames:
            binding.frames[name] = T @ binding.frames[name]
    return binding, _parameters(library, assembly, binding.derived)


def _frame(M: np.ndarray) -> Any:
    return frames.from_matrix(M)


def _subst(text: str | None, k: int | None) -> str | None:
    if text is None or k is None:
        return text
    return text.replace("{k}", str(k))


class _Binder:
    """Copies one task's templates into primitives."""

    def __init__(self, task: Any, library: Any, sensor_map: dict[int, Any],
                 diagnostics: list[Diagnostic] | None, layout: dict[int, np.ndarray] | None = None) -> None:
        self.mm = metamodel()
        self.task = task
        self.library = library
        self.sensor_map = sensor_map
        self.diagnostics = diagnostics
        self.binding, self.params = bind_task(task, library, diagnostics, layout)

    def sensor(self, s: Any) -> Any:
        return self.sensor_map[id(s)]

    def run(self, template: Any) -> None:
        mm, task = self.mm, self.task
        for name, M in self.binding.frames.items():
            task.frames.append(mm.task.NamedFrame(name=name, frame=_frame(M)))
        for name, (value, unit, desc) in self.params.items():
            task.parameters.append(mm.assembly.Parameter(name=name, value=value, unit=unit, description=desc))
        copies: dict[int, list[Any]] = {}
        for pt in template.primitives:
            ks: list[int | None] = [None]
            if pt.forEach == "against":
                ks = list(range(1, len(self.binding.against) + 1))
            elif pt.forEach:
                file, line, path = location(pt)
                raise TransformError(f"forEach '{pt.forEach}' of primitive '{pt.label}' is not known; "
                                     "leave it empty or write 'against'", file, line, path)
            copies[id(pt)] = []
            for k in ks:
                sp = self.copy(pt, k)
                task.primitives.append(sp)
                copies[id(pt)].append(sp)
        for pt in template.primitives:
            for sp in copies[id(pt)]:
                for succ in pt.successors:
                    targets = copies.get(id(succ))
                    if targets:
                        sp.successors.append(targets[0])
        self.check_names()

    def copy(self, pt: Any, k: int | None) -> Any:
        mm = self.mm
        sp = mm.task.SkillPrimitive(label=_subst(pt.label, k), description=_subst(pt.description, k), template=pt)
        sp.action = self.action(pt.action, pt, k)
        for s in pt.sensors:
            sp.sensors.append(self.sensor(s))

        def values(v: str) -> str:
            return _subst(v, k) or v

        sp.start = copy_condition(pt.start, self.sensor, values)
        sp.goal = copy_condition(pt.goal, self.sensor, values)
        if k is not None:
            for cond in (sp.start, sp.goal):
                for c in comparisons(cond):
                    c.property = _subst(c.property, k)
        sp.centreOfCompliance = pt.centreOfCompliance
        if pt.centreOfComplianceFrame is not None:
            sp.centreOfComplianceFrame = _frame(frames.to_matrix(pt.centreOfComplianceFrame))
        elif pt.centreOfCompliance is not None and pt.centreOfCompliance.name == "Tip" and self.binding.tip is not None:
            sp.centreOfComplianceFrame = _frame(self.binding.tip)
        if pt.complianceFrame is not None:
            cf = mm.task.ComplianceFrame(frameName=_subst(pt.complianceFrame.frameName, k))
            cf.freeAxes.extend(list(pt.complianceFrame.freeAxes))
            if cf.frameName and cf.frameName in self.binding.frames:
                cf.frame = _frame(self.binding.frames[cf.frameName])
            elif pt.complianceFrame.frame is not None:
                cf.frame = _frame(frames.to_matrix(pt.complianceFrame.frame))
            sp.complianceFrame = cf
            if sp.action.eClass.name == "HybridMove" and not len(sp.action.wrench) \
                    and cf.frameName in self.binding.wrenches:
                sp.action.wrench.extend([float(v) + 0.0 for v in self.binding.wrenches[cf.frameName]]
                                        + [0.0, 0.0, 0.0])
            elif sp.action.eClass.name == "HybridMove" and not len(sp.action.wrench) \
                    and any(a.name == "tz" for a in cf.freeAxes):
                R = frames.to_matrix(cf.frame)[:3, :3] if cf.frame is not None else \
                    self.tcp_rotation(sp.action.target)
                force = R.T @ (-_depart(self.task) * self.params.get("insertion_force", (0.0,))[0])
                sp.action.wrench.extend([float(v) + 0.0 for v in force] + [0.0, 0.0, 0.0])
        return sp

    def tcp_rotation(self, target: str) -> np.ndarray:
        M = self.binding.frames.get(target)
        return M[:3, :3] if M is not None else np.eye(3)

    def action(self, a: Any, pt: Any, k: int | None) -> Any:
        mm, task = self.mm, self.task
        kind = a.eClass.name
        if kind in ("Move", "HybridMove"):
            target = _subst(a.target, k) or ""
            out = getattr(mm.task, kind)(target=target, speed=a.speed)
            if kind == "HybridMove":
                out.wrench.extend([float(v) for v in a.wrench])
            if target in self.binding.frames:
                out.frame = _frame(self.binding.frames[target])
            elif target not in COMPUTED_FRAMES:
                file, line, path = location(pt)
                raise TransformError(f"primitive '{pt.label}' moves to '{target}', which {task.name} "
                                     f"({_type(task)}) does not bind; bound frames: "
                                     f"{', '.join(self.binding.frames)}", file, line, path)
            return out
        if kind == "OperateTool":
            return mm.task.OperateTool(state=a.state)
        if kind == "ChangeTool":
            tool = self.tool_of_kind(a.kind, pt)
            return mm.task.ChangeTool(kind=a.kind, tool=tool)
        if kind == "LocateObject":
            role = a.role or "active"
            objects = task.active if role == "active" else task.passive
            return mm.task.LocateObject(role=role, object=objects[0] if len(objects) else None)
        raise TransformError(f"unknown action {kind} in primitive '{pt.label}'")

    def tool_of_kind(self, kind: Any, pt: Any) -> Any:
        task = self.task
        if kind is None:
            return task.tool
        if task.tool is not None and task.tool.kind is kind:
            return task.tool
        assembly = task.eContainer().assembly
        tool = next((t for t in assembly.tools if t.kind is kind), None)
        if tool is None:
            file, line, path = location(real(task.active[0]))
            message = (f"{task.name} ({_type(task)}) needs a {kind.name} tool for '{pt.label}', but the assembly "
                       f"defines none: add a Tool of kind {kind.name} to the assembly's tools")
            if kind.name == "screw_driver":
                raise TransformError(message, file, line, path)
            self.warn(Diagnostic(file, line, "warning", message, path))
        return tool

    def warn(self, diag: Diagnostic) -> None:
        if self.diagnostics is not None:
            self.diagnostics.append(diag)
        else:
            warnings.warn(str(diag), TransformWarning, stacklevel=3)

    def check_names(self) -> None:
        """Warn about condition values that are no state, frame, parameter or number
        of the task: a typo in an edited library shows here, not on the robot."""
        known = set(self.binding.frames) | set(self.params) | STATE_LITERALS | set(TOOL_KINDS) | COMPUTED_FRAMES
        for sp in self.task.primitives:
            for cond in (sp.start, sp.goal):
                for c in comparisons(cond):
                    if c.value not in known and not _NUMBER.match(str(c.value)):
                        file, line, path = location(real(sp.template))
                        self.warn(Diagnostic(file, line, "warning",
                                             f"{self.task.name}: primitive '{sp.label}' compares with "
                                             f"'{c.value}', which is no state, frame or parameter of the task",
                                             path))


def _sensors_of(sp: Any) -> list[Any]:
    """The sensors a primitive names: its own list and those its conditions read."""
    found = list(sp.sensors)
    for cond in (sp.start, sp.goal):
        found += [c.sensor for c in comparisons(cond) if c.sensor is not None]
    return found


def _type(task: Any) -> str:
    return TYPE_NAMES.get(task.type.name, task.type.name)


def decompose(program: Any, library: Any = None, *, diagnostics: list[Diagnostic] | None = None) -> Any:
    """Bind every classified task of ``program`` (from :func:`classify`) to its library
    template, in place, and return the program.

    ``library`` is a loaded ``SkillLibrary`` (the shipped one when None).
    Unclassified tasks get no primitives from the library; a task whose primitives were
    written by hand (:func:`highlap_mde.transform.handwritten.is_handwritten`, carried
    over from the previous task model by :func:`~highlap_mde.transform.handwritten.carry_over`)
    keeps them, its frames and its parameters. Running it again re-binds the others from scratch.
    Warnings (a part wider than the jaws, an unknown name in a condition) go to
    ``diagnostics`` when given, else are issued as :class:`TransformWarning`.
    """
    with collector_paused():  # the primitives and conditions made are all kept
        return _decompose(program, library, diagnostics)


def _decompose(program: Any, library: Any, diagnostics: list[Diagnostic] | None) -> Any:
    mm = metamodel()
    if library is None:
        library = load_library()
    program.library = library
    # the sensors the hand-written primitives read stay (by name); the library's are bound anew
    kept = {s.name: s for t in program.tasks if is_handwritten(t) for sp in t.primitives for s in _sensors_of(sp)}
    program.sensors.clear()
    sensor_map: dict[int, Any] = {}
    for s in library.sensors:
        if s.name in kept:
            program.sensors.append(kept.pop(s.name))
            sensor_map[id(s)] = program.sensors[-1]
            continue
        copy = mm.task.Sensor(name=s.name, kind=s.kind, description=s.description)
        program.sensors.append(copy)
        sensor_map[id(s)] = copy
    program.sensors.extend(kept.values())
    layout = supply_layout(program.assembly) if program.assembly is not None else None
    for task in program.tasks:
        if is_handwritten(task):
            task.userPrimitives = True  # the user's: never overwritten
            continue
        task.frames.clear()
        task.parameters.clear()
        task.primitives.clear()
        if task.type is None or task.type.name == "Unclassified":
            continue
        template = template_for(library, task.type)
        if template is None:
            file, line, path = location(library)
            raise TransformError(f"the skill library has no template for {_type(task)} ({task.type.name}), "
                                 f"which {task.name} needs: add a TaskTemplate with taskType {task.type.name}",
                                 file, line, path)
        _Binder(task, library, sensor_map, diagnostics, layout).run(template)
    return program
