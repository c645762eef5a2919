"""Model-validation tests of the robot program cranfield: the invariants of the
task model, each task's controller run on the kinematic test robot, and each task
simulated alone from its start state on the pybullet workcell (slow).

Run them after editing the model and regenerating: ``pytest generated/cranfield``.
"""
# Generated from cranfield.tasks.xmi by highlap-mde 0.1.0 (target validation_tests).
# Do not edit outside user-code regions; regenerate with `highlap generate`.

import importlib
import importlib.util
import json
import math
from pathlib import Path

import pytest

from highlap_mde import data_dir
from highlap_mde.runtime import (
    COMPLIANCE_AXES,
    COMPUTED_FRAMES,
    TIP,
    FrameRef,
    HybridMove,
    KinematicRobot,
    Move,
    ParamRef,
    TaskGeometry,
)

from .. import (
    controller,
    t01_rt_1,
    t02_rt_2,
    t03_rt_3,
    t04_rt_4,
    t05_rt_5,
    t06_rt_6,
    t07_rt_7,
    t08_rt_8,
    t09_rt_9,
)

# region user: imports
# endregion

TASKS = {
    "RT_1": t01_rt_1.TASK,
    "RT_2": t02_rt_2.TASK,
    "RT_3": t03_rt_3.TASK,
    "RT_4": t04_rt_4.TASK,
    "RT_5": t05_rt_5.TASK,
    "RT_6": t06_rt_6.TASK,
    "RT_7": t07_rt_7.TASK,
    "RT_8": t08_rt_8.TASK,
    "RT_9": t09_rt_9.TASK,
}

#: the primitives of each task when the hole is found at once, in order
NOMINAL = {
    "RT_1": (
        "Locate part",
        "Transfer init to approach grasp",
        "Transfer approach grasp to grasp",
        "Close gripper",
        "Transfer grasp to depart grasp",
        "Transfer depart grasp to approach place",
        "Transfer approach place to place (guarded)",
        "Open gripper",
        "Transfer to depart assembly",
    ),
    "RT_2": (
        "Locate part",
        "Transfer init to approach grasp",
        "Transfer approach grasp to grasp",
        "Close gripper",
        "Transfer grasp to depart grasp",
        "Transfer depart grasp to approach hole",
        "Transfer approach hole to hole (approaching)",
        "Inserting peg",
        "Open gripper",
        "Transfer to depart assembly",
    ),
    "RT_3": (
        "Locate part",
        "Transfer init to approach grasp",
        "Transfer approach grasp to grasp",
        "Close gripper",
        "Transfer grasp to depart grasp",
        "Transfer depart grasp to approach hole",
        "Transfer approach hole to hole (approaching)",
        "Inserting peg",
        "Open gripper",
        "Transfer to depart assembly",
    ),
    "RT_4": (
        "Locate part",
        "Transfer init to approach grasp",
        "Transfer approach grasp to grasp",
        "Close gripper",
        "Transfer grasp to depart grasp",
        "Transfer depart grasp to approach hole",
        "Transfer approach hole to hole (approaching)",
        "Inserting peg",
        "Open gripper",
        "Transfer to depart assembly",
    ),
    "RT_5": (
        "Locate part",
        "Transfer init to approach grasp",
        "Transfer approach grasp to grasp",
        "Close gripper",
        "Transfer grasp to depart grasp",
        "Transfer depart grasp to approach hole",
        "Transfer approach hole to hole (approaching)",
        "Inserting peg",
        "Open gripper",
        "Transfer to depart assembly",
    ),
    "RT_6": (
        "Locate part",
        "Transfer init to approach grasp",
        "Transfer approach grasp to grasp",
        "Close gripper",
        "Transfer grasp to depart grasp",
        "Transfer depart grasp to approach hole",
        "Transfer approach hole to hole (approaching)",
        "Inserting peg",
        "Open gripper",
        "Transfer to depart assembly",
    ),
    "RT_7": (
        "Locate part",
        "Transfer init to approach grasp",
        "Transfer approach grasp to grasp",
        "Close gripper",
        "Transfer grasp to depart grasp",
        "Transfer depart grasp to approach hole",
        "Transfer approach hole to hole (first contact)",
        "Align pegs",
        "Inserting pegs",
        "Open gripper",
        "Transfer to depart assembly",
    ),
    "RT_8": (
        "Locate part",
        "Transfer init to approach grasp",
        "Transfer approach grasp to grasp",
        "Close gripper",
        "Transfer grasp to depart grasp",
        "Transfer depart grasp to approach hole",
        "Transfer approach hole to hole (approaching)",
        "Inserting peg",
        "Open gripper",
        "Transfer to depart assembly",
    ),
    "RT_9": (
        "Locate part",
        "Transfer init to approach grasp",
        "Transfer approach grasp to grasp",
        "Close gripper",
        "Transfer grasp to depart grasp",
        "Transfer depart grasp to approach hole",
        "Transfer approach hole to hole (first contact)",
        "Align pegs",
        "Inserting pegs",
        "Open gripper",
        "Transfer to depart assembly",
    ),
}

#: the tasks with a search (a Move to hole_next)
SEARCHING = (
    "RT_2",
    "RT_3",
    "RT_4",
    "RT_5",
    "RT_6",
    "RT_7",
    "RT_8",
    "RT_9",
)

WORKCELL = json.loads((data_dir("sim") / "workcell.json").read_text(encoding="utf-8"))

#: the folder of this program (what `highlap simulate` imports)
PROGRAM = Path(__file__).resolve().parents[1]


def _conditions(p):
    return [c for c in (p.start, p.goal) if c is not None]


@pytest.mark.parametrize("name", list(TASKS))
def test_conditions_reference_declared_sensors(name):
    for p in TASKS[name].primitives:
        for c in _conditions(p):
            for term in c.comparisons():
                sensor = term.sensor.sensor_name
                where = f"{p.label}: {term.text()}"
                assert sensor in controller.SENSORS, f"{where} names the undeclared sensor {sensor}"
                kind = controller.RENAMED_SENSORS.get(sensor, sensor)
                assert kind == term.sensor.kind, f"{where}: {sensor} is a sensor of kind {kind}"
                assert sensor in p.sensors, f"{where} uses {sensor}, not among the primitive's sensors"


@pytest.mark.parametrize("name", list(TASKS))
def test_conditions_name_bound_frames_and_parameters(name):
    task = TASKS[name]
    for p in task.primitives:
        for c in _conditions(p):
            for term in c.comparisons():
                if isinstance(term.value, FrameRef):
                    assert term.value.name in task.frames or term.value.name in COMPUTED_FRAMES, term.text()
                if isinstance(term.value, ParamRef):
                    assert term.value.name in task.parameters, f"{p.label}: {term.text()}: unbound parameter"


@pytest.mark.parametrize("name", list(TASKS))
def test_move_targets_are_reachable_in_the_workcell(name):
    robot = WORKCELL["robot"]
    base = robot["base"]
    box = WORKCELL["workspace"]
    for p in TASKS[name].primitives:
        if isinstance(p.action, Move) and p.action.frame is not None:
            x, y, z = p.action.frame.position
            reach = math.dist((x, y, z), base)
            where = f"{p.label}: {p.action.target}"
            assert robot["min_reach"] <= reach <= robot["reach"], (
                f"{where} at {reach:.3f} m from the robot base"
            )
            for axis, value in zip("xyz", (x, y, z), strict=True):
                low, high = box[axis]
                assert low <= value <= high, f"{where} leaves the workspace along {axis}"


@pytest.mark.parametrize("name", list(TASKS))
def test_compliance_is_consistent_with_the_action(name):
    for p in TASKS[name].primitives:
        free = p.cf.free
        assert len(set(free)) == len(free) and set(free) <= set(COMPLIANCE_AXES), p.label
        if isinstance(p.action, HybridMove):
            assert free, f"{p.label}: a HybridMove needs force-controlled axes in its compliance frame"
            assert len(free) < 6, f"{p.label}: a HybridMove needs a position-controlled axis"
        if p.coc == TIP:
            at_tcp = p.coc_frame.position == (0.0, 0.0, 0.0)
            assert not at_tcp, f"{p.label}: the centre of compliance at the tip needs the tip frame"


@pytest.mark.parametrize("name", list(TASKS))
def test_every_goal_is_reached_in_order(name):
    report = controller.run_program(KinematicRobot(), name, (TASKS[name],))
    result = report.tasks[0]
    assert result.ok, result.message
    labels = [o.label for o in result.outcomes if o.label != "home"]
    assert tuple(labels) == NOMINAL[name]
    for outcome in result.outcomes:
        assert outcome.ok and outcome.fired, f"{outcome.label}: {outcome.status} {outcome.message}"


@pytest.mark.parametrize("name", SEARCHING)
def test_search_finds_an_offset_hole(name):
    task = TASKS[name]
    geometry = TaskGeometry(task)
    step = geometry.param("search_step")
    robot = KinematicRobot(hole_offset=tuple(1.2 * step * c for c in geometry.u))
    report = controller.run_program(robot, name, (task,))
    result = report.tasks[0]
    assert result.ok, result.message
    assert any(o.target in COMPUTED_FRAMES for o in result.outcomes), "the search did not run"


def test_program_runs_in_plan_order():
    report = controller.run(KinematicRobot())
    assert report.ok, [t.message for t in report.tasks if not t.ok]
    assert [t.task for t in report.tasks] == list(TASKS)


def _workcell_assembles_programs():
    """Whether highlap_mde.sim is built and says that generated programs assemble on it."""
    if importlib.util.find_spec("highlap_mde.sim") is None:
        return False
    return bool(getattr(importlib.import_module("highlap_mde.sim"), "ASSEMBLES_PROGRAMS", False))


@pytest.mark.slow
@pytest.mark.skipif(
    not _workcell_assembles_programs(),
    reason="the pybullet workcell (highlap_mde.sim) does not yet assemble whole programs "
    "(highlap_mde.sim.ASSEMBLES_PROGRAMS is false)",
)
@pytest.mark.parametrize("number", range(1, len(TASKS) + 1), ids=list(TASKS))
def test_task_succeeds_in_the_physics_simulation(number, tmp_path):
    """The task alone on the pybullet workcell, from the state in which the tasks before it
    are done: it ends ok and its parts lie within 1 mm and 1 degree of their assembled poses."""
    from highlap_mde.commands.simulate import simulate_program
    from highlap_mde.simreport import SimulationSettings

    result = simulate_program(
        PROGRAM, tmp_path, SimulationSettings(task=number, plots=False, keyframes=False)
    )
    doc = result.document
    task = doc["tasks"][0]
    assert task["ok"], f"{task['name']}: {doc['failure']}"
    for part in doc["parts"]:
        assert part["in_place"], (
            f"{part['name']}: {part['position_error_mm']} mm, "
            f"{part['angle_error_deg']} deg from its assembled pose"
        )


# region user: tests
# endregion
