"""What the pybullet tests share: the committed controllers' task specifications and a
client that records every ``reset*`` call (the no-teleport check of the simulation issue)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pybullet_utils.bullet_client import BulletClient

from highlap_mde.simreport import load_program

GENERATED = Path(__file__).resolve().parents[1] / "generated"

__all__ = ["GENERATED", "ResetWatch", "program_tasks"]


def program_tasks(name: str) -> tuple[Any, ...]:
    """The ``TASKS`` of the committed generated program ``generated/<name>``."""
    return load_program(GENERATED / name).tasks


class ResetWatch(BulletClient):  # type: ignore[misc]
    """A pybullet client (DIRECT) that records every reset* call once ``armed`` is set."""

    def __init__(self) -> None:
        import pybullet

        super().__init__(pybullet.DIRECT)
        self.armed = False
        self.resets: list[str] = []

    def __getattr__(self, name: str) -> Any:
        if name.startswith("reset") and self.__dict__.get("armed"):
            self.resets.append(name)
        return super().__getattr__(name)
