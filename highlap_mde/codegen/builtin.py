"""The built-in targets, registered by name.

* ``python_controller`` — a Python package per task program: one module per robot
  task, ``controller.py`` with ``run(robot) -> report``;
* ``validation_tests`` — pytest modules checking the task model's invariants and
  running each task on the kinematic test robot;
* ``class_diagram`` — the metamodel as PlantUML and DOT (and SVG where ``dot`` is
  installed): Fig. 4 for the current metamodel;
* ``task_report``, ``andor_dot`` and ``highlap_text`` — the Table II report, the
  AND/OR graph (DOT) and the Fig. 6 text of the plan, rendered from the transform
  and planning stages' data by :mod:`highlap_mde.codegen.documents` (one
  implementation each, which ``highlap plan`` and ``highlap decompose`` use too).
"""

from __future__ import annotations

from typing import Any

from highlap_mde.codegen.context import TaskContext, package_name, program_context
from highlap_mde.codegen.documents import render_dot, render_plan_text, render_report
from highlap_mde.codegen.engine import Generator, Task, single
from highlap_mde.codegen.formatting import PythonTask
from highlap_mde.codegen.graphviz import render_svg
from highlap_mde.errors import CodegenError
from highlap_mde.model.metamodel import metamodel
from highlap_mde.model.resource import location

__all__ = ["PythonController", "ValidationTests", "ClassDiagram", "TaskReport", "AndOrDot", "PlanText", "BUILTIN",
           "DEFAULT_TARGETS", "PLAN_TARGETS"]

#: the targets ``highlap generate`` runs when none is named
DEFAULT_TARGETS: tuple[str, ...] = ("python_controller", "validation_tests", "task_report", "andor_dot",
                                    "highlap_text")
#: the targets that show the plan (left out by default when a program has none)
PLAN_TARGETS = ("andor_dot", "highlap_text")


class _ProgramGenerator(Generator):
    def folder(self, root: Any) -> str:
        return package_name(root)

    def context(self, root: Any, source: str) -> dict[str, Any]:
        ctx = super().context(root, source)
        # the targets of one run share the program's context (it is the costly part)
        cached = self.shared.get(("program_context", id(root)))
        if cached is None:
            cached = self.shared[("program_context", id(root))] = program_context(root)
        ctx.update(cached)
        assembly = root.assembly
        ctx["tools"] = [(str(t.name), t.kind.name) for t in assembly.tools] if assembly is not None else []
        return ctx


class _TaskModule(PythonTask):
    """One module per robot task."""

    template_name = "task.py.j2"

    def elements(self, root: Any, **context: Any) -> list[TaskContext]:
        return list(context["tasks"])

    def filename_for_element(self, element: TaskContext, **context: Any) -> str:
        return f"{element.module}.py"

    def create_template_context(self, element: Any, **context: Any) -> dict[str, Any]:
        return {**context, "t": element}


class PythonController(_ProgramGenerator):
    target = "python_controller"
    description = "Python controllers: one module per robot task and controller.py"
    tasks = (single("__init__.py.j2", "__init__.py", PythonTask), _TaskModule,
             single("controller.py.j2", "controller.py", PythonTask))


class _TestModule(PythonTask):
    template_name = "test_tasks.py.j2"

    def filename_for_element(self, element: Any, **context: Any) -> str:
        # a unique basename, so that pytest never confuses two programs' tests
        return f"tests/test_{context['package']}_tasks.py"


class ValidationTests(_ProgramGenerator):
    target = "validation_tests"
    description = "model-validation tests run by pytest"
    tasks = (single("__init__.py.j2", "tests/__init__.py", PythonTask), _TestModule)


def _metamodel_context() -> dict[str, Any]:
    mm = metamodel()
    packages = []
    for pkg in mm.packages():
        classes, enums = [], []
        for c in pkg.epackage.eClassifiers:
            if c.eClass.name == "EEnum":
                enums.append({"name": c.name, "literals": [lit.name for lit in c.eLiterals]})
                continue
            if c.eClass.name != "EClass":
                continue
            attrs, refs = [], []
            for f in c.eStructuralFeatures:
                upper = "*" if f.upperBound < 0 else str(f.upperBound)
                mult = f"[{f.lowerBound}..{upper}]"
                tname = f.eType.name if f.eType is not None else "?"
                if f.eClass.name == "EAttribute":
                    attrs.append({"name": f.name, "type": tname, "mult": mult})
                else:
                    target_pkg = f.eType.ePackage.name if f.eType is not None else pkg.name
                    refs.append({"name": f.name, "target": f"{target_pkg}.{tname}", "mult": mult,
                                 "containment": bool(f.containment)})
            packages_super = [f"{s.ePackage.name}.{s.name}" for s in c.eSuperTypes]
            classes.append({"name": c.name, "qualified": f"{pkg.name}.{c.name}", "abstract": bool(c.abstract),
                            "attributes": attrs, "references": refs, "supertypes": packages_super})
        packages.append({"name": pkg.name, "nsURI": pkg.nsURI, "classes": classes, "enums": enums})
    return {"packages": packages}


_Dot = single("metamodel.dot.j2", "metamodel.dot")


class _Svg(Task):
    """The DOT diagram laid out by Graphviz (no file where ``dot`` is not installed)."""

    path = "metamodel.svg"

    def elements(self, root: Any, **context: Any) -> list[str]:
        svg = _svg(_Dot(self.generator).render(root, **context))
        return [svg] if svg is not None else []

    def render(self, element: str, **context: Any) -> str:
        return element


class ClassDiagram(Generator):
    target = "class_diagram"
    description = "class diagram of the metamodel (PlantUML, DOT, SVG with graphviz)"
    tasks = (single("metamodel.puml.j2", "metamodel.puml"), _Dot, _Svg)

    def folder(self, root: Any) -> str:
        return "metamodel"

    def context(self, root: Any, source: str) -> dict[str, Any]:
        ctx = super().context(root, source)
        ctx["source"] = "metamodel/*.ecore"
        ctx.update(_metamodel_context())
        return ctx


class _Report(Task):
    """The Table II report of the program."""

    fmt = "md"

    def filename_for_element(self, element: Any, **context: Any) -> str:
        return f"{context['package']}.tasks.{self.fmt}"

    def render(self, element: Any, **context: Any) -> str:
        return render_report(element, self.fmt)


class _ReportHtml(_Report):
    fmt = "html"


class TaskReport(_ProgramGenerator):
    target = "task_report"
    description = "the robot tasks and their skill primitives as Table II (Markdown and HTML)"
    tasks = (_Report, _ReportHtml)


def _graph_of(program: Any) -> Any:
    """The AND/OR graph the program's plan belongs to (None without a plan)."""
    plan = program.plan
    return plan.eContainer() if plan is not None else None


def _svg(dot_text: str) -> str | None:
    svg, _ = render_svg(dot_text)
    return svg.decode() if svg is not None else None


class _AndOrDot(Task):
    """The AND/OR graph of the program's plan as DOT.

    No SVG here: graphviz needs tens of seconds to lay out the Cranfield graph
    (``highlap plan`` writes one; ``dot -Tsvg`` makes it from this file)."""

    def elements(self, root: Any, **context: Any) -> list[Any]:
        graph = _graph_of(root)
        if graph is None:
            raise CodegenError("the task program refers to no plan; decompose a planned assembly",
                               *location(root))
        return [graph]

    def filename_for_element(self, element: Any, **context: Any) -> str:
        return f"{context['package']}.andor.dot"

    def render(self, element: Any, **context: Any) -> str:
        return render_dot(element)


class AndOrDot(_ProgramGenerator):
    target = "andor_dot"
    description = "the AND/OR graph of the plan as DOT, the chosen plan highlighted"
    tasks = (_AndOrDot,)


class _PlanText(Task):
    """The HighLAP text of the chosen plan (Fig. 6)."""

    def elements(self, root: Any, **context: Any) -> list[Any]:
        return [root.plan] if _graph_of(root) is not None else []

    def filename_for_element(self, element: Any, **context: Any) -> str:
        return f"{context['package']}.plan.txt"

    def render(self, element: Any, **context: Any) -> str:
        return render_plan_text(element.eContainer(), element)  # the plan in its AND/OR graph


class PlanText(_ProgramGenerator):
    target = "highlap_text"
    description = "the chosen plan in the HighLAP text layout of Fig. 6"
    tasks = (_PlanText,)


#: the built-in targets by name (registered in :mod:`highlap_mde.codegen.registry`)
BUILTIN: dict[str, type[Generator]] = {g.target: g for g in (PythonController, ValidationTests, ClassDiagram,
                                                             TaskReport, AndOrDot, PlanText)}
