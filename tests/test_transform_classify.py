"""Classification of hyperarcs into robot tasks (Fig. 5, Table I) on hand-built plans."""

import warnings

import pytest
from transform_models import CASES, build_graph

from highlap_mde.errors import Diagnostic, TransformError
from highlap_mde.model.metamodel import metamodel
from highlap_mde.transform.classify import RULES, TransformWarning, classify
from highlap_mde.transform.report import program_document

mm = metamodel()


@pytest.mark.parametrize("fixture", sorted(CASES))
def test_each_task_type(fixture, tmp_path):
    arcs, expected, n = CASES[fixture]
    _, graph = build_graph(f"{fixture}.assembly.xmi", arcs, tmp_path)
    program = classify(graph)
    assert len(program.tasks) == 1
    task = program.tasks[0]
    assert task.type.name == expected
    assert task.n == n
    assert task.hyperarc is graph.plans[0].hyperarcs[0]  # trace link
    assert [c.name for c in task.active] == arcs[0]["active"]
    assert [c.name for c in task.passive] == arcs[0]["passive"]
    assert task.localDepartSpace.name == arcs[0]["lds"]
    assert list(task.departDirection) == pytest.approx(list(arcs[0].get("d", (0, 0, 1))))
    assert task.tool is task.active[0].tool
    assert task.note is None
    assert program.assembly is graph.assembly and program.plan is graph.plans[0]


def test_json_document_of_the_issue(tmp_path):
    _, graph = build_graph("two_pegs.assembly.xmi", CASES["two_pegs"][0], tmp_path)
    doc = program_document(classify(graph))
    assert doc == {"tasks": [{
        "name": "RT_1", "type": "Peg-In-Hole n-times", "n": 2, "active": ["Plate"], "passive": ["Base"],
        # the active side first, FITS before AGAINST, as section V-B prints them
        "ssr": ["Plate.Hole1 fits Base.Pin1", "Plate.Hole2 fits Base.Pin2", "Plate.Bottom against Base.Top"],
        "lds": "halfline", "tool": "jaw_gripper_1"}]}


def test_shoulder_against_does_not_change_peg_in_hole(tmp_path):
    # the screw fixture without its screw driver: FITS + AGAINST (head on the plate), halfline
    models, graph = build_graph("screw.assembly.xmi", CASES["screw"][0], tmp_path, save=False)
    asm = graph.assembly
    screw = next(c for c in asm.components if c.name == "Screw")
    screw.tool = next(t for t in asm.tools if t.name == "jaw_gripper_1")
    task = classify(graph).tasks[0]
    assert task.type.name == "PegInHole"
    assert [s.type.name for s in task.ssrs] == ["fits", "against"]


def test_screw_attachment_with_a_gripper_is_screwing(tmp_path):
    models, graph = build_graph("screw.assembly.xmi", CASES["screw"][0], tmp_path, save=False)
    asm = graph.assembly
    screw = next(c for c in asm.components if c.name == "Screw")
    screw.tool = next(t for t in asm.tools if t.name == "jaw_gripper_1")
    contact = mm.assembly.PhysicalContact(attachment=mm.assembly.AttachmentType.screw)
    contact.normal.extend([0.0, 0.0, 1.0])
    asm.relations[0].contacts.append(contact)
    task = classify(graph).tasks[0]
    assert task.type.name == "Screwing"
    assert task.tool.name == "jaw_gripper_1"


@pytest.mark.parametrize("fixture, lds, why", [
    ("two_pegs", "line", "n-times needs halfline"),
    ("put_down", "quadrant", "Put-Down needs halfspace"),
    ("corner", "halfspace", "Alignment needs quadrant or polygon"),
    ("peg_in_hole", "halfspace", "Peg-In-Hole needs line or halfline"),
])
def test_unclassified_is_reported_and_kept(fixture, lds, why, tmp_path):
    arcs = [dict(CASES[fixture][0][0], lds=lds)]
    _, graph = build_graph(f"{fixture}.assembly.xmi", arcs, tmp_path)
    diagnostics: list[Diagnostic] = []
    program = classify(graph, diagnostics=diagnostics)
    task = program.tasks[0]
    assert task.type.name == "Unclassified", why
    assert f"LDS {lds}" in task.note and "no rule of Table I" in task.note
    assert len(diagnostics) == 1 and diagnostics[0].severity == "warning"
    assert "RT_1" in diagnostics[0].message and lds in diagnostics[0].message
    assert program_document(program)["tasks"][0]["type"] == "unclassified"


def test_unclassified_warns_without_a_list(tmp_path):
    arcs = [dict(CASES["put_down"][0][0], lds="sector")]
    _, graph = build_graph("put_down.assembly.xmi", arcs, tmp_path)
    with pytest.warns(TransformWarning, match="unclassified"):
        program = classify(graph)
    assert program.tasks[0].note


def test_alignment_needs_coplanar(tmp_path):
    arcs = [dict(CASES["corner"][0][0], ssrs={"against"})]
    _, graph = build_graph("corner.assembly.xmi", arcs, tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TransformWarning)
        task = classify(graph).tasks[0]
    assert task.type.name == "Unclassified"
    assert "against" in task.note and "coplanar" not in task.note


def test_missing_tool_is_a_located_error(tmp_path):
    models, graph = build_graph("put_down.assembly.xmi", CASES["put_down"][0], tmp_path, save=False)
    block = next(c for c in graph.assembly.components if c.name == "Block")
    block.tool = None
    with pytest.raises(TransformError) as info:
        classify(graph)
    err = info.value
    assert err.file.endswith("put_down.assembly.xmi")
    lines = open(err.file).read().splitlines()
    assert '<components xmi:id="Block"' in lines[err.line - 1]
    assert err.path == "/components[Block]"
    assert "RT_1" in err.message and "jaw_gripper_1" in err.message and "tool" in err.message


def test_plan_order_and_names(tmp_path):
    # two arcs over the same parts (not a real plan; classification only reads each arc)
    arcs = [dict(active=["Plate"], passive=["Base"], lds="halfline"),
            dict(active=["Plate"], passive=["Base"], lds="halfspace", ssrs={"against"})]
    _, graph = build_graph("two_pegs.assembly.xmi", arcs, tmp_path, save=False)
    program = classify(graph)
    assert [t.name for t in program.tasks] == ["RT_1", "RT_2"]
    assert [t.type.name for t in program.tasks] == ["PegInHoleN", "PutDown"]
    assert [t.hyperarc.number for t in program.tasks] == [1, 2]


def test_a_plan_is_accepted_as_well_as_a_graph(tmp_path):
    _, graph = build_graph("blind_hole.assembly.xmi", CASES["blind_hole"][0], tmp_path, save=False)
    assert classify(graph.plans[0]).tasks[0].type.name == "PegInHole"


def test_a_graph_without_plan_is_an_error(tmp_path):
    _, graph = build_graph("blind_hole.assembly.xmi", CASES["blind_hole"][0], tmp_path, save=False)
    graph.plans.clear()
    with pytest.raises(TransformError, match="holds no plan"):
        classify(graph)


def test_rule_table_is_table_i():
    assert [r.task_type for r in RULES] == ["Screwing", "PegInHole", "PegInHoleN", "PutDown", "Alignment"]
    assert all(r.features for r in RULES)


def test_a_subassembly_is_grasped_by_its_heaviest_part(tmp_path):
    from test_transform_cranfield import CRANFIELD

    if not CRANFIELD.is_file():
        pytest.skip("the Cranfield example is not shipped")
    arcs = [dict(active=["Sideplate1", "Spacer1"], passive=["Base"], lds="halfspace")]
    _, graph = build_graph(CRANFIELD, arcs, tmp_path, save=False)
    task = classify(graph).tasks[0]
    assert task.type.name == "PutDown"
    # the plate (0.8 kg) carries the spacer (22 g): the robot holds the plate, listed first in C.c_a
    assert [c.name for c in task.active] == ["Sideplate1", "Spacer1"]
    comps = {c.name: c for c in graph.assembly.components}
    gripper = comps["Spacer1"].tool
    comps["Spacer1"].tool = None  # Spacer1 without a tool changes nothing
    assert classify(graph).tasks[0].active[0].name == "Sideplate1"
    comps["Spacer1"].tool, comps["Sideplate1"].tool = gripper, None  # only the spacer has a tool: it is held
    assert classify(graph).tasks[0].active[0].name == "Spacer1"
