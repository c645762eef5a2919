"""The skill-primitive executor on the kinematic test robot (docs/skill-primitives.md)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
from runtime_tables import FRAMES, peg_in_hole

from highlap_mde.runtime import (
    Ef,
    Ep,
    Frame,
    Ig,
    Ip,
    KinematicRobot,
    Move,
    Primitive,
    Robot,
    St,
    TaskGeometry,
    TaskSpec,
    any_of,
    frame,
    param,
    run_program,
    run_task,
)
from highlap_mde.simreport.program import load_program

ROOT = Path(__file__).resolve().parents[1]

STRAIGHT = ["Transfer init to approach grasp", "Transfer approach grasp to grasp", "Close gripper",
            "Transfer grasp to depart grasp", "Transfer depart grasp to approach hole",
            "Transfer approach hole to hole", "Inserting peg", "Open gripper", "Transfer to depart assembly"]


def test_kinematic_robot_implements_the_protocol() -> None:
    assert isinstance(KinematicRobot(), Robot)


def test_table_ii_peg_in_hole_straight_insertion() -> None:
    robot = KinematicRobot()
    report = run_task(robot, peg_in_hole())
    assert report.ok, report.message
    assert report.labels == STRAIGHT
    by = {o.label: o for o in report.outcomes}
    assert by["Transfer approach grasp to grasp"].fired == "S_Ep(peg) = interrupt"
    assert by["Transfer approach hole to hole"].fired == "S_Ef(gripper) ≥ epsilon"
    assert by["Transfer approach hole to hole"].peak_force >= 2.0
    assert by["Inserting peg"].fired == "S_Ip(peg_tip) = in_hole"
    # the part was left at the assembled depth, the robot at depart_assembly
    r = robot.read()
    assert r.part_tip is not None and r.part_tip[2] == pytest.approx(0.08, abs=1e-3)
    assert r.tcp.distance(FRAMES["depart_assembly"]) <= 1e-3
    assert robot.commands.count("HybridMove") == 1


def test_search_loop_finds_an_offset_hole() -> None:
    robot = KinematicRobot(hole_offset=(0.0015, 0.0, 0.0))
    report = run_task(robot, peg_in_hole())
    assert report.ok, report.message
    labels = report.labels
    assert labels[5:9] == ["Transfer approach hole to hole", "Transfer hole to depart hole",
                           "Transfer depart hole to next hole position", "Transfer approach hole to hole"]
    assert labels[-3:] == ["Inserting peg", "Open gripper", "Transfer to depart assembly"]
    # the first spiral offset (+1 search step) is within the capture radius of the true hole
    assert labels.count("Transfer depart hole to next hole position") == 1


def test_the_search_shifts_the_guarded_approach_target_beyond_the_seat() -> None:
    # the shipped library's approach aims guard_overtravel past the seat (assembly_guard): while
    # the search runs that target moves with the offset, else every approach ends where the
    # unshifted hole is and the search never reaches an offset hole
    guard = FRAMES["assembly"].translated((0.0, 0.0, -0.005))
    task = peg_in_hole()
    prims = tuple(dataclasses.replace(p, action=Move("assembly_guard", guard, 0.01))
                  if p.label == "Transfer approach hole to hole" else p for p in task.primitives)
    task = dataclasses.replace(task, primitives=prims, frames={**task.frames, "assembly_guard": guard})
    report = run_task(KinematicRobot(hole_offset=(0.0015, 0.0, 0.0)), task)
    assert report.ok, report.message
    assert report.labels.count("Transfer depart hole to next hole position") == 1


def test_search_exhausted_when_the_hole_is_outside_the_search_area() -> None:
    report = run_task(KinematicRobot(hole_offset=(0.02, 0.0, 0.0)), peg_in_hole())
    assert report.status == "search exhausted"
    assert "Transfer depart hole to next hole position" in report.message


def test_false_start_condition_names_the_failing_term() -> None:
    robot = KinematicRobot(start=FRAMES["approach_grasp"])  # not at init
    report = run_task(robot, peg_in_hole())
    assert report.status == "start"
    assert "S_Ip(gripper) = init" in report.message
    assert report.outcomes[0].steps == 0


def test_timeout_is_a_failure_term_and_a_bound() -> None:
    never = Primitive("wait", Move("init", FRAMES["init"]), ("Ip", "Ef", "St"),
                      goal=any_of(Ef("gripper") >= param("epsilon"), St("move") == "TimeOut"))
    task = TaskSpec("T", "PutDown", (never,), frames=dict(FRAMES), parameters={"timeout": 0.5})
    out = run_task(KinematicRobot(start=FRAMES["init"]), task).outcomes[0]
    assert (out.status, out.fired) == ("timeout", "S_St(move) = TimeOut")
    assert out.steps == 50
    # not named in the goal: the timer bounds the primitive all the same
    silent = dataclasses.replace(never, goal=Ef("gripper") >= param("epsilon"))
    task = dataclasses.replace(task, primitives=(silent,))
    out = run_task(KinematicRobot(start=FRAMES["init"]), task).outcomes[0]
    assert out.status == "timeout"


def test_the_elapsed_time_ends_a_primitive_without_failure() -> None:
    # S_St(elapsed) is the time since the primitive started (s): an ordering on it is a success
    # term (Align pegs of the n-times insertion ends on it and the search follows), unlike TimeOut
    wait = Primitive("wait", Move("init", FRAMES["init"]), ("Ip", "Ef", "St"),
                     goal=any_of(Ef("gripper") >= param("epsilon"), St("elapsed") >= param("dwell")))
    task = TaskSpec("T", "PutDown", (wait,), frames=dict(FRAMES), parameters={"timeout": 0.5, "dwell": 0.2})
    report = run_task(KinematicRobot(start=FRAMES["init"]), task)
    assert report.ok, report.message
    out = report.outcomes[0]
    assert (out.status, out.fired) == ("ok", "S_St(elapsed) ≥ dwell")
    assert out.steps == 20


def _n_times_task() -> TaskSpec:
    """RT_9 of the generated Cranfield program (Peg-In-Hole 5-times) as the shipped library decomposes it."""
    program = load_program(ROOT / "generated" / "cranfield")
    task = next(t for t in program.tasks if t.name == "RT_9")
    assert task.type == "PegInHoleN"
    return task


def test_n_times_insertion_aligns_without_search_when_the_pegs_stand_at_their_holes() -> None:
    task = _n_times_task()
    report = run_task(KinematicRobot(start=task.frames["init"]), task)
    by = {o.label: o for o in report.outcomes}
    assert report.ok, report.message
    assert by["Align pegs"].fired == "S_Ip(peg_tip.z) < all_engaged_z"
    assert "Transfer hole to depart hole (departing)" not in by


def test_n_times_insertion_searches_when_the_pegs_have_not_entered() -> None:
    # the holes lie 1.2 search steps off where the program expects them: Align pegs presses for
    # align_time without the pegs entering, then the part departs, moves to the spiral's next
    # position (one step along u) and the first contact and Align pegs find the holes there
    task = _n_times_task()
    g = TaskGeometry(task)
    step = g.param("search_step")
    robot = KinematicRobot(start=task.frames["init"], hole_offset=tuple(1.2 * step * c for c in g.u))
    report = run_task(robot, task)
    assert report.ok, report.message
    labels = report.labels
    i = labels.index("Align pegs")
    assert labels[i:i + 6] == ["Align pegs", "Transfer hole to depart hole (departing)",
                               "Transfer depart hole to approach hole-next (next_holeposition)",
                               "Transfer approach hole to hole (first contact)", "Align pegs", "Inserting pegs"]
    aligns = [o for o in report.outcomes if o.label == "Align pegs"]
    assert aligns[0].fired == "S_St(elapsed) ≥ align_time"
    assert aligns[0].sim_time == pytest.approx(g.param("align_time"), abs=2 * robot.dt)
    assert aligns[1].fired == "S_Ip(peg_tip.z) < all_engaged_z"
    assert labels[-3:] == ["Inserting pegs", "Open gripper", "Transfer to depart assembly"]


def test_emergency_stops_the_primitive() -> None:
    class Pressing(KinematicRobot):
        def step(self) -> None:
            super().step()
            if self.time >= 0.2:
                self.press_emergency()

    report = run_task(Pressing(), peg_in_hole())
    assert report.status == "emergency"
    assert report.outcomes[0].fired == "S_Sa(emergency) = On"


def test_destroy_when_the_force_exceeds_the_limit() -> None:
    task = peg_in_hole(parameters={**peg_in_hole().parameters, "epsilon": 500.0, "force_limit": 50.0})
    report = run_task(KinematicRobot(), task)
    assert report.status == "destroy"
    assert report.outcomes[-1].label == "Transfer approach hole to hole"


def test_lost_part_is_a_failure() -> None:
    class Dropping(KinematicRobot):
        def step(self) -> None:
            super().step()
            if self.held and self.commands[-1] == "Move" and len(self.commands) == 5:
                self.held = False
                self.part = None

    report = run_task(Dropping(), peg_in_hole())
    assert report.status == "failure"
    assert report.outcomes[-1].fired == "S_Ep(peg) = no_peg"


def test_program_runner_homes_between_tasks() -> None:
    first = peg_in_hole(name="RT_1")
    second = peg_in_hole(name="RT_2")
    report = run_program(KinematicRobot(), "two", [first, second])
    assert report.ok, [t.message for t in report.tasks]
    assert report.tasks[0].labels == STRAIGHT
    assert report.tasks[1].labels == ["home", *STRAIGHT]
    doc = report.as_dict()
    assert doc["ok"] and doc["tasks"][1]["primitives"][0]["label"] == "home"


def test_program_stops_at_a_failed_task() -> None:
    bad = peg_in_hole(name="RT_1", parameters={**peg_in_hole().parameters, "searcharea_xy": 0.0})
    report = run_program(KinematicRobot(hole_offset=(0.003, 0.0, 0.0)), "p", [bad, peg_in_hole(name="RT_2")])
    assert not report.ok and report.not_run == ["RT_2"]


def test_conditions_read_like_table_ii() -> None:
    c = any_of(Ep("peg") == "no_peg", Ef("gripper") >= param("epsilon"))
    assert c.text() == "S_Ep(peg) = no_peg ∨ S_Ef(gripper) ≥ epsilon"
    assert (Ip("gripper") == frame("grasp")).text() == "S_Ip(gripper) = grasp"
    assert [t.sensor.kind for t in c.comparisons()] == ["Ep", "Ef"]
    assert (Ig("gripper") == "on").is_failure is False and (Ep("peg") == "no_peg").is_failure


def test_unknown_vocabulary_is_an_error() -> None:
    task = peg_in_hole()
    bad = dataclasses.replace(task.primitives[0], start=Ip("elbow") == frame("init"))
    task = dataclasses.replace(task, primitives=(bad, *task.primitives[1:]))
    with pytest.raises(ValueError, match="elbow"):
        run_task(KinematicRobot(), task)


def test_unknown_successor_is_rejected() -> None:
    task = peg_in_hole()
    bad = dataclasses.replace(task.primitives[0], successors=("nowhere",))
    with pytest.raises(ValueError, match="nowhere"):
        dataclasses.replace(task, primitives=(bad, *task.primitives[1:]))


def test_sensor_readings_addressed_as_table_ii_writes_them() -> None:
    from highlap_mde.runtime import read_sensor

    task = peg_in_hole()
    robot = KinematicRobot()
    robot.begin_task(task)
    assert read_sensor(robot, task, "S_Ep(peg)") == "no_peg"
    assert read_sensor(robot, task, "S_Ig(gripper)") == "off"
    assert read_sensor(robot, task, "S_Ip(gripper)") == FRAMES["init"]
    # the hole entry (the tip at `hole`) is at z = 0.15 - 0.05; the TCP at init at z = 0.30
    assert read_sensor(robot, task, "S_Ip(TCP.z)") == pytest.approx(0.20)
    assert read_sensor(robot, task, "S_Ip(peg_tip.z)") == pytest.approx(-0.10)  # the part at its grasp, tip at z = 0
    assert read_sensor(robot, task, "S_Ef(gripper)") == 0.0
    with pytest.raises(ValueError, match="S_<kind>"):
        read_sensor(robot, task, "Ef gripper")


def test_guarded_target_surface_stops_a_put_down() -> None:
    from highlap_mde.runtime import OperateTool, all_of

    place = FRAMES["grasp"].translated((0.2, 0.0, -0.03))
    frames = {"init": FRAMES["init"], "grasp": FRAMES["grasp"], "place": place,
              "place_guard": place.translated((0.0, 0.0, -0.005))}
    prims = (
        Primitive("to grasp", Move("grasp", FRAMES["grasp"]), ("Ep",), goal=Ep("peg") == "interrupt"),
        Primitive("close", OperateTool(True), ("Ig",), goal=Ig("gripper") == "on"),
        Primitive("guarded", Move("place_guard", frames["place_guard"], 0.01), ("Ef", "Ep"),
                  start=all_of(Ep("peg") == "interrupt", Ig("gripper") == "on"),
                  goal=any_of(Ep("peg") == "no_peg", Ef("gripper") >= param("epsilon"))),
    )
    task = TaskSpec("PD", "PutDown", prims, frames=frames, parameters={"epsilon": 2.0})
    robot = KinematicRobot()
    report = run_task(robot, task)
    assert report.ok, report.message
    assert report.outcomes[-1].fired == "S_Ef(gripper) ≥ epsilon"
    # stopped at the surface through `place`, not at the guard 5 mm beyond it
    assert robot.read().tcp.z == pytest.approx(place.z, abs=1e-9)


def test_hybrid_move_pushes_with_the_wrench_along_a_free_axis() -> None:
    from highlap_mde.runtime import ComplianceFrame

    task = peg_in_hole()
    robot = KinematicRobot()
    report = run_task(robot, task)
    assert report.ok
    # hold a part at the bottom of the hole again, then push down along z with 15 N
    robot.held = True
    robot.part = robot.tcp = robot.setpoint = FRAMES["assembly"]
    robot.hybrid_move(FRAMES["assembly"], 0.01, Frame(0.0, 0.0, 0.05), Frame(), ("tz",), (0.0, 0.0, -15.0))
    for _ in range(200):
        robot.step()
    assert sum(f * f for f in robot.force) ** 0.5 == pytest.approx(15.0, rel=1e-6)
    assert robot.tcp.z == pytest.approx(FRAMES["assembly"].z, abs=1e-9)
    assert isinstance(ComplianceFrame("hole", None, ("tz",)), ComplianceFrame)


def test_statuses_are_an_enum_written_as_their_text() -> None:
    import json

    from highlap_mde.runtime import Status

    report = run_task(KinematicRobot(hole_offset=(0.02, 0.0, 0.0)), peg_in_hole())
    assert report.status is Status.SEARCH_EXHAUSTED
    assert report.outcomes[-1].status is Status.SEARCH_EXHAUSTED
    doc = json.loads(json.dumps(report.as_dict()))
    assert doc["status"] == "search exhausted" and doc["primitives"][0]["status"] == "ok"
    assert type(report.as_dict()["status"]) is str
    assert {s.value for s in Status} >= {"ok", "start", "failure", "timeout", "emergency", "destroy",
                                          "search exhausted", "error", "limit", "not_executable"}


def test_each_action_kind_commands_the_robot_itself() -> None:
    from highlap_mde.runtime import Action, LocateObject, Status

    @dataclasses.dataclass(frozen=True)
    class Beep(Action):
        """An action kind the executor has never heard of: it needs no change there."""

        @property
        def argument(self) -> str:
            return "beep"

        def command(self, robot, geometry, primitive):  # type: ignore[no-untyped-def]
            robot.commands.append("Beep")
            return None

    task = TaskSpec("T", "PutDown", (Primitive("beep", Beep()),), frames=dict(FRAMES))
    robot = KinematicRobot(start=FRAMES["init"])
    out = run_task(robot, task).outcomes[0]
    assert (out.status, out.action, out.target, out.fired) == (Status.OK, "Beep", "beep", "done")
    assert robot.commands == ["Beep"]
    # the base class refuses: an action kind that does not say how it commands the robot
    task = TaskSpec("T", "PutDown", (Primitive("bare", Action()),), frames=dict(FRAMES))
    out = run_task(KinematicRobot(), task).outcomes[0]
    assert out.status is Status.ERROR and out.message == "'bare': unknown action Action"
    # a refusal of the robot ends the primitive with the action's own status
    class Blind(KinematicRobot):
        def locate_object(self, name: str) -> Frame | None:
            return None

    task = TaskSpec("T", "PutDown", (Primitive("find", LocateObject("ghost")),), frames=dict(FRAMES))
    out = run_task(Blind(), task).outcomes[0]
    assert out.status is Status.FAILURE and "ghost not found" in out.message


def test_a_position_property_is_parsed_once_for_reading_and_comparing() -> None:
    from highlap_mde.runtime.sensors import ConditionError, Position, parse_position

    assert parse_position("peg_tip.z") == Position("peg_tip", "z")
    assert parse_position("TCP") is parse_position("TCP")
    with pytest.raises(ConditionError, match="unknown measure 'q'"):
        parse_position("TCP.q")
    with pytest.raises(ConditionError, match=r"S_Ip\(elbow\) is not in the vocabulary"):
        parse_position("elbow")


class _Misfed(KinematicRobot):
    """The feeder put the part 2.5 mm and 3 degrees off the pose the task expects."""

    TURN = Frame(0.0, 0.0, 0.0, 0.99965732, 0.0, 0.0, 0.02617695)  # 3 degrees about z

    def begin_task(self, task: TaskSpec) -> None:
        super().begin_task(task)
        self.part = task.frames["grasp"].translated((0.002, -0.0015, 0.0)) @ self.TURN


def _pick(locate: bool) -> TaskSpec:
    from highlap_mde.runtime import LocateObject, OperateTool, all_of

    held = all_of(Ep("peg") == "interrupt", Ig("gripper") == "on")
    prims = [Primitive("Locate part", LocateObject("Peg"), goal=any_of(Ep("object") == frame("grasp"),
                                                                        St("move") == "TimeOut"))] if locate else []
    prims += [
        Primitive("to approach grasp", Move("approach_grasp", FRAMES["approach_grasp"]),
                  goal=Ip("gripper") == frame("approach_grasp")),
        Primitive("to grasp", Move("grasp", FRAMES["grasp"]), goal=Ep("peg") == "interrupt"),
        Primitive("close", OperateTool(True), start=Ep("peg") == "interrupt", goal=Ig("gripper") == "on"),
        Primitive("lift", Move("depart_grasp", FRAMES["depart_grasp"]), start=held,
                  goal=Ip("gripper") == frame("depart_grasp")),
    ]
    return TaskSpec("pick", "PegInHole", tuple(prims), frames=dict(FRAMES), parameters={"timeout": 3.0})


def test_locate_object_moves_the_grasp_to_the_part_where_it_lies() -> None:
    robot = _Misfed()
    report = run_task(robot, _pick(locate=True))
    assert report.ok, report.message
    # the TCP grasped the part where it was, turned with it, and lifted it along the moved frames
    assert robot.held and robot.tcp.distance(FRAMES["depart_grasp"]) == pytest.approx(0.0025, abs=1e-6)
    assert robot.tcp.angle(FRAMES["depart_grasp"]) == pytest.approx(0.05236, abs=1e-4)
    assert report.outcomes[0].fired == "S_Ep(object) = grasp"


def test_without_locate_object_the_grasp_misses_a_misfed_part() -> None:
    report = run_task(_Misfed(), _pick(locate=False))
    assert not report.ok and report.outcomes[-1].label == "to grasp" and report.status == "timeout"


def test_a_part_the_camera_does_not_see_ends_the_task_with_failure() -> None:
    class Gone(KinematicRobot):
        def locate_object(self, name: str) -> Frame | None:
            return None

    report = run_task(Gone(), _pick(locate=True))
    assert report.status == "failure" and report.outcomes[-1].label == "Locate part"
    assert "Peg not found" in report.message


def test_the_tcp_lateral_measure_is_the_search_offset_of_a_tilted_approach() -> None:
    from highlap_mde.runtime import TaskGeometry

    # the tilted TCP lies 5 mm off the hole axis; the tip (17 mm below it) on the axis
    tilted = Frame(0.005, 0.0, 0.10, 0.0, 0.7071067811865475, 0.7071067811865476, 0.0)
    frames = {**FRAMES, "approach_hole_tilt": tilted}
    task = TaskSpec("T", "PegInHole", (Primitive("p", Move("hole", FRAMES["hole"])),), frames=frames)
    g = TaskGeometry(task)
    assert g.offset_of(tilted.position, at_tip=False) == pytest.approx(0.0)
    assert g.offset_of(tilted.translated((0.0, 0.0015, 0.02)).position, at_tip=False) == pytest.approx(0.0015)
    # the tip is measured from the hole axis
    assert g.offset_of(g.entry, at_tip=True) == pytest.approx(0.0)
    assert g.offset_of(tilted.position, at_tip=True) == pytest.approx(g.lateral(tilted.position))


def test_a_force_condition_reads_the_mean_of_two_control_steps() -> None:
    """A one-step transient of the wrist sensor above epsilon does not end a guarded move
    (measured on the workcell: uneven pad forces on a held part read 2.4 N in free air for
    one control step); a contact that persists ends it at its second step, and a contact
    that rises at once to twice epsilon or more at its first; a falling reading below epsilon
    does not (a successor's start condition reads it alone)."""

    class Spiking(KinematicRobot):
        def __init__(self, spikes: dict[int, float]) -> None:
            super().__init__(start=FRAMES["init"])
            self.spikes = spikes
            self.count = 0

        def step(self) -> None:
            super().step()
            self.count += 1

        def read(self):  # type: ignore[no-untyped-def]
            r = super().read()
            return dataclasses.replace(r, force=(self.spikes[self.count], 0.0, 0.0)) if self.count in self.spikes else r

    wait = Primitive("wait", Move("init", FRAMES["init"]), ("Ef", "St"),
                     goal=any_of(Ef("gripper") >= param("epsilon"), St("move") == "TimeOut"))
    task = TaskSpec("T", "PutDown", (wait,), frames=dict(FRAMES), parameters={"epsilon": 2.0, "timeout": 0.5})
    out = run_task(Spiking({10: 2.4, 20: 3.9, 22: 2.4, 40: 3.9, 41: 1.5}), task).outcomes[0]
    assert (out.status, out.fired) == ("timeout", "S_St(move) = TimeOut")
    out = run_task(Spiking({10: 2.4, 30: 2.4, 31: 2.4, 32: 2.4}), task).outcomes[0]
    assert (out.status, out.fired, out.steps) == ("ok", "S_Ef(gripper) ≥ epsilon", 31)
    out = run_task(Spiking({10: 2.4, 30: 40.0, 31: 80.0}), task).outcomes[0]
    assert (out.status, out.fired, out.steps) == ("ok", "S_Ef(gripper) ≥ epsilon", 30)
