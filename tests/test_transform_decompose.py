"""Decomposition into skill primitives: templates bound to tasks, frames, parameters, the task model."""

import math
import shutil

import numpy as np
import pytest
from lxml import etree
from transform_models import CASES, build_graph
from transform_models import TASKS as CASES_DIR

from highlap_mde.codegen.documents import render_report
from highlap_mde.errors import Diagnostic, TransformError
from highlap_mde.model import frames
from highlap_mde.model.resource import ModelSet
from highlap_mde.transform import classify, decompose, load_library
from highlap_mde.transform.expressions import comparisons, render
from highlap_mde.transform.library import default_library_path, template_for
from highlap_mde.transform.report import program_document


def decomposed(fixture, tmp_path, library=None, arcs=None, models=None):
    arcs = arcs or CASES[fixture][0]
    models, graph = build_graph(f"{fixture}.assembly.xmi", arcs, tmp_path, models=models)
    diagnostics: list[Diagnostic] = []
    program = decompose(classify(graph, diagnostics=diagnostics), library, diagnostics=diagnostics)
    return models, graph, program, diagnostics


def frame_of(task, name):
    return frames.to_matrix(next(f.frame for f in task.frames if f.name == name))


def param(task, name):
    return next(p.value for p in task.parameters if p.name == name)


def test_peg_in_hole_has_the_eleven_primitives_of_table_ii_after_locating_the_part(tmp_path):
    _, _, program, diagnostics = decomposed("peg_in_hole", tmp_path)
    assert diagnostics == []
    task = program.tasks[0]
    library = program.library
    template = template_for(library, "PegInHole")
    assert len(task.primitives) == 12 and task.primitives[0].label == "Locate part"
    for sp, pt in zip(task.primitives, template.primitives, strict=True):
        assert sp.template is pt  # trace link
        assert sp.label == pt.label
        assert [s.name for s in sp.sensors] == [s.name for s in pt.sensors]
        assert all(s in program.sensors for s in sp.sensors)  # the program's sensors, not the library's
        assert render(sp.start) == render(pt.start) and render(sp.goal) == render(pt.goal)
        assert all(c.sensor in program.sensors for cond in (sp.start, sp.goal) for c in comparisons(cond))
    approaching = task.primitives[6]
    assert [s.label for s in approaching.successors] == ["Inserting peg", "Transfer hole to depart hole (departing)"]
    assert all(s in task.primitives for s in approaching.successors)
    assert [s.label for s in task.primitives[8].successors] == ["Transfer approach hole to hole (approaching)"]
    inserting = task.primitives[9]
    assert inserting.centreOfCompliance.name == "Tip"
    assert [a.name for a in inserting.complianceFrame.freeAxes] == ["tx", "ty", "rx", "ry"]


def test_peg_in_hole_frames(tmp_path):
    _, _, program, _ = decomposed("peg_in_hole", tmp_path)
    task = program.tasks[0]
    d = np.array([0.0, 0.0, 1.0])
    G = frame_of(task, "assembly")
    # the peg (z from -0.01 to 0.03) is held 10 mm below its top, the tool pointing down
    assert G[:3, 3] == pytest.approx([0.0, 0.0, 0.02])
    assert G[:3, 2] == pytest.approx(-d)
    # it is picked where it is supplied: the same grasp, moved with the part (orientation kept)
    S = frame_of(task, "grasp")
    shift = S[:3, 3] - G[:3, 3]
    assert np.allclose(S[:3, :3], G[:3, :3]) and np.linalg.norm(shift) > 0.05
    assert frame_of(task, "approach_grasp")[:3, 3] == pytest.approx(S[:3, 3] + [0.0, 0.0, 0.05])
    assert np.allclose(frame_of(task, "depart_grasp"), frame_of(task, "approach_grasp"))
    # the tip (the shaft's free end, z = -0.01) reaches the hole entry (z = 0.02): 30 mm above assembly
    assert frame_of(task, "hole")[:3, 3] == pytest.approx([0.0, 0.0, 0.05])
    tip = task.primitives[9].centreOfComplianceFrame
    assert (tip.x, tip.y, tip.z) == pytest.approx((0.0, 0.0, 0.03))  # along the TCP's z (down)
    hole_tip = frame_of(task, "hole") @ np.array([tip.x, tip.y, tip.z, 1.0])
    assert hole_tip[:3] == pytest.approx([0.0, 0.0, 0.02])
    # tilted approach: the TCP turned by tilt_angle, the tip approach_offset above the entry
    A = frame_of(task, "approach_hole_tilt")
    angle = math.acos(np.clip(A[:3, 2] @ G[:3, 2], -1, 1))
    assert angle == pytest.approx(param(task, "tilt_angle"))
    a_tip = A @ np.array([tip.x, tip.y, tip.z, 1.0])
    assert a_tip[:3] == pytest.approx([0.0, 0.0, 0.02 + param(task, "approach_offset")])
    assert np.allclose(frame_of(task, "approach_hole"), A) and np.allclose(frame_of(task, "depart_hole_tilt"), A)
    assert frame_of(task, "depart_assembly")[:3, 3] == pytest.approx([0.0, 0.0, 0.07])
    # every Move carries the numeric value of its target, except the runtime's search frame
    for sp in task.primitives:
        if sp.action.eClass.name in ("Move", "HybridMove"):
            if sp.action.target == "hole_next":
                assert sp.action.frame is None
            else:
                assert np.allclose(frames.to_matrix(sp.action.frame), frame_of(task, sp.action.target))


def test_parameters_defaults_derived_and_overrides(tmp_path):
    _, _, program, _ = decomposed("peg_in_hole", tmp_path)
    task = program.tasks[0]
    assert param(task, "epsilon") == 3.5  # overridden by the assembly
    assert param(task, "force_limit") == 100.0  # library default
    assert param(task, "clearance") == pytest.approx(0.0001)  # 5.1 mm hole, 5 mm shaft
    assert param(task, "search_step") == pytest.approx(0.0001)
    assert param(task, "searcharea_xy") == pytest.approx(0.001)
    names = [p.name for p in task.parameters]
    assert len(names) == len(set(names))


@pytest.mark.parametrize("fixture, count", [("blind_hole", 12), ("two_pegs", 13), ("screw", 12),
                                            ("put_down", 9), ("corner", 11)])
def test_every_type_decomposes(fixture, count, tmp_path):
    _, _, program, diagnostics = decomposed(fixture, tmp_path)
    assert [d for d in diagnostics if d.severity == "error"] == []
    task = program.tasks[0]
    assert len(task.primitives) == count
    assert all(sp.template is not None for sp in task.primitives)


def test_put_down_guarded_move_targets_beyond_the_place(tmp_path):
    _, _, program, _ = decomposed("put_down", tmp_path)
    task = program.tasks[0]
    place, guard = frame_of(task, "place"), frame_of(task, "place_guard")
    assert (place[:3, 3] - guard[:3, 3]) == pytest.approx([0, 0, param(task, "guard_overtravel")])
    guarded = next(sp for sp in task.primitives if "guarded" in sp.label)
    assert guarded.action.target == "place_guard"
    # the block is turned by 0.3 rad about z: the jaws close across its 30 mm side (its local y)
    G = frame_of(task, "place")
    assert abs(G[:3, 1] @ np.array([-math.sin(0.3), math.cos(0.3), 0.0])) == pytest.approx(1.0)
    assert G[:3, 3] == pytest.approx([0.02, -0.01, 0.02])  # 10 mm below the top (z = 0.03)
    S = frame_of(task, "grasp")  # picked from the supply: same orientation, elsewhere
    assert np.allclose(S[:3, :3], G[:3, :3]) and not np.allclose(S[:3, 3], G[:3, 3])


def test_two_pegs_tip_between_the_pegs_and_all_engaged(tmp_path):
    _, _, program, _ = decomposed("two_pegs", tmp_path)
    task = program.tasks[0]
    assert task.n == 2
    align = next(sp for sp in task.primitives if sp.label == "Align pegs")
    tip = align.centreOfComplianceFrame
    G = frame_of(task, "assembly")
    world_tip = G @ np.array([tip.x, tip.y, tip.z, 1.0])
    assert world_tip[:3] == pytest.approx([0.0, 0.0, 0.02])  # midway between the two hole entries
    assert frame_of(task, "hole")[:3, 3] == pytest.approx([0.0, 0.0, 0.025 + 0.03])  # over the pin tops
    assert param(task, "all_engaged_z") == 0.0
    # Align frees tz: it pushes with insertion_force against the depart direction (TCP z points down)
    assert list(align.action.wrench) == pytest.approx([0.0, 0.0, param(task, "insertion_force"), 0, 0, 0])


def test_screwing_changes_tools(tmp_path):
    _, _, program, _ = decomposed("screw", tmp_path)
    task = program.tasks[0]
    first, last = task.primitives[0], task.primitives[-1]
    assert first.action.eClass.name == "ChangeTool" and first.action.tool.name == "screw_driver_1"
    assert last.action.eClass.name == "ChangeTool" and last.action.tool.name == "jaw_gripper_1"
    screwing = next(sp for sp in task.primitives if sp.label == "Screwing")
    assert render(screwing.goal).startswith("S_Ef(torque) ≥ screw_torque")
    # a screw driver meets the head: the TCP is at the top of the screw (z = 0.013) when it is in
    # the hole, and at the top of the supplied screw when it is picked up
    assert frame_of(task, "assembly")[:3, 3] == pytest.approx([0.0, 0.0, 0.013])
    shift = frame_of(task, "grasp")[:3, 3] - frame_of(task, "assembly")[:3, 3]
    assert np.linalg.norm(shift[:2]) > 0.05


def test_screwing_without_screw_driver_is_a_located_error(tmp_path):
    models, graph = build_graph("screw.assembly.xmi", CASES["screw"][0], tmp_path, save=False)
    asm = graph.assembly
    screw = next(c for c in asm.components if c.name == "Screw")
    program = classify(graph)
    asm.tools.remove(screw.tool)
    program.tasks[0].tool = None
    with pytest.raises(TransformError) as info:
        decompose(program)
    assert "screw_driver" in info.value.message and info.value.path == "/components[Screw]"
    assert info.value.line > 1


def test_alignment_one_force_controlled_slide_per_face_support_first(tmp_path):
    _, _, program, _ = decomposed("corner", tmp_path)
    task = program.tasks[0]
    labels = [sp.label for sp in task.primitives]
    assert labels[6:8] == ["Slide against face 1", "Slide against face 2"]
    m1, m2 = task.primitives[6], task.primitives[7]
    assert m1.template is m2.template
    assert m1.action.eClass.name == m2.action.eClass.name == "HybridMove"
    assert m1.complianceFrame.frameName == "slide_1" and m2.complianceFrame.frameName == "slide_2"
    assert "S_Ef(face_1) ≥ align_contact ∧ S_Ef(face_2) ≥ align_contact" in render(m2.goal)
    # the slides press with align_force on every face closed so far: in world axes, down
    # for the support, then down and toward the wall (-x)
    for sp, world in ((m1, [0, 0, -10]), (m2, [-10, 0, -10])):
        R = frame_of(task, sp.complianceFrame.frameName)[:3, :3]
        assert R @ np.array(list(sp.action.wrench)[:3]) == pytest.approx(world)
    # the free rotations: the support's two tilts, then about the floor's and the wall's normals
    assert frame_of(task, "slide_1")[:3, 2] == pytest.approx([0, 0, 1])
    assert frame_of(task, "slide_2")[:3, 0] == pytest.approx([0, 0, 1])
    assert frame_of(task, "slide_2")[:3, 1] == pytest.approx([1, 0, 0])
    # face 1 is the floor (normal up), face 2 the wall (normal +x)
    assert frame_of(task, "face_1")[:3, 2] == pytest.approx([0, 0, 1])
    assert frame_of(task, "face_2")[:3, 2] == pytest.approx([1, 0, 0])
    # closing face 1 moves down only, closing face 2 moves along -x only, and ends at the place
    a1, a2, place = frame_of(task, "against_1"), frame_of(task, "against_2"), frame_of(task, "place")
    assert (frame_of(task, "approach_place")[:3, 3] - a1[:3, 3]) == pytest.approx([0, 0, 0.05])
    assert (a1[:3, 3] - a2[:3, 3]) == pytest.approx([0.05, 0, 0])
    assert np.allclose(a2, place)
    check = next(sp for sp in task.primitives if sp.label == "Check coplanar")
    assert check.action.object.name == "Block"


def test_unclassified_tasks_keep_no_primitives(tmp_path):
    arcs = [dict(CASES["put_down"][0][0], lds="plane")]
    _, _, program, diagnostics = decomposed("put_down", tmp_path, arcs=arcs)
    assert program.tasks[0].type.name == "Unclassified"
    assert len(program.tasks[0].primitives) == 0
    assert any("unclassified" in d.message for d in diagnostics)


def _edited_library(tmp_path, edit):
    """A copy of the shipped library, edited as XML (as a user would in an editor)."""
    (tmp_path / "generators").mkdir(parents=True)
    (tmp_path / "metamodel").symlink_to(default_library_path().parent.parent / "metamodel")
    target = tmp_path / "generators" / "skill_library.xmi"
    shutil.copy(default_library_path(), target)
    tree = etree.parse(str(target))
    edit(tree.getroot())
    tree.write(str(target), xml_declaration=True, encoding="UTF-8")
    return load_library(target, ModelSet())


def test_editing_the_library_changes_the_decomposition(tmp_path):
    def edit(root):
        for p in root.iter("parameters"):
            if p.get("name") == "epsilon":
                p.set("value", "7.25")
            if p.get("name") == "approach_offset":
                p.set("value", "0.1")
        pih = next(t for t in root.iter("templates") if t.get("taskType") == "PutDown")
        victim = next(p for p in pih.iter("primitives") if p.get("label") == "Transfer grasp to depart grasp")
        pih.remove(victim)
        # and the start condition of the next primitive no longer mentions depart_grasp
        for c in pih.iter("operands"):
            if c.get("value") == "depart_grasp":
                c.set("value", "grasp")

    library = _edited_library(tmp_path / "lib", edit)
    (tmp_path / "run").mkdir()
    _, _, program, _ = decomposed("put_down", tmp_path / "run", library=library)
    task = program.tasks[0]
    labels = [sp.label for sp in task.primitives]
    assert len(labels) == 8 and "Transfer grasp to depart grasp" not in labels
    assert param(task, "epsilon") == 7.25
    assert "S_Ip(gripper) = grasp" in render(task.primitives[4].start)
    assert frame_of(task, "approach_place")[2, 3] == pytest.approx(0.02 + 0.1)
    # the shipped library is untouched
    (tmp_path / "run2").mkdir()
    _, _, again, _ = decomposed("put_down", tmp_path / "run2")
    assert len(again.tasks[0].primitives) == 9 and param(again.tasks[0], "epsilon") == 3.0


def test_a_typo_in_the_library_is_a_warning(tmp_path):
    def edit(root):
        for c in root.iter("operands"):
            if c.get("value") == "approach_place":
                c.set("value", "aproach_place")

    library = _edited_library(tmp_path / "lib", edit)
    (tmp_path / "run").mkdir()
    _, _, _, diagnostics = decomposed("put_down", tmp_path / "run", library=library)
    assert any("aproach_place" in d.message and d.severity == "warning" for d in diagnostics)


def test_a_target_the_task_does_not_bind_is_a_located_error(tmp_path):
    def edit(root):
        for a in root.iter("action"):
            if a.get("target") == "place_guard":
                a.set("target", "nowhere")

    library = _edited_library(tmp_path / "lib", edit)
    (tmp_path / "run").mkdir()
    with pytest.raises(TransformError) as info:
        decomposed("put_down", tmp_path / "run", library=library)
    assert "'nowhere'" in info.value.message and info.value.file.endswith("skill_library.xmi")
    assert info.value.line > 0


def test_task_model_round_trip(tmp_path):
    models, graph, program, _ = decomposed("peg_in_hole", tmp_path)
    target = tmp_path / "out" / "peg_in_hole.tasks.xmi"
    models.save(graph, tmp_path / "out" / "peg_in_hole.andor.xmi")
    models.save(program, target)
    first = target.read_bytes()
    assert b'href="../../' in first or b'href="../' in first  # relative hrefs into the other models
    fresh = ModelSet()
    loaded = fresh.load(target, expected="task.TaskProgram")
    assert program_document(loaded, primitives=True) == program_document(program, primitives=True)
    task = loaded.tasks[0]
    assert task.hyperarc.number == 1 and task.hyperarc.eClass.name == "Hyperarc"
    assert task.primitives[1].template.label == "Transfer init to approach grasp"
    assert loaded.plan.eClass.name == "AssemblyPlan" and loaded.assembly.name == "peg_in_hole"
    fresh.save(loaded, target)
    assert target.read_bytes() == first  # canonical: saving again gives the same bytes


def test_decompose_twice_rebinds(tmp_path):
    _, _, program, _ = decomposed("blind_hole", tmp_path)
    before = program_document(program, primitives=True)
    decompose(program, program.library)
    assert program_document(program, primitives=True) == before
    assert len(program.sensors) == 7


def test_report_renders_table_ii(tmp_path):
    _, _, program, _ = decomposed("peg_in_hole", tmp_path)
    md = render_report(program, "md")
    assert "| Action | S | Start Condition | Goal Condition | CoC | CF |" in md
    assert "| **Inserting peg** |" in md
    assert ("| HybridMove (assembly) | Ep Ig Ef Ip | S_Ep(peg) = interrupt ∧ S_Ig(gripper) = on ∧ "
            "S_Ef(TCP) ≥ epsilon ∧ S_Ip(peg_tip.z) < entered_z | S_Ep(peg) = no_peg ∨ S_Ip(peg_tip) = in_hole "
            "| Tip | tx, ty, rx, ry |") in md
    assert md.count("| **") == 12  # Locate part and the eleven rows of Table II
    html = render_report(program, "html")
    assert html.count('<th class="label" colspan="6">') == 12
    assert "<td>S_Ip(TCP.z) ≥ hole_topz</td>" not in html  # conditions are whole cells
    assert "&lt;" in html  # '<' of a condition is escaped
    etree.fromstring(html.replace("<!DOCTYPE html>", "").encode(), etree.HTMLParser())
    assert render_report(program, "md") == md  # deterministic


@pytest.mark.emf
def test_task_model_loads_in_eclipse_emf(tmp_path, emf):
    """A decomposed task model, its plan, assembly and library: Java EMF loads, validates and saves them
    (through the files' schemaLocation, as Eclipse's reflective editor does), and the saved copies reload
    equal in Python."""
    tree = tmp_path / "tree"
    (tree / "generators").mkdir(parents=True)
    (tree / "metamodel").symlink_to(default_library_path().parent.parent / "metamodel")
    (tree / "models").mkdir()
    shutil.copy(default_library_path(), tree / "generators" / "skill_library.xmi")
    shutil.copy(CASES_DIR / "corner.assembly.xmi", tree / "models" / "corner.assembly.xmi")
    models = ModelSet()
    library = load_library(tree / "generators" / "skill_library.xmi", models)
    models, graph = build_graph(tree / "models" / "corner.assembly.xmi", CASES["corner"][0], tree / "out",
                                models=models)
    program = decompose(classify(graph), library)
    models.save(graph.assembly, tree / "models" / "corner.assembly.xmi")  # its schemaLocation for this tree
    models.save(program, tree / "out" / "corner.tasks.xmi")
    files = [tree / "out" / "corner.tasks.xmi", tree / "out" / "corner.andor.xmi",
             tree / "models" / "corner.assembly.xmi", tree / "generators" / "skill_library.xmi"]
    out = tmp_path / "emf"
    result = emf.run(files, base=tree, out=out, schema_location=True)
    assert result.returncode == 0 and not result.errors, result.output
    saved = out / "out" / "corner.tasks.xmi"
    assert saved.is_file(), result.output
    (out / "metamodel").symlink_to(default_library_path().parent.parent / "metamodel")
    again = ModelSet().load(saved, expected="task.TaskProgram")
    assert program_document(again, primitives=True) == program_document(program, primitives=True)
    assert [f.name for f in again.tasks[0].frames] == [f.name for f in program.tasks[0].frames]


def test_a_parameter_the_binding_needs_is_required(tmp_path):
    def edit(root):
        for p in list(root.iter("parameters")):
            if p.get("name") == "approach_offset":
                root.remove(p)

    library = _edited_library(tmp_path / "lib", edit)
    (tmp_path / "run").mkdir()
    with pytest.raises(TransformError, match="no parameter approach_offset") as info:
        decomposed("put_down", tmp_path / "run", library=library)
    assert info.value.file.endswith("skill_library.xmi")


def test_the_jaws_close_across_a_side_where_they_meet_nothing_of_the_product() -> None:
    """The motor's gear is round: both sides are equally narrow, and across world x (the
    first) one jaw would land on the crank's eccentric pin at x 22-38 mm when the gear is
    seated; the grasp closes across y instead. Without obstacles the first side is kept."""
    from highlap_mde._resources import data_dir

    motor = ModelSet().load(data_dir("examples") / "motor" / "motor.assembly.xmi", expected="assembly.Assembly")
    comps = {c.name: c for c in motor.components}
    tool = next(iter(motor.tools))
    up = np.array([0.0, 0.0, 1.0])
    from highlap_mde.transform.decompose import grasp_pose

    free = grasp_pose(comps["gear"], up, tool, 0.01)
    held = grasp_pose(comps["gear"], up, tool, 0.01, obstacles=[comps["crank"]])
    assert abs(free[:3, 1] @ np.array([1.0, 0.0, 0.0])) == pytest.approx(1.0)
    assert abs(held[:3, 1] @ np.array([0.0, 1.0, 0.0])) == pytest.approx(1.0)
    assert np.allclose(held[:3, 3], free[:3, 3]) and held[:3, 2] @ -up == pytest.approx(1.0)
