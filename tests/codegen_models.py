"""A hand-built Table II task program as a model (mm.task classes), for the codegen tests."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from highlap_mde.model.metamodel import metamodel
from highlap_mde.model.resource import ModelSet

DOWN = {"qw": 0.0, "qx": 1.0}
FRAMES = {
    "init": (0.2, 0.0, 0.30),
    "approach_grasp": (0.1, 0.2, 0.10),
    "grasp": (0.1, 0.2, 0.05),
    "depart_grasp": (0.1, 0.2, 0.12),
    "approach_hole_tilt": (0.0, 0.0, 0.20),
    "hole": (0.0, 0.0, 0.15),
    "assembly": (0.0, 0.0, 0.13),
    "depart_hole_tilt": (0.0, 0.0, 0.20),
    "depart_assembly": (0.0, 0.0, 0.20),
}
PARAMETERS = [("epsilon", 2.0, "N", "contact force threshold"), ("force_limit", 100.0, "N", ""),
              ("timeout", 10.0, "s", ""), ("pose_tolerance", 1e-3, "m", ""), ("search_step", 1e-3, "m", ""),
              ("searcharea_xy", 5e-3, "m", ""), ("hole_topz", 0.0, "m", ""), ("speed", 0.1, "m/s", "")]


def _frame(mm: Any, xyz: tuple[float, float, float]) -> Any:
    return mm.assembly.Frame(x=xyz[0], y=xyz[1], z=xyz[2], **DOWN)


def build_program(epsilon: float = 2.0, tasks: int = 1) -> Any:
    """TaskProgram 'demo' with ``tasks`` Peg-In-Hole tasks of Table II's eleven primitives each."""
    mm = metamodel()
    A, T = mm.assembly, mm.task
    asm = A.Assembly(name="demo")
    tool = A.Tool(name="jaw_gripper_1", kind=A.ToolKind.jaw_gripper)
    asm.tools.append(tool)
    peg = A.Component(name="Spacer1", base=A.Frame(), solid=A.Box(sx=0.01, sy=0.01, sz=0.05))
    plate = A.Component(name="Sideplate1", base=A.Frame(), solid=A.Box(sx=0.1, sy=0.1, sz=0.01))
    asm.components.extend([plate, peg])
    prog = T.TaskProgram(name="demo", assembly=asm)
    sensors = {}
    for kind in ("Ip", "Ig", "Ef", "Ep", "St", "Sa", "Sf"):
        s = T.Sensor(name=kind, kind=getattr(T.SensorKind, kind))
        prog.sensors.append(s)
        sensors[kind] = s
    for number in range(1, tasks + 1):
        _peg_in_hole(mm, prog, sensors, tool, peg, plate, epsilon, f"RT_{number}")
    return prog


def _peg_in_hole(mm: Any, prog: Any, sensors: dict[str, Any], tool: Any, peg: Any, plate: Any,
                 epsilon: float, name: str) -> None:
    A, T = mm.assembly, mm.task
    task = T.RobotTask(name=name, type=T.TaskType.PegInHole, tool=tool,
                       localDepartSpace=mm.andor.LocalDepartSpace.halfline)
    task.active.append(peg)
    task.passive.append(plate)
    task.departDirection.extend([0.0, 0.0, 1.0])
    for name, xyz in FRAMES.items():
        task.frames.append(T.NamedFrame(name=name, frame=_frame(mm, xyz)))
    for name, value, unit, desc in PARAMETERS:
        if name == "epsilon":
            value = epsilon
        task.parameters.append(A.Parameter(name=name, value=value, unit=unit, description=desc or None))
    prog.tasks.append(task)

    def cmp(kind: str, prop: str, value: str, op: str = "eq") -> Any:
        return T.Comparison(sensor=sensors[kind], property=prop, value=value,
                            operator=getattr(T.ComparisonOperator, op))

    def conj(*ops: Any) -> Any:
        c = T.And()
        c.operands.extend(ops)
        return c

    def disj(*ops: Any) -> Any:
        c = T.Or()
        c.operands.extend(ops)
        return c

    def held() -> list[Any]:
        return [cmp("Ep", "peg", "interrupt"), cmp("Ig", "gripper", "on")]

    def move(target: str, speed: float = 0.0, hybrid: bool = False) -> Any:
        cls = T.HybridMove if hybrid else T.Move
        m = cls(target=target, speed=speed)
        if target in FRAMES:
            m.frame = _frame(mm, FRAMES[target])
        return m

    def prim(label: str, action: Any, kinds: str, start: Any, goal: Any, **kw: Any) -> Any:
        p = T.SkillPrimitive(label=label, action=action, start=start, goal=goal)
        p.sensors.extend(sensors[k] for k in kinds.split())
        for key, value in kw.items():
            setattr(p, key, value)
        task.primitives.append(p)
        return p

    def cf(name: str, axes: str) -> Any:
        c = T.ComplianceFrame(frameName=name or None)
        c.freeAxes.extend(getattr(T.ComplianceAxis, a) for a in axes.split())
        return c

    prim("Transfer init to approach grasp", move("approach_grasp"), "Ip Ig St Sa Sf",
         conj(cmp("Ip", "gripper", "init"), cmp("Ig", "gripper", "off"), cmp("St", "move", "TimeOk"),
              cmp("Sa", "emergency", "Off"), cmp("Sf", "destroy", "Off")),
         disj(cmp("Ip", "gripper", "approach_grasp"), cmp("St", "move", "TimeOut"),
              cmp("Sa", "emergency", "On"), cmp("Sf", "destroy", "On")))
    prim("Transfer approach grasp to grasp", move("grasp", 0.02), "Ip Ep Ig",
         conj(cmp("Ip", "gripper", "approach_grasp"), cmp("Ig", "gripper", "off")), cmp("Ep", "peg", "interrupt"))
    prim("Close gripper", mm.task.OperateTool(state=T.ToolState.on), "Ep Ig",
         conj(cmp("Ep", "peg", "interrupt"), cmp("Ig", "gripper", "off")), cmp("Ig", "gripper", "on"),
         complianceFrame=cf("", "tz rx ry"))
    prim("Transfer grasp to depart grasp", move("depart_grasp"), "Ep Ig Ip", conj(*held()),
         disj(cmp("Ep", "peg", "no_peg"), cmp("Ip", "gripper", "depart_grasp")))
    prim("Transfer depart grasp to approach hole", move("approach_hole_tilt"), "Ip Ep Ig",
         conj(cmp("Ip", "gripper", "depart_grasp"), *held()),
         disj(cmp("Ip", "gripper", "approach_hole_tilt"), cmp("Ep", "peg", "no_peg")))
    approaching = prim("Transfer approach hole to hole", move("assembly", 0.01), "Ip Ep Ig Ef",
                       conj(cmp("Ip", "gripper", "approach_hole_tilt"), *held()),
                       disj(cmp("Ep", "peg", "no_peg"), cmp("Ef", "gripper", "epsilon", "ge")),
                       complianceFrame=cf("hole", "tz rx ry"))
    departing = prim("Transfer hole to depart hole", move("depart_hole_tilt"), "Ep Ig Ef Ip",
                     conj(*held(), cmp("Ef", "gripper", "epsilon", "ge"), cmp("Ip", "peg_tip.z", "hole_topz", "ge")),
                     disj(cmp("Ep", "peg", "no_peg"), cmp("Ip", "TCP.z", "depart_hole_tilt", "ge")))
    nxt = prim("Transfer depart hole to next hole position", move("hole_next"), "Ep Ig Ip",
               conj(*held(), cmp("Ip", "TCP.z", "depart_hole_tilt", "ge")),
               disj(cmp("Ep", "peg", "no_peg"), cmp("Ip", "TCP.xy", "searcharea_xy", "ge"),
                    cmp("Ip", "gripper", "hole_next")))
    inserting = prim("Inserting peg", move("assembly", 0.01, hybrid=True), "Ep Ig Ef Ip",
                     conj(*held(), cmp("Ef", "TCP", "epsilon", "ge"), cmp("Ip", "peg_tip.z", "hole_topz", "lt")),
                     disj(cmp("Ep", "peg", "no_peg"), cmp("Ip", "peg_tip", "in_hole")),
                     centreOfCompliance=T.CentreOfCompliance.Tip,
                     centreOfComplianceFrame=mm.assembly.Frame(z=0.05), complianceFrame=cf("hole", "tx ty rx ry"))
    prim("Open gripper", mm.task.OperateTool(state=T.ToolState.off), "Ep Ig Ip",
         conj(*held(), cmp("Ip", "peg_tip", "in_hole")), cmp("Ig", "gripper", "off"))
    prim("Transfer to depart assembly", move("depart_assembly"), "Ep Ig Ip",
         conj(cmp("Ep", "peg", "interrupt"), cmp("Ig", "gripper", "off"), cmp("Ip", "peg_tip", "in_hole")),
         cmp("Ip", "TCP", "depart_assembly"))
    approaching.successors.extend([inserting, departing])
    departing.successors.append(nxt)
    nxt.successors.append(approaching)


def save_program(folder: Path, epsilon: float = 2.0) -> Path:
    """Save the demo assembly and task program as XMI in ``folder``; return the tasks file."""
    prog = build_program(epsilon)
    ms = ModelSet()
    ms.save(prog.assembly, folder / "demo.assembly.xmi")
    return ms.save(prog, folder / "demo.tasks.xmi")
