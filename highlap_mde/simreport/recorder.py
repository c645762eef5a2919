"""A :class:`~highlap_mde.runtime.Robot` that passes every call to another robot
and records what the sensors read after each control step.

The generated controller runs against the recorder exactly as it would against
the backend; the recorder only watches. One :class:`Sample` per control step
(time s, TCP pose in the world frame, contact force N and torque N m at the TCP
in world coordinates); task boundaries come from ``begin_task``. The executor
steps the robot only inside a primitive, so a task's samples divide into its
primitives' outcomes by their ``steps`` counts (:func:`primitive_spans`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

from highlap_mde.runtime.pose import Frame, Vec, norm
from highlap_mde.runtime.program import TaskSpec
from highlap_mde.runtime.report import TaskReport
from highlap_mde.runtime.robot import Readings, Robot

__all__ = ["Sample", "TaskTrace", "Recorder", "primitive_spans", "Activity"]


@dataclass(frozen=True)
class Sample:
    """The readings after one control step."""

    time: float
    tcp: Frame
    force: Vec
    torque: Vec
    gripper_closed: bool
    part_between_jaws: bool


@dataclass
class TaskTrace:
    """The samples of one task, in step order, and where its task began (``index`` in the run)."""

    task: TaskSpec
    index: int
    samples: list[Sample] = field(default_factory=list)
    wall_seconds: float = 0.0


@dataclass(frozen=True)
class Activity:
    """What the robot is doing now, for a progress line: the task, the primitive of the last
    command (its label), sim time (s), |F| (N)."""

    task: str
    task_type: str
    task_number: int
    task_count: int
    command: str
    time: float
    force: float


class Recorder:
    """Records a run on ``robot``; ``on_step(recorder)`` is called after every control step,
    ``on_task(recorder, trace)`` before each task begins (the previous one has ended)."""

    def __init__(self, robot: Robot, task_count: int = 0,
                 on_step: Callable[[Recorder], None] | None = None,
                 on_task: Callable[[Recorder, TaskTrace | None], None] | None = None) -> None:
        self.robot = robot
        self.task_count = task_count
        self.traces: list[TaskTrace] = []
        self.command = ""
        self.on_step = on_step
        self.on_task = on_task
        self.last: Readings | None = None
        self._task_started = 0.0

    # ------------------------------------------------------------ what was recorded
    @property
    def current(self) -> TaskTrace | None:
        return self.traces[-1] if self.traces else None

    def activity(self) -> Activity:
        trace = self.current
        r = self.last
        return Activity(trace.task.name if trace else "", trace.task.type if trace else "",
                        len(self.traces), max(self.task_count, len(self.traces)), self.command,
                        r.time if r else 0.0, norm(r.force) if r else 0.0)

    def finish(self) -> None:
        """Close the last task (its wall time; the ``on_task`` hook with no next task)."""
        if self.current is not None:
            self.current.wall_seconds += time.perf_counter() - self._task_started
        if self.on_task is not None:
            self.on_task(self, None)

    # ------------------------------------------------------------ the Robot protocol
    @property
    def dt(self) -> float:
        return self.robot.dt

    def begin_task(self, task: TaskSpec) -> None:
        if self.current is not None and self.current.task is task:
            self.robot.begin_task(task)  # run_task(begin=True) after run_program's own call
            return
        if self.current is not None:
            self.current.wall_seconds += time.perf_counter() - self._task_started
        trace = TaskTrace(task, len(self.traces))
        if self.on_task is not None:
            self.on_task(self, trace)
        self.traces.append(trace)
        self._task_started = time.perf_counter()
        self.command = ""
        self.robot.begin_task(task)

    def read(self) -> Readings:
        return self.robot.read()

    def move(self, target: Frame, speed: float) -> None:
        self.command = self._label("Move", self._name_of(target))
        self.robot.move(target, speed)

    def hybrid_move(self, target: Frame, speed: float, centre_of_compliance: Frame,
                    compliance_frame: Frame, free_axes: tuple[str, ...], wrench: tuple[float, ...]) -> None:
        self.command = self._label("HybridMove", self._name_of(target))
        self.robot.hybrid_move(target, speed, centre_of_compliance, compliance_frame, free_axes, wrench)

    def operate_tool(self, on: bool) -> None:
        self.command = self._label("OperateTool", "on" if on else "off")
        self.robot.operate_tool(on)

    def change_tool(self, tool: str) -> None:
        self.command = self._label("ChangeTool", tool)
        self.robot.change_tool(tool)

    def locate_object(self, name: str) -> Frame | None:
        self.command = self._label("LocateObject", name)
        return self.robot.locate_object(name)

    def step(self) -> None:
        self.robot.step()
        r = self.robot.read()
        self.last = r
        trace = self.current
        if trace is not None:
            trace.samples.append(Sample(r.time, r.tcp, r.force, r.torque, r.gripper_closed, r.part_between_jaws))
        if self.on_step is not None:
            self.on_step(self)

    def _label(self, kind: str, argument: str) -> str:
        """The label of the current task's primitive with this action (the first that fits),
        else the action itself: what a progress line shows."""
        trace = self.current
        for p in trace.task.primitives if trace is not None else ():
            if p.action.kind == kind and p.action.argument == argument:
                return p.label
        return f"{kind} {argument}"

    def _name_of(self, target: Frame) -> str:
        """The task frame a commanded target is: the nearest within 5 mm and 0.1 rad (a frame
        the runtime moved to a located part or along the search), else ``hole_next``."""
        trace = self.current
        if trace is None:
            return ""
        best, name = 0.005, "hole_next"
        for key, f in trace.task.frames.items():
            d = f.distance(target)
            if d <= best and f.angle(target) <= 0.1:
                best, name = d, key
        return name


def primitive_spans(trace: TaskTrace, report: TaskReport) -> list[tuple[int, int]] | None:
    """Sample index ranges ``[start, end)`` of each outcome of ``report``, or None when the
    steps do not add up to the recorded samples (the task was stepped outside a primitive)."""
    spans = []
    i = 0
    for outcome in report.outcomes:
        spans.append((i, i + outcome.steps))
        i += outcome.steps
    return spans if i == len(trace.samples) else None
