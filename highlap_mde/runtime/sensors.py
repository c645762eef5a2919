"""Sensor readings evaluated in a task's frames: the ``S_Ip``/``S_Ef``/... vocabulary.

:class:`Evaluation` reads one property of one sensor from a
:class:`~highlap_mde.runtime.robot.Readings` snapshot and decides comparisons
(it is the evaluator of :mod:`~highlap_mde.runtime.conditions`). A position
property ``S_Ip(<point>[.<measure>])`` is parsed once into a :class:`Position`
that both reading and comparing use. Positions are in the world frame (m),
heights and lateral distances in the task's hole frame (m), forces in N,
torques in N m, times in s. The vocabulary and its meaning:
``docs/skill-primitives.md``.
"""

from __future__ import annotations

import functools
import math
import re
from dataclasses import dataclass
from typing import Any

from highlap_mde.runtime.conditions import Comparison, FrameRef, ParamRef, SensorRef
from highlap_mde.runtime.geometry import TaskGeometry
from highlap_mde.runtime.pose import Frame, Vec, norm
from highlap_mde.runtime.program import TaskSpec
from highlap_mde.runtime.robot import Readings, Robot
from highlap_mde.runtime.vocabulary import COMPUTED_FRAMES, POSITION_MEASURES, POSITION_POINTS, STATE_LITERALS

__all__ = ["ConditionError", "Evaluation", "Position", "parse_position", "parse_sensor", "read_sensor"]

_READING = re.compile(r"\s*S_(\w+)\(([\w.]+)\)\s*")
_VOCABULARY = "is not in the vocabulary (docs/skill-primitives.md)"


class ConditionError(ValueError):
    """A condition names a property or value the vocabulary does not have."""


@dataclass(frozen=True)
class Position:
    """A property of the internal position sensor, ``S_Ip(<point>[.<measure>])``.

    ``point`` is ``gripper``/``TCP`` (the TCP) or ``peg_tip`` (the tip of the held
    part); ``measure`` is ``""`` (the pose), ``"z"`` (height along the hole axis)
    or ``"xy"`` (distance from the hole axis).
    """

    point: str
    measure: str

    @property
    def at_tip(self) -> bool:
        return self.point == "peg_tip"


@functools.lru_cache(maxsize=256)
def parse_position(prop: str) -> Position:
    """The :class:`Position` a property of ``S_Ip`` names (``peg_tip.z``)."""
    point, _, measure = prop.partition(".")
    if point not in POSITION_POINTS:
        raise ConditionError(f"S_Ip({prop}) {_VOCABULARY}")
    if measure not in POSITION_MEASURES:
        raise ConditionError(f"S_Ip({prop}): unknown measure {measure!r}; use .z or .xy")
    return Position(point, measure)


def parse_sensor(text: str) -> SensorRef:
    """A sensor property written as Table II writes it: ``"S_Ef(gripper)"``."""
    m = _READING.fullmatch(text)
    if m is None:
        raise ConditionError(f"{text!r}: write a sensor reading as S_<kind>(<property>)")
    return SensorRef(m[1], m[2])


class Evaluation:
    """Evaluates comparisons on one set of readings (the ``Evaluator`` of conditions).

    ``started`` is the time (s) the primitive started, for the timer ``S_St``.
    ``previous`` are the readings of the control step before, when there was one in the
    primitive: a force/torque property (``S_Ef``) then reads the mean of the two (a contact
    persists, a one-step transient of the wrist sensor is halved, docs/skill-primitives.md),
    and its comparison holds when it holds on that mean and on the reading now.
    """

    def __init__(self, geometry: TaskGeometry, readings: Readings, started: float,
                 previous: Readings | None = None) -> None:
        self.g = geometry
        self.r = readings
        self.started = started
        self.previous = previous

    # ---------------------------------------------------------------- values
    def _number(self, value: Any) -> float:
        if isinstance(value, ParamRef):
            return self.g.param(value.name)
        if isinstance(value, int | float):
            return float(value)
        if isinstance(value, str):
            if value in self.g.parameters:
                return self.g.param(value)
            try:
                return float(value)
            except ValueError:
                raise ConditionError(f"{value!r} is neither a parameter nor a number") from None
        raise ConditionError(f"{value!r} is not a number")

    def _frame_name(self, value: Any) -> str | None:
        """The name of the task frame ``value`` names (bound or computed), else None."""
        name = value.name if isinstance(value, FrameRef) else value
        if isinstance(name, str) and (name in self.g.task.frames or name in COMPUTED_FRAMES):
            return name
        return None

    def tip(self) -> Vec:
        """The tip of the held part (world, m)."""
        if self.r.part_tip is not None:
            return self.r.part_tip
        return (self.r.tcp @ self.g.tip).position

    def point(self, where: Position) -> Vec:
        """The point ``where`` names (world, m)."""
        return self.tip() if where.at_tip else self.r.tcp.position

    def force(self) -> float:
        """The magnitude of the contact force (N)."""
        return norm(self.r.force)

    def destroy(self) -> bool:
        if self.r.destroy is not None:
            return self.r.destroy
        return self.force() > self.g.param("force_limit")

    def elapsed(self) -> float:
        """Time since the primitive started (s)."""
        return self.r.time - self.started

    def timed_out(self) -> bool:
        return self.elapsed() >= self.g.param("timeout") - 1e-9

    # ---------------------------------------------------------------- reading
    def read(self, sensor: SensorRef | str) -> Any:
        """The value of one observable property, addressed as Table II writes it:
        ``read("S_Ef(gripper)")`` (N), ``read("S_Ep(peg)")`` (``interrupt``/``no_peg``),
        ``read("S_Ip(gripper)")`` (the TCP frame), ``read("S_Ip(peg_tip.z)")`` (m)."""
        if isinstance(sensor, str):
            sensor = parse_sensor(sensor)
        kind, prop = sensor.kind, sensor.property
        if kind == "Ip":
            where = parse_position(prop)
            point = self.point(where)
            if where.measure == "z":
                return self.g.height(point)
            if where.measure == "xy":
                return self.g.offset_of(point, where.at_tip)
            return point if where.at_tip else self.r.tcp
        if kind == "Ep" and prop == "object":
            return self.r.part_pose
        return self._state(kind, prop)

    # ---------------------------------------------------------------- compare
    def compare(self, term: Comparison) -> bool:
        if term.sensor.kind == "Ef" and self.previous is not None:
            # the mean of the two steps, and the reading now as the successors' start conditions read it
            return self._compare(term) and Evaluation(self.g, self.r, self.started)._compare(term)
        return self._compare(term)

    def _compare(self, term: Comparison) -> bool:
        kind, prop, op = term.sensor.kind, term.sensor.property, term.op
        if kind == "Ip":
            return self._position(term, parse_position(prop))
        if kind == "Ep" and prop == "object":
            return self._object(term)
        state = self._state(kind, prop)
        if kind == "Ig" and prop == "tool":
            held = state == str(term.value)
            return held if op == "eq" else not held
        if isinstance(state, str):
            value = str(term.value)
            if value not in STATE_LITERALS:
                raise ConditionError(f"{term.text()}: {value!r} is not a state of S_{kind}({prop})")
            if op == "eq":
                return state == value
            if op == "ne":
                return state != value
            raise ConditionError(f"{term.text()}: a state compares only with = or ≠")
        return _order(state, op, self._number(term.value))

    def _object(self, term: Comparison) -> bool:
        """``S_Ep(object) = <frame>``: the located part, mapped through the grasp."""
        name = term.value.name if isinstance(term.value, FrameRef) else str(term.value)
        if name not in self.g.task.frames:
            raise ConditionError(f"{term.text()}: {name!r} is not a frame of the task")
        if term.op not in ("eq", "ne"):
            raise ConditionError(f"{term.text()}: a pose compares only with = or ≠")
        pose = self.r.part_pose
        held = pose is not None and self._at(pose, self.g.frame(name))
        return held if term.op == "eq" else not held

    def _at(self, pose: Frame, target: Frame) -> bool:
        """Whether ``pose`` is ``target`` within the pose and angle tolerances."""
        return (pose.distance(target) <= self.g.param("pose_tolerance")
                and pose.angle(target) <= self.g.param("angle_tolerance"))

    def _state(self, kind: str, prop: str) -> str | float:
        r = self.r
        if kind == "Ig" and prop == "tool":
            return self.g.task.tool_kinds.get(r.tool, r.tool)
        if kind == "Ig":
            return "on" if r.gripper_closed else "off"
        if kind == "Ef":
            value = self._wrench(prop, r)
            if value is not None and self.previous is not None:
                before = self._wrench(prop, self.previous)
                if before is not None:
                    return 0.5 * (value + before)
            if value is not None:
                return value
        if kind == "Ep" and prop == "peg":
            return "interrupt" if r.part_between_jaws else "no_peg"
        if kind == "St" and prop == "move":
            return "TimeOut" if self.timed_out() else "TimeOk"
        if kind == "St" and prop == "elapsed":
            return self.elapsed()
        if kind == "Sa" and prop == "emergency":
            return "On" if r.emergency else "Off"
        if kind == "Sf" and prop == "destroy":
            return "On" if self.destroy() else "Off"
        raise ConditionError(f"S_{kind}({prop}) {_VOCABULARY}")

    def _wrench(self, prop: str, r: Readings) -> float | None:
        """The force/torque property ``prop`` of ``S_Ef`` in the readings ``r`` (None when the
        vocabulary has no such property)."""
        if prop == "torque":
            return norm(r.torque)
        if prop in ("gripper", "TCP"):
            return norm(r.force)
        if prop in self.g.task.frames:
            # the force along that frame's z axis (a face's outward normal), positive
            # when the part presses on the face
            n = self.g.task.frames[prop].rotate((0.0, 0.0, 1.0))
            return sum(f * c for f, c in zip(r.force, n, strict=True))
        return None

    def _position(self, term: Comparison, where: Position) -> bool:
        op, value = term.op, term.value
        point = self.point(where)
        frame_name = self._frame_name(value)
        if not where.measure and op in ("eq", "ne"):
            name = value.name if isinstance(value, FrameRef) else value
            tol = self.g.param("pose_tolerance")
            if where.at_tip and name == "in_hole":
                held = abs(self.g.height(point) - self.g.assembled_height) <= tol
            elif frame_name is not None:
                target = self.g.frame(frame_name)
                if where.at_tip:
                    held = math.dist(point, (target @ self.g.tip).position) <= tol
                else:
                    held = self._at(self.r.tcp, target)
            else:
                raise ConditionError(f"S_Ip({term.sensor.property}) = {name}: {name!r} is not a frame of the task")
            return held if op == "eq" else not held
        name = value.name if isinstance(value, FrameRef) else value
        lateral = where.measure == "xy" or (not where.measure and isinstance(name, str) and name.endswith("xy"))
        mine = self.g.offset_of(point, where.at_tip) if lateral else self.g.height(point)
        if frame_name is None:
            return _order(mine, op, self._number(value))
        # against a frame's height: within the pose tolerance, like = on poses
        origin = self.g.frame(frame_name).position
        threshold = self.g.offset_of(origin, where.at_tip) if lateral else self.g.height(origin)
        tol = self.g.param("pose_tolerance")
        if op in ("ge", "gt"):
            return mine >= threshold - tol
        if op in ("le", "lt"):
            return mine <= threshold + tol
        return _order(mine, op, threshold)


def read_sensor(robot: Robot, task: TaskSpec, sensor: SensorRef | str) -> Any:
    """The robot's current reading of ``sensor`` in the frames of ``task``
    (``read_sensor(robot, TASK, "S_Ef(gripper)")``)."""
    readings = robot.read()
    return Evaluation(TaskGeometry(task), readings, readings.time).read(sensor)


def _order(a: float, op: str, b: float) -> bool:
    if op == "eq":
        return math.isclose(a, b, abs_tol=1e-9)
    if op == "ne":
        return not math.isclose(a, b, abs_tol=1e-9)
    if op == "lt":
        return a < b
    if op == "le":
        return a <= b
    if op == "gt":
        return a > b
    return a >= b
