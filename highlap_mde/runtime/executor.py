"""The skill-primitive executor and the task/program runners (paper §IV-C, §IV-D).

:func:`execute_primitive` checks the start condition, commands the action, steps
the robot until a goal term fires, and bounds every primitive by the timer,
emergency and destroy sensors. :func:`run_task` follows successors;
:func:`run_program` runs tasks in plan order. Semantics: ``docs/skill-primitives.md``.
"""

from __future__ import annotations

import math
import re
from dataclasses import asdict, dataclass, field
from typing import Any

from highlap_mde.runtime.conditions import (
    STATE_LITERALS,
    Comparison,
    Condition,
    FrameRef,
    ParamRef,
    SensorRef,
)
from highlap_mde.runtime.geometry import SEARCH_FRAMES, TaskGeometry
from highlap_mde.runtime.pose import IDENTITY, norm
from highlap_mde.runtime.program import (
    COMPUTED_FRAMES,
    ChangeTool,
    HybridMove,
    LocateObject,
    Move,
    OperateTool,
    Primitive,
    TaskSpec,
)
from highlap_mde.runtime.robot import Readings, Robot

__all__ = [
    "PrimitiveOutcome",
    "TaskReport",
    "ProgramReport",
    "ConditionError",
    "Evaluation",
    "execute_primitive",
    "run_task",
    "run_program",
    "read_sensor",
    "MAX_PRIMITIVE_RUNS",
]

MAX_PRIMITIVE_RUNS = 1000
_STATUS_OF_FAILURE = {"St": "timeout", "Sa": "emergency", "Sf": "destroy", "Ep": "failure"}


class ConditionError(ValueError):
    """A condition names a property or value the vocabulary does not have."""


@dataclass
class PrimitiveOutcome:
    """What one run of a primitive did. ``sim_time`` in s, ``peak_force`` in N."""

    label: str
    action: str
    target: str
    status: str
    steps: int = 0
    sim_time: float = 0.0
    fired: str = ""
    peak_force: float = 0.0
    message: str = ""

    @property
    def ok(self) -> bool:
        return self.status == "ok"


@dataclass
class TaskReport:
    """The outcomes of one task, in the order they ran."""

    task: str
    status: str = "ok"
    message: str = ""
    outcomes: list[PrimitiveOutcome] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def labels(self) -> list[str]:
        return [o.label for o in self.outcomes]

    def as_dict(self) -> dict[str, Any]:
        return {"task": self.task, "ok": self.ok, "status": self.status, "message": self.message,
                "primitives": [asdict(o) for o in self.outcomes]}


@dataclass
class ProgramReport:
    """The reports of a program's tasks; tasks after a failed one do not run."""

    program: str
    tasks: list[TaskReport] = field(default_factory=list)
    not_run: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.not_run and all(t.ok for t in self.tasks)

    def as_dict(self) -> dict[str, Any]:
        return {"program": self.program, "ok": self.ok, "tasks": [t.as_dict() for t in self.tasks],
                "not_run": list(self.not_run)}


class Evaluation:
    """Evaluates comparisons on one set of readings (the ``Evaluator`` of conditions)."""

    def __init__(self, geometry: TaskGeometry, readings: Readings, started: float) -> None:
        self.g = geometry
        self.r = readings
        self.started = started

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

    def _measure(self, value: Any, lateral: bool) -> float:
        """A threshold for a height/lateral comparison: a frame's origin or a number."""
        name = value.name if isinstance(value, FrameRef) else value
        if isinstance(name, str) and (name in self.g.task.frames or name in COMPUTED_FRAMES):
            p = self.g.frame(name).position
            return self.g.lateral(p) if lateral else self.g.height(p)
        return self._number(value)

    def tip(self) -> tuple[float, float, float]:
        if self.r.part_tip is not None:
            return self.r.part_tip
        return (self.r.tcp @ self.g.tip).position

    def force(self) -> float:
        return norm(self.r.force)

    def destroy(self) -> bool:
        if self.r.destroy is not None:
            return self.r.destroy
        return self.force() > self.g.param("force_limit")

    def elapsed(self) -> float:
        return self.r.time - self.started

    def timed_out(self) -> bool:
        return self.elapsed() >= self.g.param("timeout") - 1e-9

    # ---------------------------------------------------------------- reading
    def read(self, sensor: SensorRef | str) -> Any:
        """The value of one observable property, addressed as Table II writes it:
        ``read("S_Ef(gripper)")`` (N), ``read("S_Ep(peg)")`` (``interrupt``/``no_peg``),
        ``read("S_Ip(gripper)")`` (the TCP frame), ``read("S_Ip(peg_tip.z)")`` (m)."""
        if isinstance(sensor, str):
            m = re.fullmatch(r"\s*S_(\w+)\(([\w.]+)\)\s*", sensor)
            if m is None:
                raise ConditionError(f"{sensor!r}: write a sensor reading as S_<kind>(<property>)")
            sensor = SensorRef(m[1], m[2])
        kind, prop = sensor.kind, sensor.property
        if kind == "Ip":
            base, _, measure = prop.partition(".")
            if base not in ("gripper", "TCP", "peg_tip"):
                raise ConditionError(f"S_Ip({prop}) is not in the vocabulary (docs/skill-primitives.md)")
            point = self.tip() if base == "peg_tip" else self.r.tcp.position
            if measure == "z":
                return self.g.height(point)
            if measure == "xy":
                return self.g.lateral(point)
            return self.r.tcp if base != "peg_tip" else point
        if kind == "Ep" and prop == "object":
            return self.r.part_pose
        return self._state(kind, prop)

    # ---------------------------------------------------------------- compare
    def compare(self, term: Comparison) -> bool:
        kind, prop, op = term.sensor.kind, term.sensor.property, term.op
        if kind == "Ip":
            return self._position(prop, op, term.value)
        if kind == "Ep" and prop == "object":
            return self._object(op, term)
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

    def _object(self, op: str, term: Comparison) -> bool:
        """``S_Ep(object) = <frame>``: the located part, mapped through the grasp."""
        name = term.value.name if isinstance(term.value, FrameRef) else str(term.value)
        if name not in self.g.task.frames:
            raise ConditionError(f"{term.text()}: {name!r} is not a frame of the task")
        pose = self.r.part_pose
        target = self.g.frame(name)
        held = pose is not None and pose.distance(target) <= self.g.param("pose_tolerance") and \
            pose.angle(target) <= self.g.param("angle_tolerance")
        if op not in ("eq", "ne"):
            raise ConditionError(f"{term.text()}: a pose compares only with = or ≠")
        return held if op == "eq" else not held

    def _state(self, kind: str, prop: str) -> str | float:
        r = self.r
        if kind == "Ig" and prop == "tool":
            return self.g.task.tool_kinds.get(r.tool, r.tool)
        if kind == "Ig":
            return "on" if r.gripper_closed else "off"
        if kind == "Ef":
            if prop == "torque":
                return norm(r.torque)
            if prop in ("gripper", "TCP"):
                return self.force()
            if prop in self.g.task.frames:
                # the force along that frame's z axis (a face's outward normal), positive
                # when the part presses on the face
                n = self.g.task.frames[prop].rotate((0.0, 0.0, 1.0))
                return sum(f * c for f, c in zip(self.r.force, n, strict=True))
        if kind == "Ep" and prop == "peg":
            return "interrupt" if r.part_between_jaws else "no_peg"
        if kind == "St" and prop == "move":
            return "TimeOut" if self.timed_out() else "TimeOk"
        if kind == "Sa" and prop == "emergency":
            return "On" if r.emergency else "Off"
        if kind == "Sf" and prop == "destroy":
            return "On" if self.destroy() else "Off"
        raise ConditionError(f"S_{kind}({prop}) is not in the vocabulary (docs/skill-primitives.md)")

    def _position(self, prop: str, op: str, value: Any) -> bool:
        base, _, measure = prop.partition(".")
        if base in ("gripper", "TCP"):
            point = self.r.tcp.position
        elif base == "peg_tip":
            point = self.tip()
        else:
            raise ConditionError(f"S_Ip({prop}) is not in the vocabulary (docs/skill-primitives.md)")
        name = value.name if isinstance(value, FrameRef) else value
        if not measure and op in ("eq", "ne"):
            if base == "peg_tip" and name == "in_hole":
                tol = self.g.param("pose_tolerance")
                held = abs(self.g.height(point) - self.g.assembled_height) <= tol
            elif isinstance(name, str) and (name in self.g.task.frames or name in COMPUTED_FRAMES):
                target = self.g.frame(name)
                if base == "peg_tip":
                    held = math.dist(point, (target @ self.g.tip).position) <= self.g.param("pose_tolerance")
                else:
                    held = (self.r.tcp.distance(target) <= self.g.param("pose_tolerance")
                            and self.r.tcp.angle(target) <= self.g.param("angle_tolerance"))
            else:
                raise ConditionError(f"S_Ip({prop}) = {name}: {name!r} is not a frame of the task")
            return held if op == "eq" else not held
        lateral = measure == "xy" or (not measure and isinstance(name, str) and name.endswith("xy"))
        if measure not in ("", "z", "xy"):
            raise ConditionError(f"S_Ip({prop}): unknown measure {measure!r}; use .z or .xy")
        mine = self.g.lateral(point) if lateral else self.g.height(point)
        threshold = self._measure(value, lateral)
        if isinstance(name, str) and (name in self.g.task.frames or name in COMPUTED_FRAMES):
            # against a frame's height: within the pose tolerance, like = on poses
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


def _target_of(p: Primitive) -> str:
    a = p.action
    if isinstance(a, Move):
        return a.target
    if isinstance(a, OperateTool):
        return "on" if a.on else "off"
    if isinstance(a, ChangeTool):
        return a.tool
    if isinstance(a, LocateObject):
        return a.object
    return ""


def _command(robot: Robot, g: TaskGeometry, p: Primitive) -> str:
    """Send the primitive's action to the robot; an error text, or ''."""
    a = p.action
    if isinstance(a, Move):
        if a.target in COMPUTED_FRAMES:
            if not g.next_search_offset():
                return "search exhausted"
            target = g.frame(a.target)
        elif a.frame is not None:
            target = a.frame.translated(g.offset) if g.searching and a.target in SEARCH_FRAMES else a.frame
        else:
            target = g.frame(a.target)
        speed = a.speed if a.speed > 0 else g.param("speed")
        if isinstance(a, HybridMove):
            cf = p.cf.frame
            if cf is None:
                cf = g.frame(p.cf.name) if p.cf.name else robot.read().tcp
            robot.hybrid_move(target, speed, p.coc_frame if p.coc != "TCP" else IDENTITY, cf,
                              tuple(p.cf.free), tuple(a.wrench))
        else:
            robot.move(target, speed)
    elif isinstance(a, OperateTool):
        robot.operate_tool(a.on)
    elif isinstance(a, ChangeTool):
        robot.change_tool(a.tool)
    elif isinstance(a, LocateObject):
        if robot.locate_object(a.object) is None:
            return f"object {a.object} not found"
    else:
        return f"unknown action {type(a).__name__}"
    return ""


def execute_primitive(robot: Robot, g: TaskGeometry, p: Primitive) -> PrimitiveOutcome:
    """Run one primitive: start condition, action, steps until the goal fires."""
    readings = robot.read()
    started = readings.time
    out = PrimitiveOutcome(p.label, p.action.kind, _target_of(p), "ok")
    ev = Evaluation(g, readings, started)
    if p.start is not None:
        failing = p.start.first_failing(ev)
        if failing is not None:
            out.status = "start"
            out.message = f"start condition of '{p.label}' is false: {failing.text()}"
            return out
    error = _command(robot, g, p)
    if error:
        out.status = "search exhausted" if error == "search exhausted" else "error"
        out.message = f"'{p.label}': {error}"
        return out
    limit = int(math.ceil(g.param("timeout") / robot.dt)) + 2
    while True:
        robot.step()
        out.steps += 1
        ev = Evaluation(g, robot.read(), started)
        out.sim_time = ev.elapsed()
        out.peak_force = max(out.peak_force, ev.force())
        fired: Condition | None = p.goal.fired(ev) if p.goal is not None else _DONE
        if fired is not None:
            out.fired = fired.text()
            if isinstance(fired, Comparison) and fired.is_failure:
                out.status = _STATUS_OF_FAILURE[fired.sensor.kind]
                out.message = f"'{p.label}' failed: {fired.text()}"
            return out
        bound = _bound(ev)
        if bound or out.steps >= limit:
            out.status, out.fired = bound or ("timeout", "S_St(move) = TimeOut")
            out.message = f"'{p.label}' stopped: {out.fired}"
            return out


class _Always(Condition):
    def evaluate(self, ctx: Any) -> bool:
        return True

    def text(self) -> str:
        return "done"


#: the goal of a primitive without one: it ends after one step
_DONE = _Always()


def _bound(ev: Evaluation) -> tuple[str, str] | None:
    if ev.timed_out():
        return "timeout", "S_St(move) = TimeOut"
    if ev.r.emergency:
        return "emergency", "S_Sa(emergency) = On"
    if ev.destroy():
        return "destroy", "S_Sf(destroy) = On"
    return None


def run_task(robot: Robot, task: TaskSpec, *, max_primitive_runs: int = MAX_PRIMITIVE_RUNS,
             begin: bool = True) -> TaskReport:
    """Run ``task`` from its first primitive, following successors, until a
    primitive without a follower succeeds or one fails."""
    if begin:
        robot.begin_task(task)
    g = TaskGeometry(task)
    report = TaskReport(task.name)
    if not task.primitives:
        return report
    order = list(task.primitives)
    current: Primitive | None = order[0]
    runs = 0
    while current is not None:
        runs += 1
        if runs > max_primitive_runs:
            report.status = "limit"
            report.message = f"more than {max_primitive_runs} primitive runs"
            return report
        out = execute_primitive(robot, g, current)
        report.outcomes.append(out)
        if not out.ok:
            report.status, report.message = out.status, out.message
            return report
        if current.successors:
            candidates = [task.primitive(s) for s in current.successors]
        else:
            i = order.index(current)
            candidates = order[i + 1:i + 2]
        if not candidates:
            return report
        ev = Evaluation(g, robot.read(), robot.read().time)
        current = next((c for c in candidates if c.start is None or c.start.evaluate(ev)), None)
        if current is None:
            first = candidates[0]
            failing = first.start.first_failing(ev) if first.start is not None else None
            report.status = "start"
            report.message = (f"no successor of '{out.label}' can start: start condition of "
                              f"'{first.label}' is false: {failing.text() if failing else '?'}")
    return report


def _home(robot: Robot, task: TaskSpec) -> PrimitiveOutcome | None:
    """Move to the task's ``init`` frame when the robot is not there."""
    if "init" not in task.frames:
        return None
    g = TaskGeometry(task)
    home = Primitive("home", Move("init", task.frames["init"]),
                     goal=_AtFrame("init"))
    ev = Evaluation(g, robot.read(), 0.0)
    if home.goal is not None and home.goal.evaluate(ev):
        return None
    return execute_primitive(robot, g, home)


class _AtFrame(Condition):
    def __init__(self, name: str) -> None:
        self.name = name

    def evaluate(self, ctx: Any) -> bool:
        from highlap_mde.runtime.conditions import Ip, frame

        return bool(ctx.compare(Ip("gripper") == frame(self.name)))

    def text(self) -> str:
        return f"S_Ip(gripper) = {self.name}"


def run_program(robot: Robot, name: str, tasks: list[TaskSpec] | tuple[TaskSpec, ...],
                home: bool = True) -> ProgramReport:
    """Run the tasks in order (plan order); stop at the first that fails."""
    report = ProgramReport(name)
    for i, task in enumerate(tasks):
        robot.begin_task(task)
        homing = _home(robot, task) if home else None
        result = TaskReport(task.name)
        if homing is not None:
            result.outcomes.append(homing)
        if homing is not None and not homing.ok:
            result.status, result.message = homing.status, homing.message
        else:
            ran = run_task(robot, task, begin=False)
            result.outcomes.extend(ran.outcomes)
            result.status, result.message = ran.status, ran.message
        report.tasks.append(result)
        if not result.ok:
            report.not_run = [t.name for t in tasks[i + 1:]]
            break
    return report
