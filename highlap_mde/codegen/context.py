"""Template contexts of the Python targets: a task program as plain data that the
templates print (names, numeric frames, primitives with their conditions as code)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from highlap_mde.codegen.pyexpr import Names, pycondition, pyfloat, pyframe, pystr, slug
from highlap_mde.errors import CodegenError
from highlap_mde.runtime.vocabulary import COMPUTED_FRAMES

__all__ = ["PrimitiveContext", "TaskContext", "program_context", "package_name", "task_modules", "nominal_path"]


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
    frames: list[tuple[str, str]]
    parameters: list[tuple[str, str, str, str]]
    primitives: list[PrimitiveContext]
    note: str
    path: list[str] = field(default_factory=list)
    has_search: bool = False
    imports: list[str] = field(default_factory=list)


def _names(objs: Any) -> list[str]:
    return [str(o.name) for o in objs if o is not None]


def _ssr_text(s: Any) -> str:
    def feat(f: Any) -> str:
        comp = f.eContainer()
        return f"{comp.name}.{f.name}" if comp is not None else str(f.name)

    kind = s.type.name.upper() if s.type is not None else "?"
    return f"{feat(s.featureP)} {kind} {feat(s.featureQ)}" if s.featureP and s.featureQ else kind


def _action(p: Any, frames: dict[str, str]) -> tuple[str, str, str]:
    """(code, kind, target) of a primitive's action."""
    a = p.action
    kind = a.eClass.name
    if kind in ("Move", "HybridMove"):
        target = str(a.target)
        args = [pystr(target)]
        if a.frame is not None:
            args.append(pyframe(a.frame))
        elif target in frames:
            args.append(f"FRAMES[{pystr(target)}]")
        elif target not in COMPUTED_FRAMES:
            from highlap_mde.model.resource import location

            raise CodegenError(f"the target '{target}' of '{p.label}' is not a frame of the task; bind it",
                               *location(p))
        elif kind == "HybridMove":
            args.append("None")
        if a.speed:
            args.append(f"speed={pyfloat(a.speed)}")
        if kind == "HybridMove" and len(a.wrench):
            args.append("wrench=(" + ", ".join(pyfloat(w) for w in a.wrench) + ("," if len(a.wrench) == 1 else "")
                        + ")")
        return f"{kind}({', '.join(args)})", kind, target
    if kind == "OperateTool":
        on = a.state is not None and a.state.name == "on"
        return f"OperateTool({on})", kind, "on" if on else "off"
    if kind == "ChangeTool":
        tool = a.tool.name if a.tool is not None else (a.kind.name if a.kind is not None else "")
        return f"ChangeTool({pystr(tool)})", kind, tool
    if kind == "LocateObject":
        obj = a.object.name if a.object is not None else (a.role or "")
        return f"LocateObject({pystr(obj)})", kind, obj
    raise CodegenError(f"unknown action {kind}")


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
    params = [(str(p.name), pyfloat(p.value), str(p.unit or ""), str(p.description or "")) for p in task.parameters]
    names = Names(set(frames), {p[0] for p in params})
    prims: list[PrimitiveContext] = []
    labels = [str(p.label) for p in task.primitives]
    for i, p in enumerate(task.primitives, 1):
        code, kind, target = _action(p, frames)
        cf = p.complianceFrame
        cf_code = None
        if cf is not None and (cf.frameName or cf.frame is not None or len(cf.freeAxes)):
            cf_frame = pyframe(cf.frame) if cf.frame is not None else (
                f"FRAMES[{pystr(cf.frameName)}]" if cf.frameName in frames else "None")
            cf_code = f"ComplianceFrame({pystr(cf.frameName or '')}, {cf_frame}, " \
                      f"{_tuple([a.name for a in cf.freeAxes])})"
        coc = p.centreOfCompliance.name if p.centreOfCompliance is not None else "TCP"
        prims.append(PrimitiveContext(
            index=i, label=str(p.label), description=str(p.description or ""), action=code, action_kind=kind,
            target=target, sensors=[str(s.name) for s in p.sensors],
            start=pycondition(p.start, names, 8) if p.start is not None else None,
            goal=pycondition(p.goal, names, 8) if p.goal is not None else None,
            coc={"TCP": "TCP", "Tip": "TIP", "Frame": "FRAME"}[coc],
            coc_frame=pyframe(p.centreOfComplianceFrame) if p.centreOfComplianceFrame is not None else None,
            cf=cf_code, successors=[str(s.label) for s in p.successors]))
    depart = list(task.departDirection) or [0.0, 0.0, 1.0]
    ctx = TaskContext(
        index=index, name=str(task.name), module=f"t{index:02d}_{slug(task.name)}",
        type=task.type.name if task.type is not None else "Unclassified", n=int(task.n or 1),
        active=_names(task.active), passive=_names(task.passive),
        tool=str(task.tool.name) if task.tool is not None else "",
        lds=task.localDepartSpace.name if task.localDepartSpace is not None else "",
        ssrs=[_ssr_text(s) for s in task.ssrs],
        depart="(" + ", ".join(pyfloat(v) for v in depart) + ")",
        frames=list(frames.items()), parameters=params, primitives=prims,
        note=str(task.note or ""))
    ctx.path = nominal_path(labels, {pc.label: pc.successors for pc in prims})
    ctx.has_search = any(pc.target in COMPUTED_FRAMES for pc in prims)
    ctx.imports = _imports(ctx)
    return ctx


def _imports(t: TaskContext) -> list[str]:
    """The runtime names a task module uses, in the order ruff's isort wants."""
    used = {"Frame", "Primitive", "Robot", "TaskReport", "TaskSpec", "run_task"} if t.frames or any(
        "Frame(" in p.action for p in t.primitives) else {"Primitive", "Robot", "TaskReport", "TaskSpec", "run_task"}
    text = " ".join([p.action for p in t.primitives] + [p.start or "" for p in t.primitives] +
                    [p.goal or "" for p in t.primitives] + [p.cf or "" for p in t.primitives] +
                    [p.coc_frame or "" for p in t.primitives])
    import re

    words = set(re.findall(r"(?<![\w.])[A-Za-z_]\w*", re.sub(r'"(?:[^"\\]|\\.)*"', '""', text)))
    for name in ("IDENTITY", "TCP", "TIP", "FRAME", "ChangeTool", "ComplianceFrame", "Ef", "Ep", "HybridMove",
                 "Ig", "Ip", "LocateObject", "Move", "OperateTool", "Sa", "Sf", "St", "all_of", "any_of",
                 "frame", "not_", "param"):
        if name in words:
            used.add(name)
    if any(p.coc != "TCP" for p in t.primitives):
        used.update({p.coc for p in t.primitives if p.coc != "TCP"})
    if not any("Frame(" in p.action or "Frame(" in (p.cf or "") or "Frame(" in (p.coc_frame or "")
               for p in t.primitives) and not t.frames:
        used.discard("Frame")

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
            "sensors": sensors,
            "assembly": str(program.assembly.name) if program.assembly is not None else "",
            "library": str(program.library.name) if program.library is not None else ""}
