"""Injected faults on the pybullet workcell end the program with the matching status,
within one control step of the condition, without an exception, and the report names
the primitive that stopped (issue: simulation, point 8). Each runs Cranfield's RT_2
(Spacer1 into Sideplate1) alone from its start state."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import pytest

from highlap_mde.runtime import Readings, TaskSpec
from highlap_mde.simreport import Program, SimulationSettings, load_program, simulate

pytestmark = [
    pytest.mark.slow,
]

ROOT = Path(__file__).resolve().parents[1]
PROGRAM = ROOT / "generated" / "cranfield"
TASK = 2
SETTINGS = SimulationSettings(task=TASK, plots=False, keyframes=False)


def _workcell(program: Program) -> tuple[Any, Any]:
    from highlap_mde.commands.simulate import make_backend

    return make_backend(PROGRAM, program, SETTINGS, None, None, False)


def _run(program: Program, robot: Any, scene: Any, out: Path) -> dict[str, Any]:
    try:
        return simulate(program, robot, scene, out, SETTINGS).document
    finally:
        robot.close()


def test_a_part_missing_from_its_supply_is_not_located(tmp_path: Path) -> None:
    program = load_program(PROGRAM)
    cell, scene = _workcell(program)
    # set-up: the feeder delivered nothing; the part lies far off the table, out of the camera's view
    cell.p.resetBasePositionAndOrientation(cell.states["Spacer1"].body, [3.0, 3.0, -1.0], [0.0, 0.0, 0.0, 1.0])
    doc = _run(program, cell, scene, tmp_path)
    assert doc["ok"] is False
    assert doc["failure"]["task"] == "RT_2" and doc["failure"]["primitive"] == "Locate part"
    assert doc["failure"]["status"] == "failure" and "Spacer1 not found" in doc["failure"]["message"]
    # nothing moved toward the missing part: the arm stopped before its first transfer
    assert [p["label"] for p in doc["tasks"][0]["primitives"]][-1] == "Locate part"


def test_a_blocked_hole_exhausts_the_search(tmp_path: Path) -> None:
    program = load_program(PROGRAM)
    task: TaskSpec = program.tasks[TASK - 1]
    step = task.parameters["search_step"]
    # a search area of two steps keeps the test short; the search itself is the generated one
    small = dataclasses.replace(task, parameters={**task.parameters, "searcharea_xy": 2 * step})
    program = dataclasses.replace(program, tasks=(*program.tasks[:TASK - 1], small, *program.tasks[TASK:]))
    cell, scene = _workcell(program)
    p = cell.p
    # set-up: an extra body, a disc 1 mm thick and 7 mm in radius, covers the hole's entry
    hole = task.frames["hole"]
    entry = (hole @ task.tip).position
    disc = p.createCollisionShape(p.GEOM_CYLINDER, radius=0.007, height=0.001)
    body = p.createMultiBody(0.0, disc, -1, [entry[0], entry[1], entry[2] + 0.0007])
    p.changeDynamics(body, -1, collisionMargin=0.0001)
    doc = _run(program, cell, scene, tmp_path)
    failure = doc["failure"]
    assert failure["task"] == "RT_2" and failure["status"] in ("search exhausted", "destroy"), failure
    assert failure["primitive"].startswith("Transfer depart hole to approach hole-next")
    assert doc["tasks"][0]["search_steps"] >= 8


class _EmergencyStop:
    """The workcell with its emergency input wired to a button pressed after ``after`` control steps."""

    def __init__(self, cell: Any, after: int) -> None:
        self.cell = cell
        self.after = after
        self.steps = 0

    def __getattr__(self, name: str) -> Any:
        return getattr(self.cell, name)

    def step(self) -> None:
        self.cell.step()
        self.steps += 1

    def read(self) -> Readings:
        readings: Readings = self.cell.read()
        return dataclasses.replace(readings, emergency=True) if self.steps >= self.after else readings

    def close(self) -> None:
        self.cell.close()


def test_an_emergency_mid_task_stops_it_in_the_same_control_step(tmp_path: Path) -> None:
    program = load_program(PROGRAM)
    cell, scene = _workcell(program)
    robot = _EmergencyStop(cell, after=1200)  # during the transfer to the hole
    doc = _run(program, robot, scene, tmp_path)
    failure = doc["failure"]
    assert failure["status"] == "emergency" and failure["condition"] == "S_Sa(emergency) = On"
    primitives = doc["tasks"][0]["primitives"]
    assert primitives[-1]["label"] == failure["primitive"] and failure["primitive"] != "home"
    # the primitive ended in the control step the button was pressed
    assert sum(p["steps"] for p in primitives) == 1200
