"""What a generated controller declares: actions, primitives, tasks.

These are plain data: a skill primitive SP = <Action, Sensor, start, goal, CoC,
CF> (paper §IV-B) as a :class:`Primitive`, a robot task as a :class:`TaskSpec`.
Every target frame is the pose of the tool centre point in the world frame of
the workcell (metres, unit quaternion); see ``docs/skill-primitives.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from highlap_mde.runtime.conditions import Condition
from highlap_mde.runtime.pose import IDENTITY, Frame, Vec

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
    "COMPLIANCE_AXES",
    "TCP",
    "TIP",
    "FRAME",
    "COMPUTED_FRAMES",
]

COMPLIANCE_AXES = ("tx", "ty", "tz", "rx", "ry", "rz")
#: the centres of compliance
TCP = "TCP"
TIP = "Tip"
FRAME = "Frame"
#: frames the runtime computes instead of the task binding them
COMPUTED_FRAMES = frozenset({"hole_next", "approach_hole_tilt_next"})


@dataclass(frozen=True)
class Action:
    """The action of a primitive."""

    @property
    def kind(self) -> str:
        return type(self).__name__


@dataclass(frozen=True)
class Move(Action):
    """Position-controlled motion of the TCP to the frame named ``target``.

    ``frame`` is its numeric value (world, TCP), None for a computed frame
    (``hole_next``); ``speed`` in m/s, 0 for the task's ``speed`` parameter.
    """

    target: str
    frame: Frame | None = None
    speed: float = 0.0


@dataclass(frozen=True)
class HybridMove(Move):
    """Hybrid position/force motion toward ``target``: the free axes of the
    compliance frame are force controlled to ``wrench`` (fx, fy, fz N, tx, ty, tz
    N m, in the compliance frame), the others position controlled."""

    wrench: tuple[float, ...] = ()


@dataclass(frozen=True)
class OperateTool(Action):
    """Switch the mounted tool: ``on`` closes the gripper (runs a screw driver)."""

    on: bool


@dataclass(frozen=True)
class ChangeTool(Action):
    """Mount the tool ``tool`` (its name in the model, e.g. ``screw_driver_1``)."""

    tool: str


@dataclass(frozen=True)
class LocateObject(Action):
    """Yield the frame of the component ``object`` with the external position sensor."""

    object: str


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
