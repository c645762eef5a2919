"""Done when: the shipped Cranfield example gives the nine robot tasks of section V-B."""

import importlib

import pytest
from transform_models import build_graph

from highlap_mde._resources import data_dir
from highlap_mde.model.resource import ModelSet
from highlap_mde.transform import classify, decompose
from highlap_mde.transform.report import program_document

CRANFIELD = data_dir("examples") / "cranfield" / "cranfield.assembly.xmi"
PEGS = ["Spacer1", "Spacer2", "Spacer3", "Spacer4", "Axis"]
SUB6 = ["Base", "Sideplate1", *PEGS]

# section V-B, with the active side of every SSR first
EXPECTED = [
    ("Put-Down", 1, ["Sideplate1"], ["Base"], "halfspace",
     {"Sideplate1.Face1 against Base.Face1", "Sideplate1.Face2 against Base.Face2",
      "Sideplate1.Face3 against Base.Face3"}),
    *[("Peg-In-Hole", 1, [peg], ["Sideplate1"], "halfline",
       {f"{peg}.Shaft1 fits Sideplate1.Hole{i}", f"{peg}.Face1 against Sideplate1.Face14"})
      for i, peg in enumerate(PEGS, start=1)],
    ("Peg-In-Hole n-times", 2, ["SpacingPiece"], SUB6, "halfline",
     {"SpacingPiece.Hole1 fits Spacer1.Shaft2", "SpacingPiece.Hole2 fits Spacer2.Shaft2",
      "SpacingPiece.Face1 against Sideplate1.Face14"}),
    ("Peg-In-Hole", 1, ["Pendulum"], [*SUB6, "SpacingPiece"], "halfline",
     {"Pendulum.Hole fits Axis.Shaft3", "Pendulum.Face1 against Sideplate1.Face14"}),
    ("Peg-In-Hole n-times", 5, ["Sideplate2"], [*SUB6, "SpacingPiece", "Pendulum"], "halfline",
     {"Sideplate2.Hole1 fits Spacer1.Shaft2", "Sideplate2.Hole2 fits Spacer2.Shaft2",
      "Sideplate2.Hole3 fits Spacer3.Shaft2", "Sideplate2.Hole4 fits Spacer4.Shaft2",
      "Sideplate2.Hole5 fits Axis.Shaft2", "Sideplate2.Face1 against SpacingPiece.Face2"}),
]


def check_nine_tasks(program, strict_order=True):
    """The nine tasks; without ``strict_order`` the five pegs (RT_2..RT_6, equal in cost) may come in any order."""
    doc = program_document(program)
    assert [t["name"] for t in doc["tasks"]] == [f"RT_{i}" for i in range(1, 10)]
    tasks = doc["tasks"]
    if not strict_order:
        pegs = sorted(tasks[1:6], key=lambda t: EXPECTED_ORDER.index(t["active"][0]))
        tasks = [tasks[0], *pegs, *tasks[6:]]
    for task, (kind, n, active, passive, lds, ssr) in zip(tasks, EXPECTED, strict=True):
        assert (task["type"], task["n"], task["lds"], task["tool"]) == (kind, n, lds, "jaw_gripper_1"), task
        assert task["active"] == active, task
        assert sorted(task["passive"]) == sorted(passive), task
        assert set(task["ssr"]) == ssr and len(task["ssr"]) == len(ssr), task
        # FITS first, as section V-B lists them
        kinds = [s.split()[1] for s in task["ssr"]]
        assert kinds == sorted(kinds, key=lambda k: k != "fits")


EXPECTED_ORDER = PEGS

pytestmark = pytest.mark.skipif(not CRANFIELD.is_file(), reason="the Cranfield example is not shipped yet")


def test_paper_plan_over_the_shipped_example(tmp_path):
    """The paper's sequence as a hand-built plan over the shipped model: checks the model and the rules."""
    arcs = [dict(active=e[2], passive=e[3], lds=e[4]) for e in EXPECTED]
    _, graph = build_graph(CRANFIELD, arcs, tmp_path)
    program = classify(graph)
    check_nine_tasks(program)
    diagnostics: list = []
    decompose(program, diagnostics=diagnostics)
    assert diagnostics == []
    for task in program.tasks:
        counts = {"PegInHole": 11, "PegInHoleN": 10, "PutDown": 8}
        assert len(task.primitives) == counts[task.type.name]


@pytest.mark.slow
def test_planned_cranfield_gives_the_nine_tasks_of_section_v_b():
    planning = importlib.import_module("highlap_mde.planning")
    if "plan" not in planning.__dict__:
        pytest.skip("the planner's entry point highlap_mde.planning.plan is not built yet")
    models = ModelSet()
    assembly = models.load(CRANFIELD, expected="assembly.Assembly")
    graph = planning.plan(assembly)
    program = classify(graph)
    check_nine_tasks(program, strict_order=False)
    decompose(program)
    assert all(len(t.primitives) in (8, 10, 11) for t in program.tasks)
