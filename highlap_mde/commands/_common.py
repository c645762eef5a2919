"""What the subcommands share: their outcome, their log, usage errors, the output folder."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from highlap_mde.errors import Diagnostic

__all__ = ["Outcome", "Log", "UsageError", "Command", "model_name", "output_dir",
           "DEFAULT_OUTPUT", "add_plan_arguments"]


class UsageError(Exception):
    """Bad usage found after parsing (e.g. an unknown target name): exit 2, like argparse."""


@dataclass
class Outcome:
    """What a command returns: its JSON document, its human text, its exit code."""

    document: dict[str, Any]
    text: str = ""
    code: int = 0
    diagnostics: list[Diagnostic] = field(default_factory=list)


class Log:
    """Progress and messages on stderr (never on stdout, which belongs to ``--json``)."""

    def __init__(self, quiet: bool = False) -> None:
        self.quiet = quiet

    def __call__(self, message: str) -> None:
        if not self.quiet:
            print(message, file=sys.stderr, flush=True)


#: what each command module exposes as ``COMMAND``: (name, help, add_arguments(parser), run(args, log))
Command = tuple[str, str, Callable[[argparse.ArgumentParser], None], Callable[[argparse.Namespace, Log], Outcome]]

#: where the stages write when no -o DIR is given: ./highlap-out/<name>/
DEFAULT_OUTPUT = Path("highlap-out")

_SUFFIXES = (".assembly.xmi", ".andor.xmi", ".tasks.xmi", ".xmi")


def model_name(path: str | os.PathLike[str]) -> str:
    """``examples/cranfield/cranfield.assembly.xmi`` -> ``cranfield``."""
    name = Path(path).name
    for suffix in _SUFFIXES:
        if name.endswith(suffix):
            return name[: -len(suffix)]
    return Path(path).stem


def add_plan_arguments(parser: argparse.ArgumentParser, output_help: str) -> None:
    """MODEL and -o DIR of the commands that start from a plan (classify, decompose)."""
    parser.add_argument("model", metavar="MODEL",
                        help="an assembly model (*.assembly.xmi: planned first) or a saved plan (*.andor.xmi)")
    parser.add_argument("-o", "--output", metavar="DIR", help=output_help)


def output_dir(model: str | os.PathLike[str], option: str | None) -> Path:
    """The folder given with -o, else ``./highlap-out/<name>/``."""
    return Path(option) if option else DEFAULT_OUTPUT / model_name(model)
