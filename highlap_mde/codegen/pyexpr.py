"""Model elements as Python source text: frames, values, conditions.

These functions are the jinja filters of the Python targets (registered in
:mod:`highlap_mde.codegen.templates`). Output is deterministic: a float is
rounded to :data:`DECIMALS` decimals (1e-9 m, 1e-9 rad: far below any tolerance
of the runtime) and printed as Python's shortest round-trip ``repr`` of that, so
``-0.07199999999999998`` is written ``-0.072``.
"""

from __future__ import annotations

import re
from typing import Any

from highlap_mde.errors import CodegenError
from highlap_mde.runtime.vocabulary import COMPUTED_FRAMES, PYTHON_OPERATORS, STATE_LITERALS, TOOL_KINDS

__all__ = ["DECIMALS", "pyfloat", "pyframe", "pystr", "pycondition", "slug", "frame_values", "Names", "comment"]


#: the decimals a generated float keeps (metres and radians: 1e-9)
DECIMALS = 9

#: the fields of a runtime ``Frame`` and their defaults, in the constructor's order
_FRAME_FIELDS = (("x", 0.0), ("y", 0.0), ("z", 0.0), ("qw", 1.0), ("qx", 0.0), ("qy", 0.0), ("qz", 0.0))


def pyfloat(value: Any) -> str:
    """A float literal at the precision that means something: ``value`` rounded to
    :data:`DECIMALS` decimals, shortest repr (``-0.0`` printed as ``0.0``)."""
    v = round(float(value), DECIMALS)
    if v == 0.0:
        v = 0.0
    return repr(v)


def frame_values(f: Any) -> tuple[float, ...]:
    """(x, y, z, qw, qx, qy, qz) of a model ``assembly.Frame``."""
    return tuple(float(getattr(f, a)) for a, _ in _FRAME_FIELDS)


def pyframe(f: Any) -> str:
    """``Frame(x=..., qw=...)`` of a model frame with keyword arguments, the
    components at their default (0, or 1 for ``qw``) left out; identity when None."""
    if f is None:
        return "IDENTITY"
    args = [f"{name}={pyfloat(v)}" for (name, default), v in zip(_FRAME_FIELDS, frame_values(f), strict=True)
            if pyfloat(v) != pyfloat(default)]
    return f"Frame({', '.join(args)})"


def pystr(value: Any) -> str:
    """A double-quoted Python string literal."""
    s = str(value).replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
    return f'"{s}"'


def comment(text: Any, indent: int = 0, width: int = 100, first: str = "") -> str:
    """``text`` as ``#`` comment lines wrapped at ``width`` (no trailing newline);
    ``first`` starts the first line, later lines align under the text."""
    import textwrap

    pad = " " * indent
    lines = textwrap.wrap(" ".join(str(text).split()), width=max(20, width - indent - 2 - len(first)))
    if not lines:
        return f"{pad}# {first}".rstrip()
    out = [f"{pad}# {first}{lines[0]}"]
    out.extend(f"{pad}# {' ' * len(first)}{line}" for line in lines[1:])
    return "\n".join(out)


def slug(value: Any) -> str:
    """A lower-case Python identifier from a name (``RT_2 Spacer1`` -> ``rt_2_spacer1``)."""
    s = re.sub(r"[^0-9a-zA-Z]+", "_", str(value)).strip("_").lower()
    return s if s and not s[0].isdigit() else f"_{s}"


class Names:
    """The frame and parameter names of a task, to resolve a comparison's value."""

    def __init__(self, frames: set[str], parameters: set[str]) -> None:
        self.frames = frames
        self.parameters = parameters


def _value(value: str, names: Names, where: Any) -> str:
    if value in STATE_LITERALS or value in TOOL_KINDS:
        return pystr(value)
    if value in names.frames or value in COMPUTED_FRAMES:
        return f"frame({pystr(value)})"
    if value in names.parameters:
        return f"param({pystr(value)})"
    try:
        return pyfloat(float(value))
    except ValueError:
        from highlap_mde.model.resource import location

        file, line, path = location(where)
        raise CodegenError(f"the value '{value}' is neither a state, a frame nor a parameter of the task, "
                           "nor a number; bind it in the task or fix the condition", file, line, path) from None


def pycondition(cond: Any, names: Names, indent: int = 4) -> str:
    """A model ``task.Condition`` as a runtime expression (``all_of(...)`` over
    comparisons such as ``Ef("gripper") >= param("epsilon")``), one term per line."""
    pad = " " * indent
    kind = cond.eClass.name
    if kind == "Comparison":
        sensor = cond.sensor
        if sensor is None:
            from highlap_mde.model.resource import location

            file, line, path = location(cond)
            raise CodegenError("a comparison names no sensor; set its sensor", file, line, path)
        skind = sensor.kind.name
        extra = "" if sensor.name == skind else f", sensor={pystr(sensor.name)}"
        op = cond.operator.name if cond.operator is not None else "eq"
        return f"{skind}({pystr(cond.property)}{extra}) {PYTHON_OPERATORS[op]} {_value(str(cond.value), names, cond)}"
    if kind in ("And", "Or"):
        fn = "all_of" if kind == "And" else "any_of"
        inner = ",\n".join(pad + "    " + pycondition(o, names, indent + 4) for o in cond.operands)
        return f"{fn}(\n{inner},\n{pad})"
    if kind == "Not":
        return f"not_({pycondition(cond.operand, names, indent)})"
    raise CodegenError(f"unknown condition class {kind}")
