"""The pybullet workcell's physics against pybullet's own data (issue: simulation backend).

Every test drives the workcell through the ``Robot`` interface, as a generated
controller does, on the committed Cranfield controllers' task frames. Figures are
printed (``pytest -s``) and the bench ``bench/sim_truth.py`` records them.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest
from sim_support import ResetWatch, program_tasks

from highlap_mde._resources import data_dir
from highlap_mde.model.resource import load
from highlap_mde.runtime import Ef, run_program
from highlap_mde.runtime.executor import execute_primitive
from highlap_mde.runtime.geometry import TaskGeometry
from highlap_mde.runtime.pose import Frame
from highlap_mde.runtime.program import Move, Primitive
from highlap_mde.runtime.report import Status
from highlap_mde.sim import Workcell, truth
from highlap_mde.sim.config import load_config

pytestmark = pytest.mark.slow

ROOT = data_dir("examples").parent if (data_dir("examples").parent / "generated").is_dir() else None
ASSEMBLY = load(data_dir("examples") / "cranfield" / "cranfield.assembly.xmi")
PENETRATION = -1e-4  # m: the deepest contact allowed


TASKS = program_tasks("cranfield")
BY_PART = {t.active[0]: t for t in truth.supply_tasks(TASKS)}


def _checked(cell: Workcell) -> None:
    deepest = cell.statistics()["deepest_contact"]
    print(f"deepest contact {deepest * 1000:.4f} mm")
    assert deepest > PENETRATION, f"a contact {deepest * 1000:.3f} mm deep"


@pytest.fixture
def cell() -> Iterator[Workcell]:
    with Workcell(ASSEMBLY, TASKS) as c:
        yield c
        _checked(c)


def test_clearance_is_honoured() -> None:
    """Spacer1's Shaft1 (r 4) over Sideplate1.Hole1 (r 4.3, clearance 0.3 mm; the plate
    clamped in place), pushed down at 5 N with the TCP's orientation and lateral position
    held, the peg's tip off the hole's axis toward a tile face: in below the clearance,
    stuck on the rim from clearance + 0.05 mm. The error the tip actually reached counts.
    ``bench/sim_truth.py`` sweeps the band between in 0.01 mm steps (measured: in up to
    0.300 mm, stuck from 0.312 mm; docs/simulation.md says why that meets the band only
    because the hull's fat shaft and the rim's overshoot cancel)."""
    with Workcell(ASSEMBLY, TASKS, start_after=1, clamped=("Sideplate1",)) as c:
        truth.pick(c, BY_PART["Spacer1"])
        results = [truth.clearance_trial(c, BY_PART["Spacer1"], e * 1e-3, "Sideplate1")
                   for e in (0.0, 0.15, 0.25, 0.4, 0.45)]
        print([(round(r["actual_error_mm"], 3), r["inserted"], round(r["depth_mm"], 2)) for r in results])
        for r in results:
            if r["actual_error_mm"] < 0.29:
                assert r["inserted"], r
            elif r["actual_error_mm"] > 0.35:
                assert not r["inserted"], r
        assert sum(r["actual_error_mm"] < 0.29 for r in results) >= 3
        assert sum(r["actual_error_mm"] > 0.35 for r in results) >= 2
        _checked(c)


def test_the_sensor_tells_the_truth_and_the_hybrid_move_holds_its_force(cell: Workcell) -> None:
    r = truth.press_and_slide(cell, BY_PART["Pendulum"], force=10.0, slide_speed=0.01, seconds=1.0)
    print(r)
    assert r["ft_error_n"] <= max(0.5, 0.05 * r["contact_force_n"])
    # 10 N +- 1 N for 1 s while sliding: every control step's reading of the window (1 s from 0.3 s
    # after the slide began, the force settled before it; truth.press_and_slide, docs/simulation.md)
    assert r["hybrid_samples"] == round(1.0 / cell.dt) and r["hybrid_window_s"] == pytest.approx(1.0)
    assert 9.0 <= r["hybrid_force_min_n"] and r["hybrid_force_max_n"] <= 11.0
    assert r["hybrid_within_1n_pct"] == 100.0
    assert r["slide_speed_mm_s"] == pytest.approx(10.0, rel=0.1)


def test_a_held_plate_in_free_motion_reads_no_force(cell: Workcell) -> None:
    worst = truth.free_motion_force(cell, BY_PART["Sideplate1"])  # 0.8021 kg
    print(f"free motion |F| <= {worst:.3f} N")
    assert worst < 0.5


def test_a_guarded_move_stops_within_five_control_steps(cell: Workcell) -> None:
    r = truth.guarded_stop(cell, BY_PART["Spacer1"])
    print(r)
    assert r["status"] == Status.OK and r["guarded_stop_steps"] is not None
    assert r["guarded_stop_steps"] <= 5


@pytest.mark.parametrize("part", sorted(BY_PART))
def test_each_part_is_picked_lifted_and_held(cell: Workcell, part: str) -> None:
    r = truth.grasp_slip(cell, BY_PART[part], lift=0.1, hold=2.0)
    print(r)
    assert r["held"] and r["between_jaws"]
    assert r["lifted_mm"] == pytest.approx(100.0, abs=2.0)
    assert r["slip_mm"] < 0.5


def test_closing_on_nothing_reads_no_part(cell: Workcell) -> None:
    cell.begin_task(BY_PART["Spacer1"])
    r = truth.close_on_nothing(cell)
    assert r == {"gripper_closed": True, "part_between_jaws": False, "held": False}


def test_a_target_out_of_reach_is_a_limit_failure(cell: Workcell) -> None:
    task = BY_PART["Spacer1"]
    far = Frame(1.5, 0.0, 0.3, 0.0, 1.0, 0.0, 0.0)
    never = Ef("gripper") >= 1000.0  # only the robot's refusal ends it
    out = execute_primitive(cell, TaskGeometry(task), Primitive("far", Move("far", far), goal=never))
    assert out.status == Status.LIMIT and "reach" in out.message
    assert cell.tcp_frame().distance(far) > 1.0


def test_locate_object_sees_a_part_and_not_one_out_of_view() -> None:
    config = load_config()
    config["camera"]["noise_position"] = 0.0005
    with Workcell(ASSEMBLY, TASKS, config, seed=3) as c:
        seen = c.locate_object("Spacer1")
        assert seen is not None
        true = c.part_pose("Spacer1")[:3, 3]
        assert 0.0 < np.linalg.norm(np.asarray(seen.position) - true) < 0.003
    config["camera"]["target"] = [2.0, -0.25, 0.9]  # looking away from the table, level
    with Workcell(ASSEMBLY, TASKS, config) as c:
        assert c.locate_object("Spacer1") is None


def test_no_part_is_teleported_while_a_task_runs() -> None:
    client = ResetWatch()
    cell = Workcell(ASSEMBLY, TASKS, client=client)
    try:
        client.armed = True
        report = run_program(cell, "cranfield", [BY_PART["Spacer1"]]).tasks[0]
        print(report.status, report.message, len(report.outcomes), "primitive runs")
        assert len(report.outcomes) >= 6  # it homed, grasped, transferred and reached the hole
        assert client.resets == []
        _checked(cell)
    finally:
        cell.close()


def test_the_assembled_product_settles_and_stays() -> None:
    with Workcell(ASSEMBLY, TASKS, start_after=len(TASKS)) as c:
        r = truth.rest_drift(c, seconds=5.0)
        print({k: v for k, v in r.items() if k != "pieces"}, r["pieces"])
        assert r["rest_drift_mm"] < 0.1
        assert r["assembled_error_mm"] < 0.1
        _checked(c)


def test_parts_that_are_not_primitive_csg_load_as_convex_hulls(monkeypatch: pytest.MonkeyPatch) -> None:
    """Parts whose CSG the simulator cannot cut into primitives fall back to the exact convex
    decomposition: with every motor part forced onto that path, every hull loads (written
    shrunk by the margin that inflates it, with its faces)."""

    from highlap_mde.geometry.convex import convex_pieces
    from highlap_mde.sim import workcell as workcell_module
    from highlap_mde.sim.shapes import Piece

    def hulls(component: object, tiles: int = 16, recess: float = 0.0) -> list[Piece]:
        return [Piece("mesh", (), np.eye(4), np.asarray(m.vertices, float), np.asarray(m.faces, int))
                for m in convex_pieces(component, world=False)]

    monkeypatch.setattr(workcell_module, "sim_pieces", hulls)

    tasks = program_tasks("motor")
    motor = load(data_dir("examples") / "motor" / "motor.assembly.xmi")
    with Workcell(motor, tasks) as c:
        for s in c.states.values():
            assert len(c.p.getCollisionShapeData(s.body, -1)) == s.pieces, s.name


def test_fused_seated_parts_keep_their_pose_and_leave_the_solver() -> None:
    """``physics.fuse_seated`` (an option; bench/sim.py compares it with the unfused run): the
    parts of the tasks done are fixed to the fixed component at the pose they rest in once the
    start state has settled, without collision with it or with each other; nothing is reset, the
    next task (RT_8, Sideplate2 onto the product) still succeeds, and its parts end within 1 mm
    and 1 degree of their assembled poses."""
    config = load_config(None)
    config["physics"]["fuse_seated"] = True
    client = ResetWatch()
    k = 7
    cell = Workcell(ASSEMBLY, TASKS, config, start_after=k, client=client)
    try:
        seated = {n for task in TASKS[:k] for n in task.active}
        assert set(cell.fused) == seated
        bodies = {cell.states[n].body for n in seated} | {s.body for s in cell.states.values() if s.static}
        before = {n: cell.part_pose(n) for n in seated}
        client.armed = True
        report = run_program(cell, "cranfield", [TASKS[k]]).tasks[0]
        print(report.status, report.message, cell.statistics())
        assert report.status == Status.OK, report.message
        assert client.resets == []
        for c in cell.p.getContactPoints():
            assert not (c[1] in bodies and c[2] in bodies), "fused parts touch each other in the solver"
        for n in seated:
            assert float(np.linalg.norm(cell.part_pose(n)[:3, 3] - before[n][:3, 3])) < 1e-4
        for n in [*seated, *TASKS[k].active]:
            d, a = cell.part_error(n)
            assert d < 1e-3 and math.degrees(a) < 1.0, (n, d, a)
        _checked(cell)
    finally:
        cell.close()
