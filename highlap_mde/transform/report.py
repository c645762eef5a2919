"""The robot tasks as data: the ``--json`` documents and the Table II report's rows.

:func:`task_document` gives one task as the command line's JSON prints it;
:func:`report_context` every task as the rows of Table II (Action, S, Start
Condition, Goal Condition, CoC, CF per primitive), which the code generation layer
renders (:func:`highlap_mde.codegen.documents.render_report`).
"""

from __future__ import annotations

from typing import Any

from highlap_mde import __version__
from highlap_mde.transform.classify import TYPE_NAMES, ssr_text
from highlap_mde.transform.expressions import render

__all__ = [
    "task_document",
    "primitive_document",
    "program_document",
    "report_context",
    "action_text",
    "plan_step_text",
]


def plan_step_text(k: int, active: list[str], passive: list[str], lds: str, depart: Any,
                   stability: str | None) -> str:
    """One numbered step of a plan as ``highlap plan`` prints it: ``3. Spacer2 -> Base,
    Sideplate1, Spacer1 (halfline, depart (0.0, 0.0, 1.0), PARTIAL)``; ``depart`` is the
    direction in which the active half leaves (world frame, unit vector)."""
    return (f"{k}. {', '.join(active)} -> {', '.join(passive)} "
            f"({lds}, depart {tuple(round(float(x), 3) for x in depart)}, {stability})")


def _type_name(task: Any) -> str:
    return TYPE_NAMES.get(task.type.name, task.type.name) if task.type is not None else "unclassified"


def action_target(action: Any) -> str:
    """The argument of an action: the target frame, on/off, the tool, the object."""
    kind = action.eClass.name
    if kind in ("Move", "HybridMove"):
        return str(action.target)
    if kind == "OperateTool":
        return action.state.name if action.state is not None else "off"
    if kind == "ChangeTool":
        if action.tool is not None:
            return str(action.tool.name)
        return action.kind.name if action.kind is not None else ""
    if kind == "LocateObject":
        return str(action.object.name) if action.object is not None else str(action.role or "")
    return ""


def action_text(action: Any) -> str:
    """``Move (approach_grasp)``, ``OperateTool (on)``, as Table II prints an action."""
    return f"{action.eClass.name} ({action_target(action)})"


def _coc(sp: Any) -> str:
    return sp.centreOfCompliance.name if sp.centreOfCompliance is not None else "TCP"


def _cf(sp: Any) -> list[str]:
    return [a.name for a in sp.complianceFrame.freeAxes] if sp.complianceFrame is not None else []


def primitive_document(sp: Any) -> dict[str, Any]:
    """One skill primitive as the ``decompose --json`` document lists it."""
    return {
        "label": sp.label,
        "action": sp.action.eClass.name,
        "target": action_target(sp.action),
        "sensors": [s.name for s in sp.sensors],
        "start": render(sp.start),
        "goal": render(sp.goal),
        "coc": _coc(sp),
        "cf": _cf(sp),
    }


def task_document(task: Any, primitives: bool = False) -> dict[str, Any]:
    """One robot task as ``classify --json`` prints it (with ``primitives`` for decompose)."""
    active = list(task.active)
    doc: dict[str, Any] = {
        "name": task.name,
        "type": _type_name(task),
        "n": int(task.n),
        "active": [c.name for c in active],
        "passive": [c.name for c in task.passive],
        "ssr": [ssr_text(s, active) for s in task.ssrs],
        "lds": task.localDepartSpace.name if task.localDepartSpace is not None else "space",
        "tool": task.tool.name if task.tool is not None else None,
    }
    if task.note:
        doc["note"] = task.note
    if task.userPrimitives:
        doc["handwritten"] = True
    if primitives:
        doc["primitives"] = [primitive_document(sp) for sp in task.primitives]
    return doc


def program_document(program: Any, primitives: bool = False) -> dict[str, Any]:
    """``{"tasks": [...]}`` of a program."""
    return {"tasks": [task_document(t, primitives) for t in program.tasks]}


def _frame_row(named: Any) -> dict[str, Any]:
    f = named.frame
    return {"name": named.name, "position": (f.x, f.y, f.z), "quaternion": (f.qw, f.qx, f.qy, f.qz)}


def report_context(program: Any) -> dict[str, Any]:
    """The template context: plain data, one dict per task and per primitive."""
    tasks = []
    for task in program.tasks:
        doc = task_document(task, primitives=True)
        tuple_text = (f"⟨{doc['type']}, {{{', '.join(doc['active'])}; {', '.join(doc['passive'])}}}, "
                      f"{{{', '.join(doc['ssr'])}}}, {doc['lds']}, {doc['tool']}⟩")
        rows = []
        for sp, prim in zip(task.primitives, doc["primitives"], strict=True):
            rows.append(dict(prim, action_text=action_text(sp.action),
                             sensors_text=" ".join(prim["sensors"]), cf_text=", ".join(prim["cf"])))
        tasks.append(dict(doc, tuple=tuple_text, rows=rows, note=task.note or "",
                          depart=[float(v) for v in task.departDirection],
                          frames=[_frame_row(f) for f in task.frames],
                          parameters=[{"name": p.name, "value": float(p.value), "unit": p.unit or ""}
                                      for p in task.parameters]))
    steps = []
    for k, task in enumerate(program.tasks, start=1):
        arc = task.hyperarc
        stability = arc.stability.name if arc is not None and arc.stability is not None else None
        steps.append(plan_step_text(k, [c.name for c in task.active], [c.name for c in task.passive],
                                    task.localDepartSpace.name if task.localDepartSpace is not None else "",
                                    task.departDirection, stability)
                     + f": {task.name}")
    assembly = program.assembly
    return {
        "steps": steps,
        "program": program.name,
        "assembly": assembly.name if assembly is not None else "",
        "library": program.library.name if program.library is not None else "",
        "tasks": tasks,
        "generator": f"highlap-mde {__version__}",
    }
