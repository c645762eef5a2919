"""Skill primitives written by hand: a task the skill library cannot decompose (an
Unclassified step) is completed by the user in the task model, and keeps what they wrote.

The user opens ``<name>.tasks.xmi`` in Eclipse and adds ``SkillPrimitive`` elements
(with the metamodel's own classes: actions, conditions on the program's sensors, the
frames the actions name in ``frames``, thresholds in ``parameters``) to a task. Such a
task is *hand-written*: its ``userPrimitives`` is true, or it is Unclassified and has
primitives (the library never gives an Unclassified task any). Before ``decompose``
replaces the task model, :func:`carry_over` copies the hand-written primitives, frames
and parameters of the previous model into the task of the new plan that joins the same
parts (same active and passive components), and marks it ``userPrimitives``;
:func:`highlap_mde.transform.decompose.decompose` leaves such a task alone. A
hand-written task that no task of the new plan matches is *orphaned*: reported, never
dropped silently (the command keeps the previous file beside the new one).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from highlap_mde.model.metamodel import metamodel

__all__ = ["is_handwritten", "task_key", "carry_over", "CarriedOver", "copy_elements"]


def is_handwritten(task: Any) -> bool:
    """Whether the primitives of ``task`` were written by the user (see the module)."""
    if not task.primitives:
        return False
    return bool(task.userPrimitives) or task.type is None or task.type.name == "Unclassified"


def task_key(task: Any) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """What identifies a task across plans: the names of its active and passive parts."""
    return (tuple(sorted(c.name for c in task.active)), tuple(sorted(c.name for c in task.passive)))


@dataclass
class CarriedOver:
    """What :func:`carry_over` did: the new tasks that got hand-written primitives, and
    the previous hand-written tasks that match no task of the new plan."""

    kept: list[Any] = field(default_factory=list)
    orphaned: list[Any] = field(default_factory=list)


def copy_elements(objs: list[Any], resolve: Any) -> list[Any]:
    """Copies of ``objs`` and everything they contain. A non-containment reference to an
    element inside the copied trees points to its copy (a primitive's successors); any
    other goes through ``resolve(target)`` (None drops it)."""
    memo: dict[int, Any] = {}
    pending: list[tuple[Any, Any, Any]] = []

    def build(src: Any) -> Any:
        dst = src.eClass()
        memo[id(src)] = dst
        for feat in src.eClass.eAllStructuralFeatures():
            if feat.derived:
                continue
            value = src.eGet(feat)
            is_reference = hasattr(feat, "containment")
            if is_reference and feat.containment:
                if feat.many:
                    dst.eGet(feat).extend(build(v) for v in value)
                elif value is not None:
                    dst.eSet(feat, build(value))
            elif is_reference:
                pending.append((dst, feat, value))
            elif feat.many:
                dst.eGet(feat).extend(list(value))
            elif src.eIsSet(feat):
                dst.eSet(feat, value)
        return dst

    tops = [build(obj) for obj in objs]
    for dst, feat, value in pending:
        targets = list(value) if feat.many else [value]
        mapped = [memo.get(id(t)) or resolve(t) for t in targets if t is not None]
        if feat.many:
            dst.eGet(feat).extend(m for m in mapped if m is not None)
        elif mapped and mapped[0] is not None:
            dst.eSet(feat, mapped[0])
    return tops


def _resolver(program: Any) -> Any:
    """Map a reference of the previous model into ``program``: sensors by name (added
    when the program lacks one), components by name; library templates are dropped (a
    hand-written primitive has none)."""
    mm = metamodel()
    sensors = {s.name: s for s in program.sensors}
    components = {c.name: c for c in program.assembly.components} if program.assembly is not None else {}

    def resolve(target: Any) -> Any:
        kind = target.eClass.name
        if kind == "Sensor":
            if target.name not in sensors:
                sensors[target.name] = mm.task.Sensor(name=target.name, kind=target.kind,
                                                      description=target.description)
                program.sensors.append(sensors[target.name])
            return sensors[target.name]
        if kind == "Component":
            return components.get(target.name)
        if kind in ("PrimitiveTemplate", "TaskTemplate"):
            return None
        return target

    return resolve


def carry_over(program: Any, previous: Any | None) -> CarriedOver:
    """Copy the hand-written primitives (with the task's frames and parameters) of the
    task model ``previous`` into the matching tasks of ``program`` (see the module)."""
    result = CarriedOver()
    if previous is None:
        return result
    resolve = _resolver(program)
    by_key = {task_key(t): t for t in program.tasks}
    for old in previous.tasks:
        if not is_handwritten(old):
            continue
        new = by_key.get(task_key(old))
        if new is None:
            result.orphaned.append(old)
            continue
        names = ("frames", "parameters", "primitives")
        # one copy of all three: references between them (successors) map to the copies
        copies = copy_elements([x for n in names for x in old.eGet(n)], resolve)
        for n in names:
            items = new.eGet(n)
            items.clear()
            count = len(old.eGet(n))
            items.extend(copies[:count])
            copies = copies[count:]
        new.userPrimitives = True
        result.kept.append(new)
    return result
