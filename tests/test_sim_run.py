"""The main job: `highlap run` on a shipped example plans, decomposes, generates and then
assembles the whole product on the pybullet workcell (issue: simulation, Done when)."""

from __future__ import annotations

import importlib
import importlib.util
import json
import shutil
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


def test_run_simulates_the_package_generate_wrote_for_a_renamed_model(tmp_path: Path,
                                                                       capsys: pytest.CaptureFixture[str]) -> None:
    """The generated package is named after the product (``put_down``), not after the model
    file (``my_block``): run simulates the package that generate wrote."""
    model = tmp_path / "my_block.assembly.xmi"
    shutil.copyfile(ROOT / "tests" / "models" / "tasks" / "put_down.assembly.xmi", model)
    code = main(["run", str(model), "-o", str(tmp_path / "out"), "--json"])
    doc = json.loads(capsys.readouterr().out)
    sim = doc["stages"][-1]["result"]
    assert code == 0 and sim["ok"], sim.get("failure") or sim
    assert [t["type"] for t in sim["tasks"]] == ["PutDown"]
    assert (tmp_path / "out" / "generated" / "put_down" / "controller.py").is_file()


def test_a_part_laid_out_in_the_supply_area_is_reached(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Without a ``supply`` frame of its own the put_down block gets the supply area's first
    slot, which ``supply.min_distance`` keeps far enough from the arm's base for the IK to
    point the jaws down (nearer, the grasp was refused as out of reach)."""
    text = (ROOT / "tests" / "models" / "tasks" / "put_down.assembly.xmi").read_text(encoding="utf-8")
    lines = [line for line in text.splitlines(keepends=True) if "<supply " not in line]
    assert len(lines) == len(text.splitlines()) - 1
    model = tmp_path / "put_down.assembly.xmi"
    model.write_text("".join(lines), encoding="utf-8")
    code = main(["run", str(model), "-o", str(tmp_path / "out"), "--json"])
    sim = json.loads(capsys.readouterr().out)["stages"][-1]["result"]
    assert code == 0 and sim["ok"], sim.get("failure") or sim
    assert all(p["position_error_mm"] <= 1.0 and not p["dropped"] for p in sim["parts"]), sim["parts"]
