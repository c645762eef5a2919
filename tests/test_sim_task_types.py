"""Every robot task type runs on the pybullet workcell, not only insertion (issue: simulation,
point 9). Each small assembly of tests/models/tasks is planned, classified, decomposed and
generated as ``highlap run`` does; the generated controller package then runs unchanged on
the workcell, whose client fails the test on any ``reset*`` call once the program runs."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from pybullet_utils.bullet_client import BulletClient

from highlap_mde.cli import main
from highlap_mde.model.resource import ModelSet
from highlap_mde.simreport import SimulationSettings, load_program, simulate

pytestmark = [pytest.mark.slow]

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "tests" / "models" / "tasks"


class _Watch(BulletClient):  # type: ignore[misc]
    """A pybullet client that records every reset* call once armed."""

    def __init__(self) -> None:
        import pybullet

        super().__init__(pybullet.DIRECT)
        self.armed = False
        self.resets: list[str] = []

    def __getattr__(self, name: str) -> Any:
        if name.startswith("reset") and self.__dict__.get("armed"):
            self.resets.append(name)
        return super().__getattr__(name)


def _generated(name: str, out: Path, capsys: pytest.CaptureFixture[str]) -> Path:
    """Plan, classify, decompose and generate ``name`` as ``highlap run`` does; the package folder."""
    assert main(["run", str(MODELS / f"{name}.assembly.xmi"), "-o", str(out), "--no-simulate", "--json"]) == 0
    capsys.readouterr()
    return out / "generated" / name


def simulated(name: str, out: Path, capsys: pytest.CaptureFixture[str]) -> tuple[dict[str, Any], Any]:
    """The report document of the generated program of ``name`` run on the workcell, and the workcell."""
    from highlap_mde.commands.simulate import _Parts
    from highlap_mde.sim import Workcell

    program = load_program(_generated(name, out, capsys))
    assembly = ModelSet().load(MODELS / f"{name}.assembly.xmi", expected="assembly.Assembly")
    client = _Watch()
    cell = Workcell(assembly, program.tasks, client=client)
    try:
        client.armed = True
        doc = simulate(program, cell, _Parts(cell), out / "sim",
                       SimulationSettings(plots=False, keyframes=False)).document
        assert client.resets == [], "a pose or velocity was set while the program ran"
        stats = cell.statistics()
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
    ("two_pegs", "PegInHoleN"),
])
def test_each_task_type_assembles_its_small_product(name: str, task_type: str, tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    doc, stats = simulated(name, tmp_path, capsys)
    _assert_assembled(doc, task_type)
    assert stats["deepest_contact"] > -1e-4
