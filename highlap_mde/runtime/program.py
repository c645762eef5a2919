"""What a generated controller declares: actions, primitives, tasks.

A skill primitive SP = <Action, Sensor, start, goal, CoC, CF> (paper §IV-B) is a
:class:`Primitive`, a robot task a :class:`TaskSpec`: plain data, except that each
action kind sends itself to the robot (:meth:`Action.command`).
Every target frame is the pose of the tool centre point in the world frame of
the workcell (metres, unit quaternion); see ``docs/skill-primitives.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from highlap_mde.runtime.conditions import Condition
from highlap_mde.runtime.pose import IDENTITY, Frame, Vec
from highlap_mde.runtime.report import Refusal, Status
from highlap_mde.runtime.vocabulary import COMPLIANCE_AXES, TCP, TIP, TOOL_STATES

if TYPE_CHECKING:
    from highlap_mde.runtime.geometry import TaskGeometry
    from highlap_mde.runtime.robot import Robot

__all__ = [
    "Action",
    "Move",
    "HybridMove",
    "OperateTool",
    "ChangeTool",
    "LocateObject",
    "ComplianceFrame",
    "Primitive",
    "TaskSpec",
]


@dataclass(frozen=True)
class Action:
    """The action of a primitive. Each kind commands the robot through its own
    :meth:`command`, the way a py_trees behaviour owns its ``update``."""

    @property
    def kind(self) -> str:
        return type(self).__name__

    @property
    def argument(self) -> str:
        """What the action acts on, as a report shows it (frame, tool state, tool, object)."""
        return ""

    def command(self, robot: Robot, geometry: TaskGeometry, primitive: Primitive) -> Refusal | None:
        """Send the action to ``robot`` (non-blocking); the reason when it cannot be sent."""
        return Status.ERROR, f"unknown action {self.kind}"


@dataclass(frozen=True)
class Move(Action):
    """Position-controlled motion of the TCP to the frame named ``target``.

    ``frame`` is its numeric value (world, TCP), None for a computed frame
    (``hole_next``); ``speed`` in m/s, 0 for the task's ``speed`` parameter.
    """

    target: str
    frame: Frame | None = None
    speed: float = 0.0

    @property
    def argument(self) -> str:
        return self.target

    def command(self, robot: Robot, geometry: TaskGeometry, primitive: Primitive) -> Refusal | None:
        goal = geometry.move_target(self.target, self.frame)
        if goal is None:
            return Status.SEARCH_EXHAUSTED, "search exhausted"
        self.drive(robot, goal, self.speed if self.speed > 0 else geometry.param("speed"), geometry, primitive)
        return None

    def drive(self, robot: Robot, goal: Frame, speed: float, geometry: TaskGeometry, primitive: Primitive) -> None:
        """Start the motion to ``goal`` (world) at ``speed`` (m/s)."""
        robot.move(goal, speed)


@dataclass(frozen=True)
class HybridMove(Move):
    """Hybrid position/force motion toward ``target``: the free axes of the
    compliance frame are force controlled to ``wrench`` (fx, fy, fz N, tx, ty, tz
    N m, in the compliance frame), the others position controlled."""

    wrench: tuple[float, ...] = ()

    def drive(self, robot: Robot, goal: Frame, speed: float, geometry: TaskGeometry, primitive: Primitive) -> None:
        cf = primitive.cf.frame
        if cf is None:
            # a compliance frame without a value: the task frame it names, else the TCP now
            cf = geometry.frame(primitive.cf.name) if primitive.cf.name else robot.read().tcp
        coc = primitive.coc_frame if primitive.coc != TCP else IDENTITY
        robot.hybrid_move(goal, speed, coc, cf, tuple(primitive.cf.free), tuple(self.wrench))


@dataclass(frozen=True)
class OperateTool(Action):
    """Switch the mounted tool: ``on`` closes the gripper (runs a screw driver)."""

    on: bool

    @property
    def argument(self) -> str:
        return TOOL_STATES[self.on]

    def command(self, robot: Robot, geometry: TaskGeometry, primitive: Primitive) -> Refusal | None:
        robot.operate_tool(self.on)
        return None


@dataclass(frozen=True)
class ChangeTool(Action):
    """Mount the tool ``tool`` (its name in the model, e.g. ``screw_driver_1``)."""

    tool: str

    @property
    def argument(self) -> str:
        return self.tool

    def command(self, robot: Robot, geometry: TaskGeometry, primitive: Primitive) -> Refusal | None:
        robot.change_tool(self.tool)
        return None


@dataclass(frozen=True)
class LocateObject(Action):
    """Yield the frame of the component ``object`` with the external position sensor."""

    object: str

    @property
    def argument(self) -> str:
        return self.object

    def command(self, robot: Robot, geometry: TaskGeometry, primitive: Primitive) -> Refusal | None:
        """Measure the part; before the grasp (jaws open) the grasp frames then follow it
        (:meth:`TaskGeometry.locate`). A part the camera does not see is a failure."""
        found = robot.locate_object(self.object)
        if found is None:
            return Status.FAILURE, f"object {self.object} not found"
        readings = robot.read()
        if not readings.gripper_closed:
            # the holding TCP pose the sensor reports (S_Ep(object)); a backend that reports
            # none returns that pose itself
            geometry.locate(readings.part_pose or found)
        return None


@dataclass(frozen=True)
class ComplianceFrame:
    """An orthogonal frame (named ``name``, numeric ``frame`` in the world) and
    its force-controlled axes among tx, ty, tz, rx, ry, rz."""

    name: str = ""
    frame: Frame | None = None
    free: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        bad = [a for a in self.free if a not in COMPLIANCE_AXES]
        if bad:
            raise ValueError(f"unknown compliance axes {bad}; use {', '.join(COMPLIANCE_AXES)}")


@dataclass(frozen=True)
class Primitive:
    """A skill primitive SP = <Action, Sensor, start, goal, CoC, CF>.

    ``successors`` are labels of the primitives that may follow, tried in order
    by their start conditions; empty means the next primitive of the task.
    ``coc_frame`` is the centre of compliance relative to the TCP (``Tip``/``Frame``).
    """

    label: str
    action: Action
    sensors: tuple[str, ...] = ()
    start: Condition | None = None
    goal: Condition | None = None
    coc: str = TCP
    coc_frame: Frame = IDENTITY
    cf: ComplianceFrame = field(default_factory=ComplianceFrame)
    successors: tuple[str, ...] = ()


@dataclass(frozen=True)
class TaskSpec:
    """One robot task RT = <Type, C, SSR, LDS, Tool> with its bound frames,
    parameters and primitives, ready to execute.

    ``frames`` are TCP poses in the world frame (m); ``parameters`` use the
    units of ``docs/skill-primitives.md``; ``depart_direction`` is a unit vector
    in the world frame (the active part leaves the passive one along it);
    ``tool_kinds`` maps the workcell's tool names to their kinds (``S_Ig(tool)``).
    """

    name: str
    type: str
    primitives: tuple[Primitive, ...]
    frames: dict[str, Frame] = field(default_factory=dict)
    parameters: dict[str, float] = field(default_factory=dict)
    depart_direction: Vec = (0.0, 0.0, 1.0)
    active: tuple[str, ...] = ()
    passive: tuple[str, ...] = ()
    tool: str = ""
    tool_kinds: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        labels = [p.label for p in self.primitives]
        dup = sorted({x for x in labels if labels.count(x) > 1})
        if dup:
            raise ValueError(f"task {self.name}: primitive labels must be unique: {dup}")
        known = set(labels)
        for p in self.primitives:
            missing = [s for s in p.successors if s not in known]
            if missing:
                raise ValueError(f"task {self.name}: primitive {p.label!r} names unknown successors {missing}")

    def primitive(self, label: str) -> Primitive:
        for p in self.primitives:
            if p.label == label:
                return p
        raise KeyError(label)

    @property
    def tip(self) -> Frame:
        """The tip of the held part relative to the TCP (the first Tip CoC)."""
        for p in self.primitives:
            if p.coc == TIP:
                return p.coc_frame
        return IDENTITY
