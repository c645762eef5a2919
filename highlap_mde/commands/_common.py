"""What the subcommands share."""

from __future__ import annotations

import os
from pathlib import Path

from highlap_mde.cli import Outcome

__all__ = ["not_built", "NOT_BUILT", "model_name", "output_dir", "DEFAULT_OUTPUT"]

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


def output_dir(model: str | os.PathLike[str], option: str | None) -> Path:
    """The folder given with -o, else ``./highlap-out/<name>/``."""
    return Path(option) if option else DEFAULT_OUTPUT / model_name(model)

NOT_BUILT = "is not built yet"


def not_built(stage: str) -> Outcome:
    """The outcome of a stage that does not exist yet: exit 1 and a clear message."""
    message = f"the stage '{stage}' {NOT_BUILT}"
    return Outcome({"ok": False, "error": message, "diagnostics": [], "built": False},
                   f"highlap {stage}: {message}", 1)
