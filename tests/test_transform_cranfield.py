"""Done when: the shipped Cranfield example gives the nine robot tasks of section V-B."""


import pytest
from transform_models import build_graph

from highlap_mde._resources import data_dir
from highlap_mde.model.resource import ModelSet
from highlap_mde.planning import plan
from highlap_mde.transform import classify, decompose
from highlap_mde.transform.report import program_document

CRANFIELD = data_dir("examples") / "cranfield" / "cranfield.assembly.xmi"
PEGS = ["Spacer1", "Spacer2", "Spacer3", "Spacer4", "Axis"]
SUB6 = ["Base", "Sideplate1", *PEGS]

# section V-B: type, n, C.c_a, the parts the paper names as C.c_p, LDS, SSR (the active side of every SSR first)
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


def check_nine_tasks(program, paper_order=True):
    """The nine tasks of section V-B with their type, n, C.c_a, SSR, LDS and tool.

    With ``paper_order`` they come in the paper's order; without it, RT_1 is the
    Put-Down, RT_9 the 5-times, and the seven between may come in any order that
    respects the precedences (SpacingPiece after Spacer1 and Spacer2, Pendulum after
    Axis). Every passive half is what the tasks before it built.
    """
    doc = program_document(program)
    tasks = doc["tasks"]
    assert [t["name"] for t in tasks] == [f"RT_{i}" for i in range(1, 10)]
    by_active = {e[2][0]: e for e in EXPECTED}
    assert sorted(t["active"][0] for t in tasks) == sorted(by_active)
    order = [t["active"][0] for t in tasks]
    if paper_order:
        assert order == [e[2][0] for e in EXPECTED]
    assert order[0] == "Sideplate1" and order[-1] == "Sideplate2"
    assert order.index("SpacingPiece") > max(order.index("Spacer1"), order.index("Spacer2"))
    assert order.index("Pendulum") > order.index("Axis")
    built = ["Base"]
    for task in tasks:
        kind, n, active, passive, lds, ssr = by_active[task["active"][0]]
        assert (task["type"], task["n"], task["lds"], task["tool"]) == (kind, n, lds, "jaw_gripper_1"), task
        assert task["active"] == active, task
        # the passive half is what the tasks before built (section V-B's subassembly_n; the paper
        # writes C of RT_2..RT_6 as {SpacerK, Sideplate1}, the parts the SSRs join, on the Base)
        assert sorted(task["passive"]) == sorted(built), task
        if paper_order:  # the parts section V-B names as C.c_p are in it
            assert set(passive) <= set(task["passive"]), task
        assert set(task["ssr"]) == ssr and len(task["ssr"]) == len(ssr), task
        # FITS first, as section V-B lists them
        kinds = [x.split()[1] for x in task["ssr"]]
        assert kinds == sorted(kinds, key=lambda k: k != "fits")
        built += active


pytestmark = pytest.mark.skipif(not CRANFIELD.is_file(), reason="the Cranfield example is not shipped yet")


def test_paper_plan_over_the_shipped_example(tmp_path):
    """The paper's sequence as a hand-built plan over the shipped model: checks the model and the rules."""
    arcs, built = [], ["Base"]
    for e in EXPECTED:
        arcs.append(dict(active=e[2], passive=list(built), lds=e[4]))
        built += e[2]
    _, graph = build_graph(CRANFIELD, arcs, tmp_path)
    program = classify(graph)
    check_nine_tasks(program)
    diagnostics: list = []
    decompose(program, diagnostics=diagnostics)
    assert diagnostics == []
    for task in program.tasks:
        counts = {"PegInHole": 12, "PegInHoleN": 13, "PutDown": 9}  # Table II, Locate part, the n-times search
        assert len(task.primitives) == counts[task.type.name]


@pytest.fixture(scope="module")
def planned():
    models = ModelSet()
    assembly = models.load(CRANFIELD, expected="assembly.Assembly")
    return classify(plan(assembly))


@pytest.mark.slow
def test_planned_cranfield_gives_the_nine_tasks_of_section_v_b(planned):
    check_nine_tasks(planned, paper_order=False)
    diagnostics: list = []
    decompose(planned, diagnostics=diagnostics)
    assert diagnostics == []
    counts = {"PegInHole": 12, "PegInHoleN": 13, "PutDown": 9}  # Table II, Locate part, the n-times search
    assert [len(t.primitives) for t in planned.tasks] == [counts[t.type.name] for t in planned.tasks]


@pytest.mark.slow
def test_planned_cranfield_in_the_papers_order(planned):
    """With the planner's tie-break by model order among equal-cost plans, RT_1..RT_9 in the paper's order."""
    check_nine_tasks(planned, paper_order=True)
