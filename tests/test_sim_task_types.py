"""Every robot task type runs on the pybullet workcell, not only insertion (issue: simulation,
point 9). Each small assembly of tests/models/tasks is planned, classified, decomposed and
generated as ``highlap run`` does; the generated controller package then runs unchanged on
the workcell, whose client fails the test on any ``reset*`` call once the program runs."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from sim_support import ResetWatch

from highlap_mde.cli import main
from highlap_mde.model.resource import ModelSet
from highlap_mde.simreport import SimulationSettings, load_program, simulate

pytestmark = [pytest.mark.slow]

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "tests" / "models" / "tasks"


def _generated(name: str, out: Path, capsys: pytest.CaptureFixture[str]) -> Path:
    """Plan, classify, decompose and generate ``name`` as ``highlap run`` does; the package folder."""
    assert main(["run", str(MODELS / f"{name}.assembly.xmi"), "-o", str(out), "--no-simulate", "--json"]) == 0
    capsys.readouterr()
    return out / "generated" / name


def simulated(name: str, out: Path, capsys: pytest.CaptureFixture[str],
              measure: Any = None) -> tuple[dict[str, Any], Any]:
    """The report document of the generated program of ``name`` run on the workcell and the
    workcell's statistics; ``measure(cell)``, when given, runs on the workcell after the program
    and its result is returned in the statistics as ``measured``."""
    from highlap_mde.commands.simulate import _Parts
    from highlap_mde.sim import Workcell

    program = load_program(_generated(name, out, capsys))
    assembly = ModelSet().load(MODELS / f"{name}.assembly.xmi", expected="assembly.Assembly")
    client = ResetWatch()
    cell = Workcell(assembly, program.tasks, client=client)
    try:
        client.armed = True
        doc = simulate(program, cell, _Parts(cell), out / "sim",
                       SimulationSettings(plots=False, keyframes=False)).document
        assert client.resets == [], "a pose or velocity was set while the program ran"
        stats: dict[str, Any] = dict(cell.statistics())
        if measure is not None:
            stats["measured"] = measure(cell)
    finally:
        cell.close()
    print(json.dumps({"tasks": [{k: t[k] for k in ("name", "type", "ok", "sim_seconds", "peak_force")}
                                for t in doc["tasks"]], "parts": doc["parts"],
                      "deepest_contact_mm": -1000.0 * stats["deepest_contact"]}))
    return doc, stats


def _assert_assembled(doc: dict[str, Any], task_type: str) -> None:
    assert doc["ok"], doc["failure"]
    assert [t["type"] for t in doc["tasks"]] == [task_type]
    assert all(t["ok"] for t in doc["tasks"])
    for part in doc["parts"]:
        assert part["in_place"] and not part["dropped"], part
        assert part["position_error_mm"] <= 1.0 and part["angle_error_deg"] <= 1.0, part
    assert 0.0 < max(t["peak_force"] for t in doc["tasks"]) < 100.0  # the tasks' destroy limit


@pytest.mark.parametrize("name, task_type", [
    ("put_down", "PutDown"),
    ("corner", "Alignment"),
    ("two_pegs", "PegInHoleN"),
])
def test_each_task_type_assembles_its_small_product(name: str, task_type: str, tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    doc, stats = simulated(name, tmp_path, capsys)
    _assert_assembled(doc, task_type)
    assert stats["deepest_contact"] > -1e-4


def _screwed(cell: Any) -> dict[str, Any]:
    nut = cell.nuts[0]
    advance, turn = nut.advance()
    driver = cell.driver
    return {"engaged": nut.engaged, "advance": advance, "turn": turn, "pitch": nut.thread.pitch,
            "driver_mounted": driver.mounted, "driver_home_mm": 1000.0 * float(
                np.linalg.norm(driver.base_pose()[:3, 3] - driver.dock[:3, 3])),
            "screw_on_bit": driver.bit_hold is not None, "tool": cell.tool}


def test_screwing_mounts_the_driver_and_turns_the_screw_home(tmp_path: Path,
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    """Screwing: ChangeTool fetches the model's screw driver from its station with the jaws,
    the bit picks the screw, the thread engages in the hole, the spindle turns the screw home
    under the axial force until the driver's reaction torque reaches screw_torque, and the
    driver goes back to its station."""
    doc, stats = simulated("screw", tmp_path, capsys, _screwed)
    _assert_assembled(doc, "Screwing")
    prims = {p["label"]: p for p in doc["tasks"][0]["primitives"]}
    assert prims["Change to screw driver"]["condition"] == "S_Ig(tool) = screw_driver"
    assert prims["Screwing"]["condition"].startswith("S_Ef(torque) ≥ screw_torque")
    assert prims["Change back to gripper"]["condition"] == "S_Ig(tool) = jaw_gripper"
    m = stats["measured"]
    print(m)
    # the thread carried the screw: it advanced through the 10 mm plate at the pitch
    assert m["engaged"] and 0.009 < m["advance"] < 0.011
    assert m["advance"] == pytest.approx(m["pitch"] * m["turn"] / (2.0 * np.pi), abs=2e-4)
    # the driver is back in its station, the jaws empty, the screw left in the thread
    assert not m["driver_mounted"] and m["driver_home_mm"] < 2.0 and not m["screw_on_bit"]
    assert m["tool"] == "jaw_gripper_1"
