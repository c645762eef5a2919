"""The entry function of the stage: a task program to files in ``generated/``."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from highlap_mde.codegen.builtin import DEFAULT_TARGETS, PLAN_TARGETS
from highlap_mde.codegen.engine import Artefact, GenerationResult, plan_writes
from highlap_mde.codegen.registry import target, targets
from highlap_mde.errors import CodegenError, Diagnostic
from highlap_mde.model.resource import ModelSet

__all__ = ["generate", "load_program", "undecomposed_tasks"]


def undecomposed_tasks(program: Any) -> list[Diagnostic]:
    """A located error for each task of ``program`` without skill primitives: the skill
    library could not decompose it and nobody wrote its primitives by hand. A program
    with such a task must not be generated: the step would never run."""
    from highlap_mde.geometry.contacts import ssr_text
    from highlap_mde.model.resource import location

    found = []
    for task in program.tasks:
        if task.primitives:
            continue
        file, line, path = location(task)
        kind = task.type.name if task.type is not None else "Unclassified"
        ssrs = ", ".join(ssr_text(s) for s in task.ssrs) or "none"
        found.append(Diagnostic(
            file, line, "error",
            f"{task.name} ({kind}: {', '.join(c.name for c in task.active)} -> "
            f"{', '.join(c.name for c in task.passive)}; SSRs: {ssrs}) has no skill primitives: the skill library "
            f"cannot decompose it{': ' + task.note if task.note else ''}. Add its primitives by hand in this task "
            f"model (SkillPrimitive elements under the task) and run decompose again, or change the model so "
            f"that the step classifies", path))
    return found


def _refuse_undecomposed(program: Any) -> None:
    problems = undecomposed_tasks(program)
    if problems:
        raise CodegenError(f"{len(problems)} task(s) without skill primitives: nothing was generated",
                           problems[0].file, problems[0].line, diagnostics=problems)


def load_program(path: str | os.PathLike[str]) -> Any:
    """Load a ``*.tasks.xmi`` (its assembly, plan and library resolve beside it)."""
    return ModelSet().load(path, expected="task.TaskProgram")


def generate(program: Any, output: str | os.PathLike[str], names: list[str] | tuple[str, ...] | None = None,
             force: bool = False, source: str | None = None) -> GenerationResult:
    """Generate the targets ``names`` (the defaults when None) for ``program`` (a
    TaskProgram or the path of its ``*.tasks.xmi``) below the folder ``output``.

    Each target writes into ``output/<folder>`` (the program's name; ``metamodel``
    for the class diagram). ``source`` is the model file named in the headers.
    """
    if isinstance(program, str | os.PathLike):
        source = source or Path(program).name
        program = load_program(program)
    if program.eClass.name != "TaskProgram":
        raise CodegenError(f"expected a task.TaskProgram, got {program.eClass.name}")
    if source is None:
        resource = program.eResource
        source = Path(resource.uri.plain).name if resource is not None else f"{program.name}.tasks.xmi"
    _refuse_undecomposed(program)
    chosen = list(names) if names else list(DEFAULT_TARGETS)
    if not names and program.plan is None:
        # the plan's targets have nothing to show for a program without a plan
        chosen = [n for n in chosen if n not in PLAN_TARGETS]
    unknown = [n for n in chosen if n not in targets()]
    if unknown:
        raise CodegenError(f"unknown target(s) {', '.join(unknown)}; the targets are: {', '.join(targets())}")
    by_folder: dict[str, tuple[list[Artefact], list[str]]] = {}
    shared: dict[Any, Any] = {}
    for name in dict.fromkeys(chosen):
        gen = target(name, shared)
        folder = gen.folder(program)
        arts, run = by_folder.setdefault(folder, ([], []))
        arts.extend(gen.artefacts(program, source))
        run.append(name)
    # every folder is checked before the first file is written: a refusal leaves all as they were
    plans = [plan_writes(Path(output) / folder, arts, run, force=force)
             for folder, (arts, run) in sorted(by_folder.items())]
    result = GenerationResult()
    for p in plans:
        result.merge(p.apply())
    return result
