"""The geometry a task's conditions are measured in: the tip of the held part,
the hole frame (entry point and axis), heights and lateral distances, and the
square-spiral search pattern (``docs/skill-primitives.md``, Additions).

All positions are in the world frame of the workcell (m).
"""

from __future__ import annotations

import math
from collections.abc import Iterator

from highlap_mde.runtime.pose import Frame, Vec, add, cross, dot, norm, scale, sub, unit
from highlap_mde.runtime.program import Move, TaskSpec
from highlap_mde.runtime.vocabulary import COMPUTED_FRAMES

__all__ = ["TaskGeometry", "DEFAULTS", "SEARCH_FRAMES", "GRASP_FRAMES", "spiral"]

#: parameter defaults when a task does not bind them (units as documented)
DEFAULTS: dict[str, float] = {
    "pose_tolerance": 1e-3,
    "angle_tolerance": 1e-2,
    "timeout": 30.0,
    "speed": 0.1,
    "force_limit": 100.0,
    "epsilon": 2.0,
    "search_step": 1e-3,
    "searcharea_xy": 5e-3,
    "hole_topz": 0.0,
}

#: the frames shifted by the current offset while a search runs (the guarded approach's
#: target ``assembly_guard`` among them: unshifted, every approach of the search converged on
#: the unshifted hole, its contact within about a fifth of the offset from there)
SEARCH_FRAMES = ("approach_hole_tilt", "hole", "assembly", "assembly_guard", "depart_hole_tilt")
#: the frames that follow the part where LocateObject found it before the grasp
GRASP_FRAMES = ("approach_grasp", "grasp", "depart_grasp")


def spiral() -> Iterator[tuple[int, int]]:
    """The square spiral (1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), ..."""
    x = y = 0
    dx, dy = 1, 0
    length = 1
    while True:
        for _ in range(2):
            for _ in range(length):
                x, y = x + dx, y + dy
                yield x, y
            dx, dy = -dy, dx
        length += 1


class TaskGeometry:
    """Frames, parameters and measures of one task."""

    def __init__(self, task: TaskSpec) -> None:
        self.task = task
        self.parameters = {**DEFAULTS, **task.parameters}
        self.tip = task.tip
        self.axis = unit(task.depart_direction) if norm(task.depart_direction) > 0 else (0.0, 0.0, 1.0)
        helper = min(((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)), key=lambda e: abs(dot(e, self.axis)))
        self.u = unit(sub(helper, scale(self.axis, dot(helper, self.axis))))
        self.v = cross(self.axis, self.u)
        self.reference = self._reference_frame()
        self.entry: Vec = (self.reference @ self.tip).position if self.reference is not None else (0.0, 0.0, 0.0)
        # the height of the tip when the part is assembled (<= 0 in a hole)
        final = task.frames.get("assembly") or task.frames.get("place")
        self.assembled_height = self.height((final @ self.tip).position) if final is not None else 0.0
        self.offset: Vec = (0.0, 0.0, 0.0)
        self.searching = False
        self._spiral = spiral()
        # world transform from where the task expects the part to where it was located
        self.located: Frame | None = None

    def _reference_frame(self) -> Frame | None:
        for name in ("hole", "assembly", "place"):
            if name in self.task.frames:
                return self.task.frames[name]
        moves = [p.action for p in self.task.primitives if isinstance(p.action, Move) and p.action.frame is not None]
        return moves[-1].frame if moves else None

    def param(self, name: str) -> float:
        try:
            return float(self.parameters[name])
        except KeyError:
            raise KeyError(f"task {self.task.name} binds no parameter {name!r}") from None

    def height(self, p: Vec) -> float:
        """Height of ``p`` above the hole entry along the axis (m)."""
        return dot(sub(p, self.entry), self.axis)

    def lateral(self, p: Vec) -> float:
        """Distance of ``p`` from the hole axis (m)."""
        d = sub(p, self.entry)
        return norm(sub(d, scale(self.axis, dot(d, self.axis))))

    def offset_of(self, p: Vec, at_tip: bool) -> float:
        """The lateral measure ``.xy`` of a point (m): for the tip, its distance from the
        hole axis; for the TCP, its distance from the axis-parallel line through the
        search's start (the unshifted ``approach_hole_tilt``, else the hole axis), so that
        a tilted TCP, which lies off the hole axis by the tilt, measures the search
        offset alone (``S_Ip(TCP.xy) ≥ searcharea_xy``)."""
        start = self.task.frames.get("approach_hole_tilt")
        if at_tip or start is None:
            return self.lateral(p)
        d = sub(p, start.position)
        return norm(sub(d, scale(self.axis, dot(d, self.axis))))

    def frame(self, name: str) -> Frame:
        """The frame ``name`` as it holds now (shifted while a search runs)."""
        if name in COMPUTED_FRAMES:
            name = "approach_hole_tilt"
        try:
            f = self.task.frames[name]
        except KeyError:
            raise KeyError(f"task {self.task.name} binds no frame {name!r}") from None
        if self.searching and name in SEARCH_FRAMES:
            return f.translated(self.offset)
        if self.located is not None and name in GRASP_FRAMES:
            return self.located @ f
        return f

    def locate(self, pose: Frame) -> None:
        """The part to be grasped was located: ``pose`` is the TCP pose that holds it
        where it lies (``Robot.locate_object``). From now on the grasp frames are
        mapped by ``T = pose · grasp⁻¹`` (world), the motion from the pose the task
        expected to the located one, so the grasp follows the part."""
        grasp = self.task.frames.get("grasp")
        if grasp is not None:
            self.located = pose @ grasp.inverse()

    def move_target(self, name: str, value: Frame | None) -> Frame | None:
        """Where a Move to the frame ``name`` (numeric ``value``, None when computed)
        goes now: a computed frame takes the search's next offset (None when the
        search is exhausted); a search frame is shifted while a search runs."""
        if name in COMPUTED_FRAMES:
            return self.frame(name) if self.next_search_offset() else None
        if value is None or (self.located is not None and name in GRASP_FRAMES):
            return self.frame(name)
        return value.translated(self.offset) if self.searching and name in SEARCH_FRAMES else value

    def next_search_offset(self) -> bool:
        """Advance the search to the next spiral point within ``searcharea_xy``;
        False when the pattern is exhausted."""
        step = self.param("search_step")
        area = self.param("searcharea_xy")
        if step <= 0.0:
            return False
        for i, j in self._spiral:
            if max(abs(i), abs(j)) * step > area + 1e-12:
                return False
            if math.hypot(i, j) * step <= area + 1e-12:
                self.offset = add(scale(self.u, i * step), scale(self.v, j * step))
                self.searching = True
                return True
        return False  # pragma: no cover - the spiral is infinite
