"""A kinematic test robot: exact poses, forces from a simple contact model.

It implements :class:`~highlap_mde.runtime.robot.Robot` without physics so that
generated controllers can be unit-tested. Units: metres, seconds, newtons.

Motion: a Move advances a set-point toward its target by ``speed * dt`` per
control step (orientation interpolated in proportion) and lands exactly on the
target. A HybridMove holds the current position along the free translational
axes of its compliance frame (and the current orientation when a rotational
axis is free), or pushes along a free axis with the commanded wrench force.

Contact model, built by :meth:`begin_task` from the task's frames (the hole
frame of ``docs/skill-primitives.md``: entry point on the axis, heights along
the depart direction):

* the held part's tip cannot pass the *entry plane* (height 0, a disc of
  ``plane_radius`` around the axis) from above unless it is within
  ``capture_radius`` of the true hole axis (the model's axis moved laterally by
  ``hole_offset``, to exercise the search);
* inside the hole a position-controlled Move stops at the *rim* (the tilted part
  jams, ``rim_depth`` below the entry, not deeper than the floor); a compliant
  HybridMove passes it;
* the *floor* lies at the assembled depth of the tip (the tip height of
  ``assembly``);
* a task without a ``hole`` frame has a planar surface per guarded target: for a
  frame ``<name>_guard`` beside ``<name>`` (``place_guard``, ``against_1_guard``) a
  plane through the tip point of ``<name>`` that faces away from the guard and
  blocks the tip coming from that side (within twice ``plane_radius``);
* a screw driver holds the screw while it sits on the bit, and its spindle, when
  running with the screw in the hole, raises the torque by ``screw_rate``;
* a blocked set-point presses with ``stiffness`` times its depth behind the
  surface, along the axis; the actual pose is the set-point projected out.

A position-controlled Move settles on its target: a step that would end within
``pose_tolerance`` of it lands on it, so the next primitive starts at the target
(after a long transfer from the supply, no lateral residue over the hole).

The part starts at the TCP pose ``grasp`` (where it is supplied); it is *between the jaws* while the
TCP is within ``pose_tolerance`` of the pose that holds it; closing the jaws
there holds it (the jaws centre it at the TCP); opening releases it where it is.
"""

from __future__ import annotations

from highlap_mde.runtime.geometry import TaskGeometry
from highlap_mde.runtime.pose import Frame, Vec, add, dot, norm, scale, sub
from highlap_mde.runtime.program import TaskSpec
from highlap_mde.runtime.robot import Readings

__all__ = ["KinematicRobot"]


class KinematicRobot:
    """The kinematic :class:`~highlap_mde.runtime.robot.Robot` of the tests."""

    def __init__(self, dt: float = 0.01, stiffness: float = 2.0e4, capture_radius: float | None = None,
                 hole_offset: Vec = (0.0, 0.0, 0.0), rim_depth: float = 0.002, plane_radius: float = 0.05,
                 tool_time: float = 0.1, screw_rate: float = 2.0, start: Frame | None = None) -> None:
        self._dt = dt
        self.stiffness = stiffness
        self.capture_radius = capture_radius
        self.hole_offset = hole_offset
        self.rim_depth = rim_depth
        self.plane_radius = plane_radius
        self.tool_time = tool_time
        self.screw_rate = screw_rate  # N m per s while a screw driver runs against a seated part
        self.time = 0.0
        self.tcp = start or Frame()
        self.setpoint = self.tcp
        self.gripper_closed = False
        self.emergency = False
        self.tool = ""
        self.force: Vec = (0.0, 0.0, 0.0)
        self.torque = 0.0
        self.geometry: TaskGeometry | None = None
        self.part: Frame | None = None  # the TCP pose that holds the part (world)
        self.held = False
        self.in_hole = False
        self.past_rim = False
        self._started = start is not None
        self._command = "idle"
        self._target = self.tcp
        self._speed = 0.0
        self._push: Vec = (0.0, 0.0, 0.0)
        self._tool_left = 0.0
        self._tool_target = False
        self._screwing = False
        self.commands: list[str] = []
        self._located = False
        self.tool_kinds: dict[str, str] = {}
        self.has_hole = False
        self.surfaces: list[tuple[Vec, Vec]] = []

    # ------------------------------------------------------------ protocol
    @property
    def dt(self) -> float:
        return self._dt

    def begin_task(self, task: TaskSpec) -> None:
        g = TaskGeometry(task)
        self.geometry = g
        if not self._started and "init" in task.frames:
            self.tcp = self.setpoint = task.frames["init"]
            self._started = True
        self.part = task.frames.get("grasp")
        self.tool_kinds = dict(task.tool_kinds)
        self.has_hole = "hole" in task.frames
        # guarded targets: a surface through the tip point of <name>, facing away from <name>_guard
        self.surfaces = []
        for name, guard in sorted(task.frames.items()):
            base = task.frames.get(name[:-len("_guard")]) if name.endswith("_guard") else None
            if base is not None and base.distance(guard) > 0.0:
                normal = scale(sub(base.position, guard.position), 1.0 / base.distance(guard))
                self.surfaces.append(((base @ g.tip).position, normal))
        self.held = False
        self.in_hole = False
        self.past_rim = False
        self.force = (0.0, 0.0, 0.0)
        self.torque = 0.0
        if not self.tool and task.tool:
            self.tool = task.tool

    def read(self) -> Readings:
        tip = None
        if self.part is not None and self.geometry is not None:
            tip = (self.part @ self.geometry.tip).position
        return Readings(time=self.time, tcp=self.tcp, gripper_closed=self.gripper_closed, force=self.force,
                        torque=(0.0, 0.0, self.torque), part_between_jaws=self._between_jaws(),
                        part_tip=tip, part_pose=self.part if self._located or self.held else None, emergency=self.emergency, tool=self.tool)

    def move(self, target: Frame, speed: float) -> None:
        self.commands.append("Move")
        self.setpoint = self.tcp
        self._command, self._target, self._speed, self._push = "move", target, speed, (0.0, 0.0, 0.0)

    def hybrid_move(self, target: Frame, speed: float, centre_of_compliance: Frame,
                    compliance_frame: Frame, free_axes: tuple[str, ...], wrench: tuple[float, ...]) -> None:
        self.commands.append("HybridMove")
        self.setpoint = self.tcp
        # position-controlled axes go to the target; free translational axes keep
        # the current position, or push with the wrench force along them
        delta = sub(target.position, self.tcp.position)
        inv = compliance_frame.inverse()
        local = list(inv.rotate(delta))
        push = [0.0, 0.0, 0.0]
        for i, axis in enumerate(("tx", "ty", "tz")):
            if axis in free_axes:
                local[i] = 0.0
                if len(wrench) > i and wrench[i] != 0.0:
                    push[i] = wrench[i]
        goal = self.tcp.position
        goal = add(goal, compliance_frame.rotate((local[0], local[1], local[2])))
        rotate_free = any(a in free_axes for a in ("rx", "ry", "rz"))
        orient = self.tcp if rotate_free else target
        effective = orient.with_position(goal)
        self._command, self._target, self._speed = "hybrid", effective, speed
        self._push = compliance_frame.rotate((push[0], push[1], push[2]))

    def operate_tool(self, on: bool) -> None:
        self.commands.append(f"OperateTool({'on' if on else 'off'})")
        self._command = "idle"
        self._tool_target = on
        self._tool_left = self.tool_time
        if not on:
            if not self._screw_driver():
                self.held = False
            self._screwing = False

    def _screw_driver(self) -> bool:
        return self.tool_kinds.get(self.tool, self.tool).startswith("screw")

    def change_tool(self, tool: str) -> None:
        self.commands.append(f"ChangeTool({tool})")
        self._command = "idle"
        self.tool = tool

    def locate_object(self, name: str) -> Frame | None:
        self.commands.append(f"LocateObject({name})")
        self._command = "idle"
        self._located = self.part is not None
        return self.part

    def step(self) -> None:
        self.time = round(self.time + self._dt, 9)
        if self._tool_left > 0.0:
            self._tool_left -= self._dt
            if self._tool_left <= 1e-12:
                self._tool_left = 0.0
                self.gripper_closed = self._tool_target
                if self._tool_target:
                    if self._screw_driver():
                        self._screwing = True
                    elif self._between_jaws():
                        self.held = True
                        self.part = self.tcp
                elif self._screw_driver():
                    self.torque = 0.0
                    if self.in_hole:
                        self.held = False  # the seated screw stays; the bit leaves it
        if self._screw_driver() and not self.held and not self.gripper_closed and self._between_jaws() \
                and not self.in_hole:
            self.held = True  # the screw sits on the bit
            self.part = self.tcp
        if self._screwing and self.in_hole:
            self.torque += self.screw_rate * self._dt
        if self._command in ("move", "hybrid"):
            self._advance(compliant=self._command == "hybrid")

    # ------------------------------------------------------------ test hooks
    def press_emergency(self) -> None:
        """Press the emergency stop (Sa = On)."""
        self.emergency = True

    def release_emergency(self) -> None:
        self.emergency = False

    # ------------------------------------------------------------ model
    def _between_jaws(self) -> bool:
        if self.part is None:
            return False
        if self.held:
            return True
        tol = self.geometry.param("pose_tolerance") if self.geometry is not None else 1e-3
        return self.tcp.distance(self.part) <= tol + 1e-9

    def _advance(self, compliant: bool) -> None:
        step = max(self._speed, 1e-9) * self._dt
        push = self._push
        if norm(push) > 0.0 and -dot(self.force, push) / norm(push) < norm(push) - 1e-9:
            # force control along the free axes: push on until the contact force along the
            # push reaches it (a surface met along one axis leaves the others pushing on)
            self._target = self._target.translated(scale(push, step / norm(push)))
        target = self._target
        sp = self.setpoint
        remaining = sp.distance(target)
        # a position-controlled move settles on its target: a step that would end within
        # the pose tolerance of it lands on it (so a goal "at the target" sees the target
        # itself, not a pose up to a tolerance short of it along the path)
        settle = 0.0 if compliant or self.geometry is None else self.geometry.param("pose_tolerance")
        if remaining <= step + settle:
            sp = target
        else:
            sp = sp.interpolate(target, step / remaining)
        self.setpoint = sp
        self.tcp, self.force = self._contact(sp, compliant, push)
        if self.held:
            self.part = self.tcp

    def _contact(self, sp: Frame, compliant: bool, push: Vec) -> tuple[Frame, Vec]:
        g = self.geometry
        if g is None or not self.held:
            return sp, (0.0, 0.0, 0.0)
        tip_now = (self.tcp @ g.tip).position
        tip_cmd = (sp @ g.tip).position
        h_now, h_cmd = g.height(tip_now), g.height(tip_cmd)
        true_lateral = g.lateral(sub(tip_cmd, self.hole_offset))
        capture = self.capture_radius if self.capture_radius is not None else 0.75 * g.param("search_step")
        floor = g.assembled_height
        limit: float | None = None
        if not self.has_hole:
            return self._surfaces(sp, tip_now, tip_cmd, push)
        if self.in_hole:
            if h_cmd >= 0.0:
                self.in_hole = self.past_rim = False
            else:
                if compliant and h_cmd < -self.rim_depth:
                    self.past_rim = True
                limit = floor if self.past_rim else max(floor, -self.rim_depth)
        elif h_now >= -1e-9 and h_cmd < 0.0 and true_lateral <= self.plane_radius:
            if true_lateral <= capture:
                self.in_hole = True
                limit = floor if compliant else max(floor, -self.rim_depth)
            else:
                limit = 0.0
        if limit is None or h_cmd >= limit:
            return sp, (0.0, 0.0, 0.0)
        depth = limit - h_cmd
        if norm(push) > 0.0:
            depth = min(depth, norm(push) / self.stiffness)
        actual = sp.translated(scale(g.axis, limit - h_cmd))
        return actual, scale(g.axis, self.stiffness * depth)

    def _surfaces(self, sp: Frame, tip_now: Vec, tip_cmd: Vec, push: Vec) -> tuple[Frame, Vec]:
        """The planar surfaces of guarded targets: each blocks the tip coming from its free side."""
        actual = sp
        force: Vec = (0.0, 0.0, 0.0)
        for point, normal in self.surfaces:
            before = dot(sub(tip_now, point), normal)
            after = dot(sub(tip_cmd, point), normal)
            lateral = norm(sub(sub(tip_cmd, point), scale(normal, after)))
            # twice plane_radius: an Alignment slides the part on its support by approach_offset
            if before >= -1e-9 and after < 0.0 and lateral <= 2.0 * self.plane_radius:
                depth = -after
                actual = actual.translated(scale(normal, depth))
                tip_cmd = add(tip_cmd, scale(normal, depth))
                if norm(push) > 0.0:
                    depth = min(depth, norm(push) / self.stiffness)
                force = add(force, scale(normal, self.stiffness * depth))
        return actual, force
