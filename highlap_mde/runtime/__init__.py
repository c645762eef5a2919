"""The robot-independent runtime that generated controllers call.

* :mod:`~highlap_mde.runtime.conditions` — start/goal conditions as Python
  expressions over sensor readings, written as Table II prints them;
* :mod:`~highlap_mde.runtime.program` — actions, skill primitives, tasks (data);
* :mod:`~highlap_mde.runtime.robot` — the :class:`Robot` protocol a backend implements;
* :mod:`~highlap_mde.runtime.executor` — the primitive executor and task/program runners;
* :mod:`~highlap_mde.runtime.kinematic` — a kinematic test robot (no physics).

Nothing here imports a simulator. Units: metres, radians, newtons, seconds; every
pose is the TCP in the world frame of the workcell. Semantics:
``docs/skill-primitives.md``.
"""

from highlap_mde.runtime.conditions import (
    FAILURE_TERMS,
    OPERATORS,
    SENSOR_KINDS,
    STATE_LITERALS,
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
from highlap_mde.runtime.executor import (
    ConditionError,
    Evaluation,
    PrimitiveOutcome,
    ProgramReport,
    TaskReport,
    execute_primitive,
    read_sensor,
    run_program,
    run_task,
)
from highlap_mde.runtime.geometry import DEFAULTS, TaskGeometry
from highlap_mde.runtime.kinematic import KinematicRobot
from highlap_mde.runtime.pose import IDENTITY, Frame
from highlap_mde.runtime.program import (
    COMPLIANCE_AXES,
    COMPUTED_FRAMES,
    FRAME,
    TCP,
    TIP,
    ChangeTool,
    ComplianceFrame,
    HybridMove,
    LocateObject,
    Move,
    OperateTool,
    Primitive,
    TaskSpec,
)
from highlap_mde.runtime.robot import Readings, Robot

__all__ = [
    "AllOf", "AnyOf", "COMPLIANCE_AXES", "COMPUTED_FRAMES", "ChangeTool", "Comparison", "ComplianceFrame",
    "Condition", "ConditionError", "DEFAULTS", "Ef", "Ep", "Evaluation", "FAILURE_TERMS", "FRAME", "Frame",
    "FrameRef", "HybridMove", "IDENTITY", "Ig", "Ip", "KinematicRobot", "LocateObject", "Move", "NotOf",
    "OPERATORS", "OperateTool", "ParamRef", "Primitive", "PrimitiveOutcome", "ProgramReport", "Readings",
    "Robot", "SENSOR_KINDS", "STATE_LITERALS", "Sa", "SensorRef", "Sf", "St", "TCP", "TIP", "TaskGeometry",
    "TaskReport", "TaskSpec", "all_of", "any_of", "execute_primitive", "frame", "not_", "param",
    "read_sensor", "run_program", "run_task",
]
