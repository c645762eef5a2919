"""The task and program runners (paper §IV-C).

:func:`run_task` runs a task's primitives from the first, following successors
by their start conditions; :func:`run_program` runs tasks in plan order, moving
the robot to each task's ``init`` frame first. Semantics:
``docs/skill-primitives.md``.
"""

from __future__ import annotations

from highlap_mde.runtime.conditions import Ip, frame
from highlap_mde.runtime.executor import execute_primitive
from highlap_mde.runtime.geometry import TaskGeometry
from highlap_mde.runtime.program import Move, Primitive, TaskSpec
from highlap_mde.runtime.report import PrimitiveOutcome, ProgramReport, Status, TaskReport
from highlap_mde.runtime.robot import Robot
from highlap_mde.runtime.sensors import Evaluation

__all__ = ["run_task", "run_program", "MAX_PRIMITIVE_RUNS"]

MAX_PRIMITIVE_RUNS = 1000


def _candidates(task: TaskSpec, order: list[Primitive], current: Primitive) -> list[Primitive]:
    """The primitives that may follow ``current``: its successors, else the next one."""
    if current.successors:
        return [task.primitive(s) for s in current.successors]
    i = order.index(current)
    return order[i + 1:i + 2]


def run_task(robot: Robot, task: TaskSpec, *, max_primitive_runs: int = MAX_PRIMITIVE_RUNS,
             begin: bool = True) -> TaskReport:
    """Run ``task`` from its first primitive, following successors, until a
    primitive without a follower succeeds or one fails."""
    if begin:
        robot.begin_task(task)
    g = TaskGeometry(task)
    report = TaskReport(task.name)
    if not task.primitives:  # a step nobody decomposed never ran: never report it as done
        return report.stop(Status.NOT_EXECUTABLE, f"task {task.name} has no skill primitives (the skill "
                                                  f"library cannot decompose it and none were written by hand): "
                                                  f"nothing ran")
    order = list(task.primitives)
    current: Primitive | None = order[0]
    runs = 0
    while current is not None:
        runs += 1
        if runs > max_primitive_runs:
            return report.stop(Status.LIMIT, f"more than {max_primitive_runs} primitive runs")
        out = execute_primitive(robot, g, current)
        report.outcomes.append(out)
        if not out.ok:
            return report.stop(out.status, out.message)
        candidates = _candidates(task, order, current)
        if not candidates:
            return report
        readings = robot.read()
        ev = Evaluation(g, readings, readings.time)
        current = next((c for c in candidates if c.start is None or c.start.evaluate(ev)), None)
        if current is None:
            first = candidates[0]
            failing = first.start.first_failing(ev) if first.start is not None else None
            report.stop(Status.START, f"no successor of '{out.label}' can start: start condition of "
                                      f"'{first.label}' is false: {failing.text() if failing else '?'}")
    return report


def _home(robot: Robot, task: TaskSpec) -> PrimitiveOutcome | None:
    """Move to the task's ``init`` frame when the robot is not there."""
    if "init" not in task.frames:
        return None
    g = TaskGeometry(task)
    at_init = Ip("gripper") == frame("init")
    if at_init.evaluate(Evaluation(g, robot.read(), 0.0)):
        return None
    return execute_primitive(robot, g, Primitive("home", Move("init", task.frames["init"]), goal=at_init))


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
            result.stop(homing.status, homing.message)
        else:
            ran = run_task(robot, task, begin=False)
            result.outcomes.extend(ran.outcomes)
            result.stop(ran.status, ran.message)
        report.tasks.append(result)
        if not result.ok:
            report.not_run = [t.name for t in tasks[i + 1:]]
            break
    return report
