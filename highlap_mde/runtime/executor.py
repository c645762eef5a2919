"""The skill-primitive executor (paper §IV-C, §IV-D).

A :class:`PrimitiveRun` is one run of one primitive, with the lifecycle of a
py_trees behaviour: :meth:`~PrimitiveRun.initialise` checks the start condition
and lets the action command the robot, :meth:`~PrimitiveRun.update` steps the
robot once and ends the run when a goal term fires or a bound (timer, emergency,
destroy) holds. :func:`execute_primitive` runs one to its end. Semantics:
``docs/skill-primitives.md``.
"""

from __future__ import annotations

import math
from typing import Any

from highlap_mde.runtime.conditions import Comparison, Condition
from highlap_mde.runtime.geometry import TaskGeometry
from highlap_mde.runtime.program import Primitive
from highlap_mde.runtime.report import PrimitiveOutcome, Status
from highlap_mde.runtime.robot import Readings, Robot
from highlap_mde.runtime.sensors import Evaluation

__all__ = ["PrimitiveRun", "execute_primitive"]

#: the status a failure term of the goal ends a primitive with, by its sensor kind
_FAILURE_STATUS = {"St": Status.TIMEOUT, "Sa": Status.EMERGENCY, "Sf": Status.DESTROY, "Ep": Status.FAILURE}


class _Always(Condition):
    def evaluate(self, ctx: Any) -> bool:
        return True

    def text(self) -> str:
        return "done"


#: the goal of a primitive without one: it ends after one step
_DONE = _Always()


class PrimitiveRun:
    """One run of the primitive ``primitive`` of a task (frames and parameters in
    ``geometry``) on ``robot``; its :attr:`outcome` fills in as it runs."""

    def __init__(self, robot: Robot, geometry: TaskGeometry, primitive: Primitive) -> None:
        self.robot = robot
        self.g = geometry
        self.p = primitive
        self.outcome = PrimitiveOutcome(primitive.label, primitive.action.kind, primitive.action.argument)
        self.started = 0.0
        self.limit = 0
        self.previous: Readings | None = None  # the readings of the control step before

    def _end(self, status: Status, message: str) -> Status:
        self.outcome.status, self.outcome.message = status, message
        return status

    def initialise(self) -> Status | None:
        """Check the start condition and command the action; the status when the
        run ends here, None when it runs on."""
        readings = self.robot.read()
        self.started = readings.time
        self.previous = readings
        if self.p.start is not None:
            failing = self.p.start.first_failing(Evaluation(self.g, readings, self.started))
            if failing is not None:
                return self._end(Status.START, f"start condition of '{self.p.label}' is false: {failing.text()}")
        refusal = self.p.action.command(self.robot, self.g, self.p)
        if refusal is not None:
            status, reason = refusal
            return self._end(status, f"'{self.p.label}': {reason}")
        self.limit = int(math.ceil(self.g.param("timeout") / self.robot.dt)) + 2
        return None

    def update(self) -> Status | None:
        """Step the robot once; the status when the run ends, None when it runs on."""
        out = self.outcome
        self.robot.step()
        out.steps += 1
        readings = self.robot.read()
        ev = Evaluation(self.g, readings, self.started, self.previous)
        self.previous = readings
        out.sim_time = ev.elapsed()
        out.peak_force = max(out.peak_force, ev.force())
        fired = self.p.goal.fired(ev) if self.p.goal is not None else _DONE
        if fired is not None:
            out.fired = fired.text()
            if isinstance(fired, Comparison) and fired.is_failure:
                return self._end(_FAILURE_STATUS[fired.sensor.kind], f"'{self.p.label}' failed: {out.fired}")
            return Status.OK
        bound = _bound(ev)
        if bound is None and out.steps >= self.limit:
            bound = Status.TIMEOUT, "S_St(move) = TimeOut"
        if bound is not None:
            status, out.fired = bound
            return self._end(status, f"'{self.p.label}' stopped: {out.fired}")
        return None


def _bound(ev: Evaluation) -> tuple[Status, str] | None:
    """The bound that stops every primitive, whether or not its goal names it."""
    if ev.timed_out():
        return Status.TIMEOUT, "S_St(move) = TimeOut"
    if ev.r.emergency:
        return Status.EMERGENCY, "S_Sa(emergency) = On"
    if ev.destroy():
        return Status.DESTROY, "S_Sf(destroy) = On"
    if ev.r.fault:
        return Status.LIMIT, f"the robot refused: {ev.r.fault}"
    return None


def execute_primitive(robot: Robot, g: TaskGeometry, p: Primitive) -> PrimitiveOutcome:
    """Run one primitive: start condition, action, steps until the goal fires."""
    run = PrimitiveRun(robot, g, p)
    status = run.initialise()
    while status is None:
        status = run.update()
    return run.outcome
