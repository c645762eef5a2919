"""What running a primitive, a task or a program reports, and the statuses it ends with.

Statuses are a :class:`Status` string enum: a status compares equal to its text
(``Status.OK == "ok"``) and is written as that text in JSON, so reports read the
same as before the enum existed. Times in s, forces in N. Meaning of every
status: ``docs/skill-primitives.md`` (Outcome statuses).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from enum import StrEnum
from typing import Any

__all__ = ["Status", "Refusal", "PrimitiveOutcome", "TaskReport", "ProgramReport"]


class Status(StrEnum):
    """How a primitive, a task or a program ended."""

    #: a success term of the goal fired
    OK = "ok"
    #: the start condition is false (the message names the first failing term)
    START = "start"
    #: a failure term of the goal fired (``S_Ep(peg) = no_peg``)
    FAILURE = "failure"
    #: the timer bound ``S_St(move) = TimeOut``
    TIMEOUT = "timeout"
    #: the emergency stop ``S_Sa(emergency) = On``
    EMERGENCY = "emergency"
    #: the force limit ``S_Sf(destroy) = On``
    DESTROY = "destroy"
    #: the search's next offset lies beyond ``searcharea_xy``
    SEARCH_EXHAUSTED = "search exhausted"
    #: the robot refused the command
    ERROR = "error"
    #: a task ran more than ``max_primitive_runs`` primitives
    LIMIT = "limit"
    #: the program cannot run as it is (e.g. a backend lacks a capability it needs)
    NOT_EXECUTABLE = "not_executable"


#: why a command was not carried out: the status it ends the primitive with, and the reason
Refusal = tuple[Status, str]


@dataclass
class PrimitiveOutcome:
    """What one run of a primitive did. ``sim_time`` in s, ``peak_force`` in N;
    ``target`` is the action's argument (frame, tool state, tool or object)."""

    label: str
    action: str
    target: str
    status: Status = Status.OK
    steps: int = 0
    sim_time: float = 0.0
    fired: str = ""
    peak_force: float = 0.0
    message: str = ""

    @property
    def ok(self) -> bool:
        return self.status == Status.OK

    def as_dict(self) -> dict[str, Any]:
        return {**asdict(self), "status": str(self.status)}


@dataclass
class TaskReport:
    """The outcomes of one task, in the order they ran."""

    task: str
    status: Status = Status.OK
    message: str = ""
    outcomes: list[PrimitiveOutcome] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.status == Status.OK

    @property
    def labels(self) -> list[str]:
        return [o.label for o in self.outcomes]

    def stop(self, status: Status, message: str) -> TaskReport:
        """End the task with ``status``; returns the report."""
        self.status, self.message = status, message
        return self

    def as_dict(self) -> dict[str, Any]:
        return {"task": self.task, "ok": self.ok, "status": str(self.status), "message": self.message,
                "primitives": [o.as_dict() for o in self.outcomes]}


@dataclass
class ProgramReport:
    """The reports of a program's tasks; tasks after a failed one do not run."""

    program: str
    tasks: list[TaskReport] = field(default_factory=list)
    not_run: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.not_run and all(t.ok for t in self.tasks)

    def as_dict(self) -> dict[str, Any]:
        return {"program": self.program, "ok": self.ok, "tasks": [t.as_dict() for t in self.tasks],
                "not_run": list(self.not_run)}
