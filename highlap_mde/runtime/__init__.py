"""The robot-independent runtime that generated controllers call.

* :mod:`~highlap_mde.runtime.vocabulary` — the condition vocabulary (sensor kinds,
  operators, states, compliance axes), tied by a test to the metamodel's enumerations;
* :mod:`~highlap_mde.runtime.conditions` — start/goal conditions as Python
  expressions over sensor readings, written as Table II prints them;
* :mod:`~highlap_mde.runtime.program` — actions, skill primitives, tasks (data;
  each action kind commands the robot itself);
* :mod:`~highlap_mde.runtime.robot` — the :class:`Robot` protocol a backend implements;
* :mod:`~highlap_mde.runtime.sensors` — sensor readings evaluated in a task's frames;
* :mod:`~highlap_mde.runtime.report` — the :class:`Status` enum and the outcome reports;
* :mod:`~highlap_mde.runtime.executor` — one primitive's run (start, command, steps);
* :mod:`~highlap_mde.runtime.runner` — the task and program runners;
* :mod:`~highlap_mde.runtime.kinematic` — a kinematic test robot (no physics).

Nothing here imports a simulator. Units: metres, radians, newtons, seconds; every
pose is the TCP in the world frame of the workcell. Semantics:
``docs/skill-primitives.md``.
"""

from highlap_mde.runtime.conditions import (
    AllOf,
    AnyOf,
    Comparison,
    Condition,
    Ef,
    Ep,
    FrameRef,
    Ig,
    Ip,
    NotOf,
    ParamRef,
    Sa,
    SensorRef,
    Sf,
    St,
    all_of,
    any_of,
    frame,
    not_,
    param,
)
from highlap_mde.runtime.executor import PrimitiveRun, execute_primitive
from highlap_mde.runtime.geometry import DEFAULTS, TaskGeometry
from highlap_mde.runtime.kinematic import KinematicRobot
from highlap_mde.runtime.pose import IDENTITY, Frame
from highlap_mde.runtime.program import (
    Action,
    ChangeTool,
    ComplianceFrame,
    HybridMove,
    LocateObject,
    Move,
    OperateTool,
    Primitive,
    TaskSpec,
)
from highlap_mde.runtime.report import PrimitiveOutcome, ProgramReport, Refusal, Status, TaskReport
from highlap_mde.runtime.robot import Readings, Robot
from highlap_mde.runtime.runner import MAX_PRIMITIVE_RUNS, run_program, run_task
from highlap_mde.runtime.sensors import ConditionError, Evaluation, read_sensor
from highlap_mde.runtime.vocabulary import (
    COMPLIANCE_AXES,
    COMPUTED_FRAMES,
    FAILURE_TERMS,
    FRAME,
    OPERATORS,
    SENSOR_KINDS,
    STATE_LITERALS,
    TCP,
    TIP,
    TOOL_KINDS,
)

__all__ = [
    "Action",
    "AllOf",
    "AnyOf",
    "COMPLIANCE_AXES",
    "COMPUTED_FRAMES",
    "ChangeTool",
    "Comparison",
    "ComplianceFrame",
    "Condition",
    "ConditionError",
    "DEFAULTS",
    "Ef",
    "Ep",
    "Evaluation",
    "FAILURE_TERMS",
    "FRAME",
    "Frame",
    "FrameRef",
    "HybridMove",
    "IDENTITY",
    "Ig",
    "Ip",
    "KinematicRobot",
    "LocateObject",
    "MAX_PRIMITIVE_RUNS",
    "Move",
    "NotOf",
    "OPERATORS",
    "OperateTool",
    "ParamRef",
    "Primitive",
    "PrimitiveOutcome",
    "PrimitiveRun",
    "ProgramReport",
    "Readings",
    "Refusal",
    "Robot",
    "SENSOR_KINDS",
    "STATE_LITERALS",
    "Sa",
    "SensorRef",
    "Sf",
    "St",
    "Status",
    "TCP",
    "TIP",
    "TOOL_KINDS",
    "TaskGeometry",
    "TaskReport",
    "TaskSpec",
    "all_of",
    "any_of",
    "execute_primitive",
    "frame",
    "not_",
    "param",
    "read_sensor",
    "run_program",
    "run_task",
]
