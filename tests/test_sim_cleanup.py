"""A workcell that is never closed still removes its generated URDF directory once it is
collected (``weakref.finalize``), and ``close`` removes it at once."""

from __future__ import annotations

import gc

from sim_support import program_tasks

from highlap_mde._resources import data_dir
from highlap_mde.model.resource import load
from highlap_mde.sim import Workcell


def test_an_unclosed_workcell_leaves_no_temporary_directory() -> None:
    assembly = load(data_dir("examples") / "cranfield" / "cranfield.assembly.xmi")
    tasks = program_tasks("cranfield")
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
