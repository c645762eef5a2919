"""The main job: `highlap run` on a shipped example plans, decomposes, generates and then
assembles the whole product on the pybullet workcell (issue: simulation, Done when)."""

from __future__ import annotations

import importlib
import importlib.util
import json
from pathlib import Path

import pytest

from highlap_mde.cli import main

ROOT = Path(__file__).resolve().parents[1]

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(importlib.util.find_spec("highlap_mde.sim") is None
                       or not getattr(importlib.import_module("highlap_mde.sim"), "ASSEMBLES_PROGRAMS", True),
                       reason="the pybullet workcell (highlap_mde.sim) is not built or does not yet assemble "
                              "whole programs (highlap_mde.sim.ASSEMBLES_PROGRAMS)"),
]


@pytest.mark.parametrize("name, tasks", [("cranfield", 9), ("motor", 3)])
def test_highlap_run_assembles_the_product(name: str, tasks: int, tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    example = ROOT / "examples" / name / f"{name}.assembly.xmi"
    code = main(["run", str(example), "-o", str(tmp_path), "--json"])
    doc = json.loads(capsys.readouterr().out)
    stage = doc["stages"][-1]
    assert stage["stage"] == "simulate"
    sim = stage["result"]
    assert code == 0 and sim["ok"], sim["failure"]
    assert [t["ok"] for t in sim["tasks"]] == [True] * tasks
    assert sim["parts"], "the workcell measured the parts"
    for part in sim["parts"]:
        assert part["in_place"] and not part["dropped"], part
        assert part["position_error_mm"] <= 1.0 and part["angle_error_deg"] <= 1.0, part
    assert 0.0 < sim["peak_force"] < 100.0  # the destroy limit of the tasks
    out = tmp_path / "sim"
    assert (out / "report.json").is_file() and (out / "report.html").is_file()
    assert (out / f"{name}.gif").stat().st_size > 0
    for task in sim["tasks"]:
        assert (out / task["plot"]).stat().st_size > 0 and (out / task["keyframe"]).stat().st_size > 0
