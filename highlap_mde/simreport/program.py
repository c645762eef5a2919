"""Import a generated controller package (``highlap generate``'s ``python_controller``
output: ``<name>/__init__.py``, ``controller.py``, one module per task) from its folder.

The package is imported under a private module name of its own, so two programs
of the same name (a fresh generation and the committed one) never share modules,
and its own ``run(robot)`` — with the user's code regions — is what the simulation
executes; nothing re-reads the task model.
"""

from __future__ import annotations

import importlib
import importlib.util
import itertools
import sys
import traceback
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

from highlap_mde.errors import SimulationError
from highlap_mde.runtime.program import TaskSpec
from highlap_mde.runtime.report import ProgramReport
from highlap_mde.runtime.robot import Robot
from highlap_mde.runtime.runner import run_program

__all__ = ["Program", "load_program", "find_program_folder"]

_COUNTER = itertools.count()


@dataclass
class Program:
    """A generated program: its name, folder, tasks in plan order and controller module."""

    name: str
    folder: Path
    tasks: tuple[TaskSpec, ...]
    controller: ModuleType

    def run(self, robot: Robot, task: int | None = None) -> ProgramReport:
        """Run the program's own ``run(robot)``; with ``task`` (1-based) that task alone
        (the robot then starts in that task's start state)."""
        if task is None:
            report: ProgramReport = self.controller.run(robot)
            return report
        return run_program(robot, self.name, (self.tasks[task - 1],))


def find_program_folder(path: Path) -> Path:
    """``path`` itself when it holds a generated program (``controller.py``), else its one
    sub-folder that does (``highlap-out/cranfield/generated`` -> ``.../cranfield``)."""
    if (path / "controller.py").is_file():
        return path
    found = sorted(p.parent for p in path.glob("*/controller.py"))
    if len(found) == 1:
        return found[0]
    if not found:
        raise SimulationError(f"{path} holds no generated controller (no controller.py); "
                              "name a folder written by 'highlap generate' or a *.tasks.xmi", str(path))
    names = ", ".join(p.name for p in found)
    raise SimulationError(f"{path} holds several generated programs ({names}); name one of their folders",
                          str(path))


def load_program(folder: Path) -> Program:
    """Import the program package in ``folder``; an error in it is a located :class:`SimulationError`."""
    folder = folder.resolve()
    init = folder / "__init__.py"
    if not init.is_file() or not (folder / "controller.py").is_file():
        raise SimulationError(f"{folder} is not a generated program package (needs __init__.py and "
                              "controller.py)", str(folder))
    package = f"_highlap_program_{folder.name}_{next(_COUNTER)}"
    spec = importlib.util.spec_from_file_location(package, init, submodule_search_locations=[str(folder)])
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[package] = module
    try:
        spec.loader.exec_module(module)
        controller = importlib.import_module(f"{package}.controller")
    except SyntaxError as exc:
        raise SimulationError(f"the generated program does not compile: {exc.msg}", exc.filename,
                              exc.lineno or 0) from None
    except Exception as exc:
        file, line = _innermost(exc, folder)
        raise SimulationError(f"importing the generated program failed: {type(exc).__name__}: {exc}",
                              file, line) from None
    tasks = getattr(controller, "TASKS", None)
    if not isinstance(tasks, tuple) or not all(isinstance(t, TaskSpec) for t in tasks) \
            or not callable(getattr(controller, "run", None)):
        raise SimulationError("controller.py declares no TASKS tuple of TaskSpec and run(robot); "
                              "regenerate it with 'highlap generate'", str(folder / "controller.py"))
    name = str(getattr(controller, "NAME", folder.name))
    return Program(name, folder, tasks, controller)


def _innermost(exc: BaseException, folder: Path) -> tuple[str, int]:
    """The deepest traceback frame inside the program's folder (where the user's code failed)."""
    where = (str(folder / "controller.py"), 0)
    for entry in traceback.extract_tb(exc.__traceback__):
        if entry.filename.startswith(str(folder)):
            where = (entry.filename, entry.lineno or 0)
    return where
