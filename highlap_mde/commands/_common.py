"""What the subcommands share."""

from __future__ import annotations

from highlap_mde.cli import Outcome

__all__ = ["not_built", "NOT_BUILT"]

NOT_BUILT = "is not built yet"


def not_built(stage: str) -> Outcome:
    """The outcome of a stage that does not exist yet: exit 1 and a clear message."""
    message = f"the stage '{stage}' {NOT_BUILT}"
    return Outcome({"ok": False, "error": message, "diagnostics": [], "built": False},
                   f"highlap {stage}: {message}", 1)
