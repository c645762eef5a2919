"""The skill library: the a-priori designed decomposition of each task type (§IV-B).

The library is a model (``generators/skill_library.xmi``, conforming to
``metamodel/task.ecore``) that a user edits in Eclipse to change how a task
type is decomposed ("skill primitive morphing"); nothing of its content lives in
Python. :func:`load_library` reads it and checks what the decomposition relies
on: one template per task type, every comparison naming a sensor of the library.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from highlap_mde._resources import data_dir
from highlap_mde.errors import Diagnostic, TransformError
from highlap_mde.model.resource import ModelSet, location
from highlap_mde.transform.expressions import comparisons

__all__ = ["load_library", "default_library_path", "template_for", "library_parameters", "LIBRARY_FILE",
           "LOCATE_LABEL", "PAPER_VALUES", "write_library_without_locate"]

LIBRARY_FILE = "skill_library.xmi"
#: the label of the primitive the shipped library adds before each grasp (LocateObject)
LOCATE_LABEL = "Locate part"
#: the shipped library's readings of Table II's values where the printed one fails under
#: noise, and the printed value the paper's library has there
PAPER_VALUES = {"entered_z": "hole_topz"}


def default_library_path() -> Path:
    """The library shipped with the package (``generators/skill_library.xmi``)."""
    return data_dir("generators") / LIBRARY_FILE


def write_library_without_locate(target: str | os.PathLike[str], source: str | os.PathLike[str] | None = None) -> Path:
    """Write ``source`` (the shipped library) without its ``Locate part`` primitives and with
    Table II's printed values where it reads others (:data:`PAPER_VALUES`: *Inserting peg*
    starts at ``peg_tip.z < hole_topz``, not ``< entered_z``) to ``target``: the library as
    the paper gives it, which grasps where the model says the part is (the edits a user
    would undo in Eclipse; used to compare both under noise)."""
    from lxml import etree

    tree = etree.parse(str(source or default_library_path()))
    for element in tree.iter("primitives"):
        if element.get("label") == LOCATE_LABEL:
            element.getparent().remove(element)
    for element in tree.iter("operands"):
        if element.get("value") in PAPER_VALUES:
            element.set("value", PAPER_VALUES[element.get("value")])
    for element in tree.iter("parameters"):
        if element.get("name") in PAPER_VALUES:
            element.getparent().remove(element)
    out = Path(target)
    tree.write(str(out), xml_declaration=True, encoding="UTF-8")
    return out


def load_library(path: str | os.PathLike[str] | None = None, models: ModelSet | None = None) -> Any:
    """Load and check a skill library (the shipped one when ``path`` is None).

    Raises :class:`TransformError` with located diagnostics when two templates
    claim one task type or a primitive refers to a sensor outside the library.
    """
    models = models or ModelSet()
    lib = models.load(path or default_library_path(), expected="task.SkillLibrary")
    diagnostics: list[Diagnostic] = []
    seen: dict[str, Any] = {}
    sensors = set(id(s) for s in lib.sensors)
    for template in lib.templates:
        key = template.taskType.name
        if key in seen:
            file, line, mpath = location(template)
            diagnostics.append(Diagnostic(file, line, "error",
                                          f"a second template for the task type {key}; keep one", mpath))
        seen[key] = template
        for prim in template.primitives:
            used = list(prim.sensors) + [c.sensor for cond in (prim.start, prim.goal)
                                         for c in comparisons(cond)]
            for sensor in used:
                if sensor is None or id(sensor) not in sensors:
                    file, line, mpath = location(prim)
                    diagnostics.append(Diagnostic(
                        file, line, "error",
                        f"primitive '{prim.label}' uses a sensor that is not one of the library's sensors", mpath))
                    break
            listed = set(id(s) for s in prim.sensors)
            unlisted = sorted({c.sensor.name for cond in (prim.start, prim.goal) for c in comparisons(cond)
                               if c.sensor is not None and id(c.sensor) not in listed})
            if unlisted:
                # the S column of Table II lists every sensor a primitive's conditions read
                file, line, mpath = location(prim)
                diagnostics.append(Diagnostic(
                    file, line, "error",
                    f"primitive '{prim.label}' reads the sensor(s) {', '.join(unlisted)} in its conditions but "
                    f"does not list them in its sensors; add them", mpath))
    if diagnostics:
        first = diagnostics[0]
        raise TransformError(first.message, first.file, first.line, first.path, diagnostics=diagnostics)
    return lib


def template_for(library: Any, task_type: Any) -> Any | None:
    """The library's template of a task type (a ``task.TaskType`` literal or its name)."""
    name = task_type if isinstance(task_type, str) else task_type.name
    return next((t for t in library.templates if t.taskType.name == name), None)


def library_parameters(library: Any) -> dict[str, Any]:
    """Name -> default ``Parameter`` of the library, in file order."""
    return {p.name: p for p in library.parameters}
