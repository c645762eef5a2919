"""The exception tree: one root, one subclass per stage.

Every error can name its place: the file, the line where the offending XMI
element starts, and the element's path in the model. ``str()`` gives the
gcc-style ``FILE:LINE: error: message [path]`` that editors and CI logs link.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "HighlapError",
    "ModelError",
    "ValidationError",
    "PlanningError",
    "TransformError",
    "CodegenError",
    "SimulationError",
    "Diagnostic",
    "TERMINAL_LIMIT",
    "terminal_lines",
]

#: the most diagnostics printed to a terminal; the rest are counted (``--json`` keeps all)
TERMINAL_LIMIT = 100


@dataclass(frozen=True)
class Diagnostic:
    """One located finding of a validator.

    ``line`` is 0 when the place is a whole file (for example one that does
    not parse); ``path`` is the element's path in the model, e.g.
    ``/components[Sideplate1]/features[Hole1]``.
    """

    file: str
    line: int
    severity: str  # "error" | "warning"
    message: str
    path: str = ""

    def __str__(self) -> str:
        where = f"{self.file}:{self.line}" if self.line else self.file
        tail = f" [{self.path}]" if self.path else ""
        return f"{where}: {self.severity}: {self.message}{tail}"

    def as_dict(self) -> dict[str, object]:
        return {
            "file": self.file,
            "line": self.line,
            "severity": self.severity,
            "message": self.message,
            "path": self.path,
        }


def terminal_lines(diagnostics: list[Diagnostic], limit: int = TERMINAL_LIMIT) -> list[str]:
    """The gcc-style lines of ``diagnostics``, at most ``limit`` of them and then
    ``... and N more`` (the ``--json`` document has all of them)."""
    lines = [str(d) for d in diagnostics[:limit]]
    if len(diagnostics) > limit:
        rest = diagnostics[limit:]
        errors = sum(d.severity == "error" for d in rest)
        lines.append(f"... and {len(rest)} more ({errors} error(s), {len(rest) - errors} warning(s)); "
                     f"--json lists them all")
    return lines


class HighlapError(Exception):
    """The root of every error the tool chain reports to a user."""

    def __init__(
        self,
        message: str,
        file: str | None = None,
        line: int = 0,
        path: str = "",
        diagnostics: list[Diagnostic] | None = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.file = file
        self.line = line
        self.path = path
        self.diagnostics: list[Diagnostic] = list(diagnostics or [])

    def as_diagnostics(self) -> list[Diagnostic]:
        """The error as a list of diagnostics (itself when it carries none)."""
        if self.diagnostics:
            return list(self.diagnostics)
        return [Diagnostic(self.file or "<input>", self.line, "error", self.message, self.path)]

    def __str__(self) -> str:
        if self.diagnostics:
            return "\n".join(str(d) for d in self.diagnostics)
        return str(self.as_diagnostics()[0])


class ModelError(HighlapError):
    """A model file cannot be read, resolved or written."""


class ValidationError(ModelError):
    """A model is structurally or semantically invalid; carries every diagnostic."""


class PlanningError(HighlapError):
    """The assembly planner cannot plan the model (e.g. no feasible sequence)."""


class TransformError(HighlapError):
    """Classification or decomposition failed (e.g. a task without a tool)."""


class CodegenError(HighlapError):
    """A generator cannot write its artefacts (e.g. a hand-edited generated file)."""


class SimulationError(HighlapError):
    """The simulated workcell cannot run a program."""
