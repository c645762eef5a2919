"""The condition vocabulary: the one place its literals are declared.

The metamodel's enumerations (``metamodel/task.ecore``, ``metamodel/assembly.ecore``)
are the source; the runtime imports only the standard library, so it cannot read
them at run time and declares them here instead. ``tests/test_runtime_vocabulary.py``
ties each constant to its enumeration, so a literal added on one side only fails
a test. The transformation and the code generators import these constants rather
than declaring their own. Meaning of every term: ``docs/skill-primitives.md``.
"""

from __future__ import annotations

__all__ = [
    "SENSOR_KINDS",
    "OPERATORS",
    "PYTHON_OPERATORS",
    "COMPLIANCE_AXES",
    "CENTRES_OF_COMPLIANCE",
    "TCP",
    "TIP",
    "FRAME",
    "TOOL_STATES",
    "TOOL_KINDS",
    "SENSOR_STATES",
    "STATE_LITERALS",
    "FAILURE_TERMS",
    "COMPUTED_FRAMES",
    "POSITION_POINTS",
    "POSITION_MEASURES",
]

#: the sensor kinds of Definition IV.1 / section V-C (enum ``task.SensorKind``, in its order)
SENSOR_KINDS = ("Ip", "Ig", "Ef", "Ep", "St", "Sa", "Sf")

#: operator literal -> the symbol Table II prints (enum ``task.ComparisonOperator``, in its order)
OPERATORS = {"eq": "=", "ne": "≠", "lt": "<", "le": "≤", "gt": ">", "ge": "≥"}

#: operator literal -> its Python spelling (what a generated condition writes)
PYTHON_OPERATORS = {"eq": "==", "ne": "!=", "lt": "<", "le": "<=", "gt": ">", "ge": ">="}

#: the axes of a compliance frame (enum ``task.ComplianceAxis``, in its order)
COMPLIANCE_AXES = ("tx", "ty", "tz", "rx", "ry", "rz")

#: the centres of compliance (enum ``task.CentreOfCompliance``)
TCP = "TCP"
TIP = "Tip"
FRAME = "Frame"
CENTRES_OF_COMPLIANCE = (TCP, TIP, FRAME)

#: the states of a tool, ``OperateTool(on|off)`` and ``S_Ig(gripper)`` (enum ``task.ToolState``)
TOOL_STATES = ("off", "on")

#: the tool kinds ``S_Ig(tool)`` compares with (enum ``assembly.ToolKind``)
TOOL_KINDS = ("jaw_gripper", "multi_finger_gripper", "screw_driver")

#: the states a sensor reports besides the tool states: ``S_Ep(peg)``, ``S_St(move)``,
#: ``S_Sa(emergency)``/``S_Sf(destroy)`` and ``S_Ip(peg_tip) = in_hole``
SENSOR_STATES = ("interrupt", "no_peg", "TimeOk", "TimeOut", "Off", "On", "in_hole")

#: every symbolic state a comparison may name (a tool kind is no state: see :data:`TOOL_KINDS`)
STATE_LITERALS = frozenset(TOOL_STATES + SENSOR_STATES)

#: (sensor kind, value) of the goal terms that mean failure (docs, Execution 3)
FAILURE_TERMS = frozenset({("St", "TimeOut"), ("Sa", "On"), ("Sf", "On"), ("Ep", "no_peg")})

#: frames the runtime computes (the search), never bound by the decomposition
COMPUTED_FRAMES = frozenset({"hole_next", "approach_hole_tilt_next"})

#: the points ``S_Ip(<point>)`` reads: the TCP (two spellings) and the tip of the held part
POSITION_POINTS = ("gripper", "TCP", "peg_tip")

#: the measures ``S_Ip(<point>.<measure>)`` takes in the hole frame: the whole pose,
#: the height along the hole axis, the lateral distance from it
POSITION_MEASURES = ("", "z", "xy")
