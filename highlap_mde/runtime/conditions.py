"""Start and goal conditions as Python expressions over sensor readings.

A comparison is written the way Table II prints it::

    Ip("gripper") == frame("approach_grasp")      # S_Ip(gripper) = approach_grasp
    Ef("gripper") >= param("epsilon")             # S_Ef(gripper) >= epsilon
    Ep("peg") == "interrupt"                      # S_Ep(peg) = interrupt

and combined with :func:`all_of` (the paper's ∧), :func:`any_of` (∨) and
:func:`not_`. The objects are data: the executor evaluates them against the
live readings of a :class:`~highlap_mde.runtime.robot.Robot` and can name the
term that failed (start) or fired (goal). The vocabulary is declared in
:mod:`~highlap_mde.runtime.vocabulary`, its meaning in ``docs/skill-primitives.md``.
"""

from __future__ import annotations

import builtins
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, Protocol

from highlap_mde.runtime.vocabulary import FAILURE_TERMS, OPERATORS, SENSOR_KINDS

__all__ = [
    "Condition",
    "Comparison",
    "AllOf",
    "AnyOf",
    "NotOf",
    "SensorRef",
    "FrameRef",
    "ParamRef",
    "Value",
    "all_of",
    "any_of",
    "not_",
    "frame",
    "param",
    "Ip",
    "Ig",
    "Ef",
    "Ep",
    "St",
    "Sa",
    "Sf",
]


@dataclass(frozen=True)
class FrameRef:
    """A symbolic frame of the task (a pose compared within the tolerances)."""

    name: str

    def __str__(self) -> str:
        return self.name


@dataclass(frozen=True)
class ParamRef:
    """A parameter of the task (a number bound by the decomposition)."""

    name: str

    def __str__(self) -> str:
        return self.name


Value = FrameRef | ParamRef | str | float | int


def frame(name: str) -> FrameRef:
    """The symbolic frame ``name`` of the task."""
    return FrameRef(name)


def param(name: str) -> ParamRef:
    """The parameter ``name`` of the task."""
    return ParamRef(name)


class Evaluator(Protocol):
    """What a condition is evaluated against (the executor's context)."""

    def compare(self, term: Comparison) -> bool: ...


class Condition:
    """The base of the expression tree."""

    def evaluate(self, ctx: Evaluator) -> bool:
        raise NotImplementedError

    def comparisons(self) -> Iterator[Comparison]:
        """Every comparison in the tree, in order."""
        raise NotImplementedError

    def first_failing(self, ctx: Evaluator) -> Condition | None:
        """The first term that makes the condition false (None when it holds)."""
        return None if self.evaluate(ctx) else self

    def fired(self, ctx: Evaluator) -> Condition | None:
        """The term that makes the condition true (None when it does not hold)."""
        return self if self.evaluate(ctx) else None

    def text(self) -> str:
        raise NotImplementedError

    def __str__(self) -> str:
        return self.text()


@dataclass(frozen=True, eq=False)
class Comparison(Condition):
    """``S_<kind>(<property>) <op> <value>``."""

    sensor: SensorRef
    op: str
    value: Value

    def __post_init__(self) -> None:
        if self.op not in OPERATORS:
            raise ValueError(f"unknown operator {self.op!r}; one of {', '.join(OPERATORS)}")

    def evaluate(self, ctx: Evaluator) -> bool:
        return ctx.compare(self)

    def comparisons(self) -> Iterator[Comparison]:
        yield self

    @property
    def is_failure(self) -> bool:
        """Whether this goal term means failure (timer, emergency, destroy, lost part)."""
        return self.op == "eq" and (self.sensor.kind, str(self.value)) in FAILURE_TERMS

    def text(self) -> str:
        value = self.value
        shown = repr(value) if isinstance(value, float) else str(value)
        return f"S_{self.sensor.kind}({self.sensor.property}) {OPERATORS[self.op]} {shown}"


@dataclass(frozen=True, eq=False)
class AllOf(Condition):
    """Conjunction (∧): holds when every operand holds."""

    operands: tuple[Condition, ...]

    def evaluate(self, ctx: Evaluator) -> bool:
        return all(o.evaluate(ctx) for o in self.operands)

    def comparisons(self) -> Iterator[Comparison]:
        for o in self.operands:
            yield from o.comparisons()

    def first_failing(self, ctx: Evaluator) -> Condition | None:
        for o in self.operands:
            failing = o.first_failing(ctx)
            if failing is not None:
                return failing
        return None

    def text(self) -> str:
        return " ∧ ".join(_paren(o) for o in self.operands)


@dataclass(frozen=True, eq=False)
class AnyOf(Condition):
    """Disjunction (∨): holds when one operand holds; the first true one fired."""

    operands: tuple[Condition, ...]

    def evaluate(self, ctx: Evaluator) -> bool:
        return any(o.evaluate(ctx) for o in self.operands)

    def comparisons(self) -> Iterator[Comparison]:
        for o in self.operands:
            yield from o.comparisons()

    def fired(self, ctx: Evaluator) -> Condition | None:
        for o in self.operands:
            term = o.fired(ctx)
            if term is not None:
                return term
        return None

    def text(self) -> str:
        return " ∨ ".join(_paren(o) for o in self.operands)


@dataclass(frozen=True, eq=False)
class NotOf(Condition):
    """Negation (¬)."""

    operand: Condition

    def evaluate(self, ctx: Evaluator) -> bool:
        return not self.operand.evaluate(ctx)

    def comparisons(self) -> Iterator[Comparison]:
        yield from self.operand.comparisons()

    def text(self) -> str:
        return f"¬{_paren(self.operand)}"


def _paren(c: Condition) -> str:
    return f"({c.text()})" if isinstance(c, AllOf | AnyOf) else c.text()


def all_of(*operands: Condition) -> Condition:
    """The conjunction of ``operands`` (one operand is returned as it is)."""
    return operands[0] if len(operands) == 1 else AllOf(tuple(operands))


def any_of(*operands: Condition) -> Condition:
    """The disjunction of ``operands`` (one operand is returned as it is)."""
    return operands[0] if len(operands) == 1 else AnyOf(tuple(operands))


def not_(operand: Condition) -> Condition:
    """The negation of ``operand``."""
    return NotOf(operand)


@dataclass(frozen=True)
class SensorRef:
    """One observable property of a sensor: ``S_<kind>(<property>)``.

    ``property`` may carry the measure suffix ``.z`` (height) or ``.xy`` (lateral
    distance) in the task's hole frame; ``name`` is the declared sensor's name
    (the kind itself by default).
    """

    kind: str
    property: str
    name: str = ""

    def __post_init__(self) -> None:
        if self.kind not in SENSOR_KINDS:
            raise ValueError(f"unknown sensor kind {self.kind!r}; one of {', '.join(SENSOR_KINDS)}")

    @builtins.property
    def sensor_name(self) -> str:
        return self.name or self.kind

    def __eq__(self, value: Any) -> Comparison:  # type: ignore[override]
        return Comparison(self, "eq", value)

    def __ne__(self, value: Any) -> Comparison:  # type: ignore[override]
        return Comparison(self, "ne", value)

    def __lt__(self, value: Any) -> Comparison:
        return Comparison(self, "lt", value)

    def __le__(self, value: Any) -> Comparison:
        return Comparison(self, "le", value)

    def __gt__(self, value: Any) -> Comparison:
        return Comparison(self, "gt", value)

    def __ge__(self, value: Any) -> Comparison:
        return Comparison(self, "ge", value)

    def __hash__(self) -> int:
        return hash((self.kind, self.property, self.name))


def Ip(prop: str, sensor: str = "") -> SensorRef:  # noqa: N802 - the paper's name
    """Internal position sensor: ``gripper``/``TCP`` pose, ``TCP.z``, ``peg_tip.xy``, ..."""
    return SensorRef("Ip", prop, sensor)


def Ig(prop: str = "gripper", sensor: str = "") -> SensorRef:  # noqa: N802
    """Internal gripper sensor: ``on`` (closed) / ``off`` (open)."""
    return SensorRef("Ig", prop, sensor)


def Ef(prop: str = "gripper", sensor: str = "") -> SensorRef:  # noqa: N802
    """External force/torque sensor: contact force magnitude (N) or ``torque`` (N m)."""
    return SensorRef("Ef", prop, sensor)


def Ep(prop: str = "peg", sensor: str = "") -> SensorRef:  # noqa: N802
    """External position sensor between the jaws: ``interrupt`` / ``no_peg``."""
    return SensorRef("Ep", prop, sensor)


def St(prop: str = "move", sensor: str = "") -> SensorRef:  # noqa: N802
    """Timer of the primitive: ``move`` is ``TimeOk`` / ``TimeOut``, ``elapsed`` the time since it started (s)."""
    return SensorRef("St", prop, sensor)


def Sa(prop: str = "emergency", sensor: str = "") -> SensorRef:  # noqa: N802
    """Emergency stop: ``Off`` / ``On``."""
    return SensorRef("Sa", prop, sensor)


def Sf(prop: str = "destroy", sensor: str = "") -> SensorRef:  # noqa: N802
    """Destroy sensor (force limit): ``Off`` / ``On``."""
    return SensorRef("Sf", prop, sensor)
