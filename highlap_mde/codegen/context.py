"""Template contexts of the Python targets: a task program as plain data that the
templates print (names, numeric frames, primitives with their conditions as code)."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

from highlap_mde import runtime
from highlap_mde.codegen.pyexpr import Names, pycondition, pyfloat, pyframe, pystr, slug
from highlap_mde.errors import CodegenError
from highlap_mde.runtime.vocabulary import COMPUTED_FRAMES, FRAME, TCP, TIP

__all__ = ["LINE_LENGTH", "PrimitiveContext", "TaskContext", "program_context", "package_name", "task_modules", "nominal_path"]


#: the line length of generated Python (the project's ruff setting)
LINE_LENGTH = 110


@dataclass
class PrimitiveContext:
    index: int
    label: str
    description: str
    action: str
    action_kind: str
    target: str
    sensors: list[str]
    start: str | None
    goal: str | None
    coc: str
    coc_frame: str | None
    cf: str | None
    successors: list[str]


@dataclass
class TaskContext:
    index: int
    name: str
    module: str
    type: str
    n: int
    active: list[str]
    passive: list[str]
    tool: str
    lds: str
    ssrs: list[str]
    depart: str
    #: (name, code) of every frame with a pose of its own, in the model's order
    frames: list[tuple[str, str]]
    #: (name, the earlier frame it shares its pose with)
    frame_aliases: list[tuple[str, str]]
    #: (name, value, unit, description)
    parameters: list[tuple[str, str, str, str]]
    primitives: list[PrimitiveContext]
    note: str
    path: list[str] = field(default_factory=list)
    has_search: bool = False
    #: the code of the tip frame relative to the TCP (``TIP_FRAME``), when the task has one
    tip_frame: str | None = None
    imports: list[str] = field(default_factory=list)


def _names(objs: Any) -> list[str]:
    return [str(o.name) for o in objs if o is not None]


def _ssr_text(s: Any) -> str:
    def feat(f: Any) -> str:
        comp = f.eContainer()
        return f"{comp.name}.{f.name}" if comp is not None else str(f.name)

    kind = s.type.name.upper() if s.type is not None else "?"
    return f"{feat(s.featureP)} {kind} {feat(s.featureQ)}" if s.featureP and s.featureQ else kind


def _frame_code(f: Any, name: str, frames: dict[str, str]) -> str:
    """The code of the model frame ``f`` that the task's frame ``name`` holds:
    ``FRAMES["name"]`` when the task binds that very pose to it, else the literal."""
    code = pyframe(f)
    return f"FRAMES[{pystr(name)}]" if frames.get(name) == code else code


def _action(p: Any, frames: dict[str, str]) -> tuple[str, str, str]:
    """(code, kind, target) of a primitive's action."""
    a = p.action
    kind = a.eClass.name
    if kind in ("Move", "HybridMove"):
        target = str(a.target)
        args = [pystr(target)]
        if a.frame is not None:
            args.append(_frame_code(a.frame, target, frames))
        elif target in frames:
            args.append(f"FRAMES[{pystr(target)}]")
        elif target not in COMPUTED_FRAMES:
            from highlap_mde.model.resource import location

            raise CodegenError(f"the target '{target}' of '{p.label}' is not a frame of the task; bind it",
                               *location(p))
        if a.speed:
            args.append(f"speed={pyfloat(a.speed)}")
        if kind == "HybridMove" and len(a.wrench):
            args.append(f"wrench={_floats([float(w) for w in a.wrench])}")
        return f"{kind}({', '.join(args)})", kind, target
    if kind == "OperateTool":
        on = a.state is not None and a.state.name == "on"
        return f"OperateTool(on={on})", kind, "on" if on else "off"
    if kind == "ChangeTool":
        tool = a.tool.name if a.tool is not None else (a.kind.name if a.kind is not None else "")
        return f"ChangeTool({pystr(tool)})", kind, tool
    if kind == "LocateObject":
        obj = a.object.name if a.object is not None else (a.role or "")
        return f"LocateObject({pystr(obj)})", kind, obj
    raise CodegenError(f"unknown action {kind}")


def _compliance_frame(cf: Any, frames: dict[str, str]) -> str | None:
    """``ComplianceFrame(name=..., frame=..., free=(...))`` with only what is set."""
    if cf is None or not (cf.frameName or cf.frame is not None or len(cf.freeAxes)):
        return None
    name = str(cf.frameName or "")
    args = [f"name={pystr(name)}"] if name else []
    if cf.frame is not None:
        args.append(f"frame={_frame_code(cf.frame, name, frames)}")
    elif name in frames:
        args.append(f"frame=FRAMES[{pystr(name)}]")
    if len(cf.freeAxes):
        args.append(f"free={_tuple([a.name for a in cf.freeAxes])}")
    return f"ComplianceFrame({', '.join(args)})"


def _floats(values: list[float]) -> str:
    return "(" + ", ".join(pyfloat(v) for v in values) + ("," if len(values) == 1 else "") + ")"


def _tuple(items: list[str]) -> str:
    if not items:
        return "()"
    return "(" + ", ".join(pystr(i) for i in items) + ("," if len(items) == 1 else "") + ")"


def nominal_path(labels: list[str], successors: dict[str, list[str]]) -> list[str]:
    """The primitives a run takes when every first successor starts (the hole is
    found at once): from the first, the first successor or else the next one."""
    path: list[str] = []
    i = 0
    while 0 <= i < len(labels) and labels[i] not in path:
        label = labels[i]
        path.append(label)
        nxt = successors.get(label) or []
        i = labels.index(nxt[0]) if nxt else i + 1
    return path


def task_context(task: Any, index: int) -> TaskContext:
    frames = {str(f.name): pyframe(f.frame) for f in task.frames}
    # a pose bound to several frames is written once; the later frames name the first
    first: dict[str, str] = {}
    aliases: list[tuple[str, str]] = []
    for name, code in frames.items():
        if first.setdefault(code, name) != name:
            aliases.append((name, first[code]))
    params = [(str(p.name), pyfloat(p.value), str(p.unit or ""), str(p.description or "")) for p in task.parameters]
    names = Names(set(frames), {p[0] for p in params})
    prims: list[PrimitiveContext] = []
    labels = [str(p.label) for p in task.primitives]
    for i, p in enumerate(task.primitives, 1):
        code, kind, target = _action(p, frames)
        coc = p.centreOfCompliance.name if p.centreOfCompliance is not None else TCP
        prims.append(PrimitiveContext(
            index=i, label=str(p.label), description=str(p.description or ""), action=code, action_kind=kind,
            target=target, sensors=[str(s.name) for s in p.sensors],
            start=pycondition(p.start, names, 8) if p.start is not None else None,
            goal=pycondition(p.goal, names, 8) if p.goal is not None else None,
            coc={TCP: "TCP", TIP: "TIP", FRAME: "FRAME"}[coc],
            coc_frame=pyframe(p.centreOfComplianceFrame) if p.centreOfComplianceFrame is not None else None,
            cf=_compliance_frame(p.complianceFrame, frames), successors=[str(s.label) for s in p.successors]))
    depart = [float(v) for v in task.departDirection] or [0.0, 0.0, 1.0]
    ctx = TaskContext(
        index=index, name=str(task.name), module=f"t{index:02d}_{slug(task.name)}",
        type=task.type.name if task.type is not None else "Unclassified", n=int(task.n or 1),
        active=_names(task.active), passive=_names(task.passive),
        tool=str(task.tool.name) if task.tool is not None else "",
        lds=task.localDepartSpace.name if task.localDepartSpace is not None else "",
        ssrs=[_ssr_text(s) for s in task.ssrs], depart=_floats(depart),
        frames=[(n, c) for n, c in frames.items() if first[c] == n], frame_aliases=aliases,
        parameters=params, primitives=prims, note=str(task.note or ""))
    # the tip of the held part, the same for every primitive with the centre of compliance Tip: written once
    tips = {pc.coc_frame for pc in prims if pc.coc == "TIP" and pc.coc_frame is not None}
    if len(tips) == 1:
        ctx.tip_frame = tips.pop()
        for pc in prims:
            if pc.coc == "TIP" and pc.coc_frame == ctx.tip_frame:
                pc.coc_frame = "TIP_FRAME"
    ctx.path = nominal_path(labels, {pc.label: pc.successors for pc in prims})
    ctx.has_search = any(pc.target in COMPUTED_FRAMES for pc in prims)
    ctx.imports = _imports(ctx)
    return ctx


#: the runtime names a task module always uses
_ALWAYS = {"Primitive", "Robot", "TaskReport", "TaskSpec", "run_task"}
_STRING = re.compile(r'"(?:[^"\\]|\\.)*"')
_WORD = re.compile(r"(?<![\w.])[A-Za-z_]\w*")


def _imports(t: TaskContext) -> list[str]:
    """The runtime names a task module uses, in the order ruff's isort wants
    (constants, classes, functions)."""
    code = [c for _, c in t.frames] + [t.tip_frame or ""]
    for p in t.primitives:
        code += [p.action, p.start or "", p.goal or "", p.cf or "", p.coc_frame or ""]
        if p.coc != "TCP":  # the template names a centre of compliance only when it is not the TCP
            code.append(p.coc)
    words = set(_WORD.findall(_STRING.sub('""', " ".join(code))))
    used = _ALWAYS | (words & set(runtime.__all__))

    def key(n: str) -> tuple[int, str]:
        return (0 if n.isupper() else 1 if n[0].isupper() else 2, n)

    return sorted(used, key=key)


def task_modules(program: Any) -> list[TaskContext]:
    return [task_context(t, i) for i, t in enumerate(program.tasks, 1)]


def package_name(program: Any) -> str:
    """The Python package of a program: named after its assembly (``cranfield``),
    else after the program."""
    assembly = program.assembly
    return slug(assembly.name if assembly is not None and assembly.name else program.name)


def program_context(program: Any) -> dict[str, Any]:
    tasks = task_modules(program)
    sensors = [(str(s.name), s.kind.name if s.kind is not None else "") for s in program.sensors]
    return {"program": program, "name": str(program.name), "package": package_name(program), "tasks": tasks,
            "sensors": sensors, "sensor_names": _tuple([name for name, _ in sensors]),
            "line_length": LINE_LENGTH,
            "assembly": str(program.assembly.name) if program.assembly is not None else "",
            "library": str(program.library.name) if program.library is not None else ""}
