"""Feeder noise of the pybullet workcell (``highlap simulate --noise MM,DEG``): each supplied
part starts moved in the supply plane and turned about the vertical within the bounds,
seeded; the grasp the tasks expect stays relative to the nominal supply pose."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from highlap_mde._resources import data_dir
from highlap_mde.model.resource import load
from highlap_mde.sim import Workcell
from highlap_mde.sim.config import load_config
from highlap_mde.simreport import load_program

pytestmark = pytest.mark.slow

PROGRAM = Path(__file__).resolve().parents[1] / "generated" / "cranfield"
ASSEMBLY = load(data_dir("examples") / "cranfield" / "cranfield.assembly.xmi")


def _starts(position: float, angle: float, seed: int) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    config = load_config(None)
    config["feeder"] = {"position": position, "angle": angle}
    with Workcell(ASSEMBLY, load_program(PROGRAM).tasks, config, seed=seed) as cell:
        return {n: (s.start.copy(), s.nominal.copy()) for n, s in cell.states.items()}


def test_the_feeder_moves_supplied_parts_within_its_bounds_seeded() -> None:
    mm, deg = 0.002, math.radians(2.0)
    starts = _starts(mm, deg, seed=3)
    moved = 0
    for name, (start, nominal) in starts.items():
        d = start[:3, 3] - nominal[:3, 3]
        turn = math.acos(max(-1.0, min(1.0, (np.trace(nominal[:3, :3].T @ start[:3, :3]) - 1.0) / 2.0)))
        assert abs(d[0]) <= mm + 1e-12 and abs(d[1]) <= mm + 1e-12 and abs(d[2]) < 1e-12, name
        assert turn <= deg + 1e-9, name
        # only about the vertical: the part still rests flat
        assert np.allclose(start[:3, :3] @ np.array([0, 0, 1.0]), nominal[:3, :3] @ np.array([0, 0, 1.0]))
        moved += float(np.linalg.norm(d)) > 1e-4
    assert moved >= 5, "the supplied parts were moved"
    again = _starts(mm, deg, seed=3)
    assert all(np.allclose(again[n][0], starts[n][0]) for n in starts), "the same seed feeds the same poses"
    assert all(np.allclose(s, n) for s, n in _starts(0.0, 0.0, seed=3).values()), "no noise: nominal poses"
