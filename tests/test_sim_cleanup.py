"""A workcell that is never closed still removes its generated URDF directory once it is
collected (``weakref.finalize``), and ``close`` removes it at once."""

from __future__ import annotations

import gc
import importlib
import sys
from pathlib import Path
from typing import Any

from highlap_mde._resources import data_dir
from highlap_mde.model.resource import load
from highlap_mde.sim import Workcell

ROOT = Path(__file__).resolve().parents[1]


def _tasks() -> tuple[Any, ...]:
    sys.path.insert(0, str(ROOT / "generated"))
    try:
        return tuple(importlib.import_module("cranfield.controller").TASKS)
    finally:
        sys.path.remove(str(ROOT / "generated"))


def test_an_unclosed_workcell_leaves_no_temporary_directory() -> None:
    assembly = load(data_dir("examples") / "cranfield" / "cranfield.assembly.xmi")
    tasks = _tasks()
    cell = Workcell(assembly, tasks)
    made = cell._dir
    assert made.is_dir() and any(made.iterdir())
    del cell
    gc.collect()
    assert not made.exists()
    closed = Workcell(assembly, tasks)
    made = closed._dir
    closed.close()
    assert not made.exists()
    closed.close()  # closing twice is harmless
