"""Start and goal conditions as readable text, the way Table II prints them.

A condition of the task metamodel (``And``, ``Or``, ``Not``, ``Comparison``) is
rendered as ``S_Ip(gripper) = init ∧ S_Ig(gripper) = off``; :func:`parse` reads
that text back (ASCII spellings ``and``/``or``/``not``, ``&``/``|``/``!``, ``!=``,
``<=``, ``>=`` and a missing ``S_`` prefix are accepted), so the skill library can
be written and checked in the notation of the paper. The vocabulary is in
``docs/skill-primitives.md``.

>>> from highlap_mde.model.metamodel import metamodel
>>> mm = metamodel()
>>> sensors = {k: mm.task.Sensor(name=k, kind=mm.task.SensorKind.getEEnumLiteral(k)) for k in ("Ip", "Ig")}
>>> render(parse("Ip(gripper) = init and Ig(gripper) = off", sensors))
'S_Ip(gripper) = init ∧ S_Ig(gripper) = off'
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator, Mapping
from typing import Any

from highlap_mde.model.metamodel import metamodel
from highlap_mde.runtime.vocabulary import OPERATORS, PYTHON_OPERATORS, SENSOR_KINDS

__all__ = ["render", "parse", "comparisons", "map_values", "copy_condition", "ExpressionError"]

#: every accepted spelling of an operator (Table II's symbols and Python's) -> its literal
_SPELLINGS = {symbol: op for table in (OPERATORS, PYTHON_OPERATORS) for op, symbol in table.items()}
_AND, _OR, _NOT = "∧", "∨", "¬"

_TOKEN = re.compile(r"""
    \s*(?:
      (?P<lpar>\() | (?P<rpar>\)) |
      (?P<and>∧|&&?|\band\b) | (?P<or>∨|\|\|?|\bor\b) | (?P<not>¬|!(?!=)|\bnot\b) |
      (?P<cmp>S_(?P<s1>\w+)\((?P<p1>[^()]*)\)|(?P<s2>KINDS)\((?P<p2>[^()]*)\))
        \s*(?P<op>==|!=|<=|>=|=|≠|≤|≥|<|>)\s*(?P<value>[^\s()∧∨¬&|]+)
    )""".replace("KINDS", "|".join(SENSOR_KINDS)), re.VERBOSE)


class ExpressionError(ValueError):
    """A condition text that does not parse; ``position`` is the character offset."""

    def __init__(self, message: str, text: str, position: int) -> None:
        super().__init__(f"{message} at character {position + 1} of {text!r}")
        self.text = text
        self.position = position


def _name(obj: Any) -> str:
    return str(obj.name if hasattr(obj, "name") else obj)


def render(condition: Any) -> str:
    """The condition as Table II text; an absent condition renders as ``""``.

    ``And`` joins with ``∧``, ``Or`` with ``∨``, ``Not`` prefixes ``¬``; an operand
    that is itself a compound is parenthesised, so the text parses back to the
    same tree.
    """
    if condition is None:
        return ""
    kind = condition.eClass.name
    if kind == "Comparison":
        sensor = condition.sensor.name if condition.sensor is not None else "?"
        op = OPERATORS[_name(condition.operator) if condition.operator is not None else "eq"]
        return f"S_{sensor}({condition.property}) {op} {condition.value}"
    if kind == "Not":
        return f"{_NOT}({render(condition.operand)})"
    joiner = f" {_AND} " if kind == "And" else f" {_OR} "
    return joiner.join(_paren(o) for o in condition.operands)


def _paren(condition: Any) -> str:
    text = render(condition)
    if condition.eClass.name in ("And", "Or"):
        return f"({text})"
    return text


def comparisons(condition: Any) -> Iterator[Any]:
    """Every ``Comparison`` of a condition tree, in order."""
    if condition is None:
        return
    kind = condition.eClass.name
    if kind == "Comparison":
        yield condition
    elif kind == "Not":
        yield from comparisons(condition.operand)
    else:
        for o in condition.operands:
            yield from comparisons(o)


def copy_condition(condition: Any, sensor_map: Callable[[Any], Any],
                   value_map: Callable[[str], str] | None = None) -> Any:
    """A deep copy of a condition tree with its sensors mapped (``sensor_map``) and,
    when given, the values of its comparisons rewritten by ``value_map``."""
    if condition is None:
        return None
    mm = metamodel()
    kind = condition.eClass.name
    if kind == "Comparison":
        value = condition.value if value_map is None else value_map(condition.value)
        return mm.task.Comparison(sensor=sensor_map(condition.sensor), property=condition.property,
                                  operator=condition.operator, value=value)
    if kind == "Not":
        return mm.task.Not(operand=copy_condition(condition.operand, sensor_map, value_map))
    cls = mm.task.And if kind == "And" else mm.task.Or
    node = cls()
    for o in condition.operands:
        node.operands.append(copy_condition(o, sensor_map, value_map))
    return node


def map_values(condition: Any, fn: Callable[[str], str]) -> None:
    """Rewrite, in place, the value of every comparison of a condition."""
    for c in comparisons(condition):
        c.value = fn(c.value)


def parse(text: str, sensors: Mapping[str, Any]) -> Any:
    """Parse Table II text into a condition tree whose comparisons refer to
    ``sensors`` (sensor name -> ``task.Sensor``). ``∧`` binds tighter than ``∨``."""
    tokens = list(_tokens(text))
    pos = 0
    mm = metamodel()

    def peek() -> tuple[str, Any, int] | None:
        return tokens[pos] if pos < len(tokens) else None

    def take(kind: str) -> tuple[str, Any, int]:
        nonlocal pos
        tok = peek()
        if tok is None or tok[0] != kind:
            where = tok[2] if tok is not None else len(text)
            raise ExpressionError(f"expected {kind}", text, where)
        pos += 1
        return tok

    def disjunction() -> Any:
        items = [conjunction()]
        while (tok := peek()) is not None and tok[0] == "or":
            take("or")
            items.append(conjunction())
        return items[0] if len(items) == 1 else _node(mm.task.Or, items)

    def conjunction() -> Any:
        items = [unary()]
        while (tok := peek()) is not None and tok[0] == "and":
            take("and")
            items.append(unary())
        return items[0] if len(items) == 1 else _node(mm.task.And, items)

    def unary() -> Any:
        tok = peek()
        if tok is None:
            raise ExpressionError("expected a comparison", text, len(text))
        if tok[0] == "not":
            take("not")
            return mm.task.Not(operand=unary())
        if tok[0] == "lpar":
            take("lpar")
            inner = disjunction()
            take("rpar")
            return inner
        _, (sensor, prop, op, value), where = take("cmp")
        if sensor not in sensors:
            raise ExpressionError(f"unknown sensor {sensor!r} (one of {', '.join(sensors)})", text, where)
        return mm.task.Comparison(sensor=sensors[sensor], property=prop.strip(),
                                  operator=mm.task.ComparisonOperator.getEEnumLiteral(_SPELLINGS[op]),
                                  value=value)

    result = disjunction()
    if pos != len(tokens):
        raise ExpressionError("unexpected text", text, tokens[pos][2])
    return result


def _node(cls: Any, items: list[Any]) -> Any:
    node = cls()
    for item in items:
        node.operands.append(item)
    return node


def _tokens(text: str) -> Iterator[tuple[str, Any, int]]:
    pos = 0
    while pos < len(text):
        if text[pos:].strip() == "":
            return
        m = _TOKEN.match(text, pos)
        if m is None:
            start = pos + len(text[pos:]) - len(text[pos:].lstrip())
            raise ExpressionError("cannot read", text, start)
        start = m.start() + len(m.group(0)) - len(m.group(0).lstrip())
        kind = m.lastgroup if m.group("cmp") is None else "cmp"
        if kind == "cmp":
            sensor = m.group("s1") or m.group("s2")
            prop = m.group("p1") if m.group("s1") else m.group("p2")
            yield "cmp", (sensor, prop, m.group("op"), m.group("value")), start
        else:
            for k in ("lpar", "rpar", "and", "or", "not"):
                if m.group(k) is not None:
                    yield k, None, start
                    break
        pos = m.end()
