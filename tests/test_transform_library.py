"""The skill library model: Table II exactly, one template per task type, documented defaults."""

import shutil

import pytest
from lxml import etree

from highlap_mde.errors import TransformError
from highlap_mde.model.resource import ModelSet, serialize
from highlap_mde.transform.expressions import render
from highlap_mde.transform.library import (
    default_library_path,
    library_parameters,
    load_library,
    template_for,
    write_library_without_locate,
)
from highlap_mde.transform.report import action_text

# Table II of the paper, row by row, in the vocabulary of docs/skill-primitives.md:
# (label, action, S, start, goal, CoC, CF)
TABLE_II = [
    ("Transfer init to approach grasp", "Move (approach_grasp)", "Ip Ig St Sa Sf",
     "S_Ip(gripper) = init ∧ S_Ig(gripper) = off ∧ S_St(move) = TimeOk ∧ S_Sa(emergency) = Off ∧ "
     "S_Sf(destroy) = Off",
     "S_Ip(gripper) = approach_grasp ∨ S_St(move) = TimeOut ∨ S_Sa(emergency) = On ∨ S_Sf(destroy) = On",
     "TCP", ""),
    ("Transfer approach grasp to grasp", "Move (grasp)", "Ip Ep Ig",
     "S_Ip(gripper) = approach_grasp ∧ S_Ig(gripper) = off", "S_Ep(peg) = interrupt", "TCP", ""),
    ("Close gripper", "OperateTool (on)", "Ep Ig",
     "S_Ep(peg) = interrupt ∧ S_Ig(gripper) = off", "S_Ig(gripper) = on", "TCP", "tz rx ry"),
    ("Transfer grasp to depart grasp", "Move (depart_grasp)", "Ep Ig Ip",
     "S_Ep(peg) = interrupt ∧ S_Ig(gripper) = on", "S_Ep(peg) = no_peg ∨ S_Ip(gripper) = approach_grasp",
     "TCP", ""),
    ("Transfer depart grasp to approach hole", "Move (approach_hole)", "Ip Ep Ig",
     "S_Ip(gripper) = depart_grasp ∧ S_Ep(peg) = interrupt ∧ S_Ig(gripper) = on",
     "S_Ip(gripper) = approach_hole ∨ S_Ep(peg) = no_peg", "TCP", ""),
    # row 6 aims guard_overtravel past the seat (assembly_guard): the contact ends it, not the arrival
    ("Transfer approach hole to hole (approaching)", "Move (assembly_guard)", "Ip Ep Ig Ef",
     "S_Ip(gripper) = approach_hole_tilt ∧ S_Ep(peg) = interrupt ∧ S_Ig(gripper) = on",
     "S_Ep(peg) = no_peg ∨ S_Ef(gripper) ≥ epsilon", "TCP", "tz rx ry"),
    ("Transfer hole to depart hole (departing)", "Move (depart_hole_tilt)", "Ep Ig Ef Ip",
     "S_Ep(peg) = interrupt ∧ S_Ig(gripper) = on ∧ S_Ef(gripper) ≥ epsilon ∧ S_Ip(TCP.z) ≥ hole_topz",
     "S_Ep(peg) = no_peg ∨ S_Ip(TCP.z) ≥ depart_hole_tilt", "TCP", ""),
    ("Transfer depart hole to approach hole-next (next_holeposition)", "Move (hole_next)", "Ep Ig Ip",
     "S_Ep(peg) = interrupt ∧ S_Ig(gripper) = on ∧ S_Ip(TCP.z) ≥ approach_hole_tilt",
     "S_Ep(peg) = no_peg ∨ S_Ip(TCP.xy) ≥ searcharea_xy ∨ S_Ip(gripper) = approach_hole_tilt_next", "TCP", ""),
    ("Inserting peg", "HybridMove (assembly)", "Ep Ig Ef Ip",
     "S_Ep(peg) = interrupt ∧ S_Ig(gripper) = on ∧ S_Ef(TCP) ≥ epsilon ∧ S_Ip(peg_tip.z) < hole_topz",
     "S_Ep(peg) = no_peg ∨ S_Ip(peg_tip) = in_hole", "Tip", "tx ty rx ry"),
    ("Open gripper", "OperateTool (off)", "Ep Ig Ip",
     "S_Ep(peg) = interrupt ∧ S_Ig(gripper) = on ∧ S_Ip(peg_tip) = in_hole", "S_Ig(gripper) = off", "TCP", ""),
    ("Transfer to depart assembly", "Move (depart_assembly)", "Ep Ig Ip",
     "S_Ep(peg) = interrupt ∧ S_Ig(gripper) = off ∧ S_Ip(peg_tip) = in_hole", "S_Ip(TCP) = depart_assembly",
     "TCP", ""),
]


def row(p):
    coc = p.centreOfCompliance.name if p.centreOfCompliance is not None else "TCP"
    cf = " ".join(a.name for a in p.complianceFrame.freeAxes) if p.complianceFrame is not None else ""
    return (p.label, action_text(p.action), " ".join(s.name for s in p.sensors), render(p.start),
            render(p.goal), coc, cf)


@pytest.fixture(scope="module")
def library():
    return load_library()


#: the shipped library's reading of row 9's start: the first contact is in the hole only below entered_z
#: (a tip on the rim reads up to about 0.5 mm below the entry); the paper's library has hole_topz
SHIPPED_TABLE_II = [tuple(c.replace("S_Ip(peg_tip.z) < hole_topz", "S_Ip(peg_tip.z) < entered_z") for c in r)
                    for r in TABLE_II]
assert SHIPPED_TABLE_II != TABLE_II

#: the shipped library's edit of Table II: LocateObject before the grasp
LOCATE = ("Locate part", "LocateObject (active)", "Ip Ig Ep St", "S_Ip(gripper) = init ∧ S_Ig(gripper) = off",
          "S_Ep(object) = grasp ∨ S_St(move) = TimeOut", "TCP", "")


def test_peg_in_hole_is_table_ii_with_locate_before_the_grasp(library):
    template = template_for(library, "PegInHole")
    assert [row(p) for p in template.primitives] == [LOCATE, *SHIPPED_TABLE_II]


def test_without_the_locate_edit_peg_in_hole_is_table_ii_exactly(tmp_path):
    paper = load_library(write_library_without_locate(tmp_path / "paper.xmi"))
    assert [row(p) for p in template_for(paper, "PegInHole").primitives] == TABLE_II
    for template in paper.templates:
        assert all(p.label != "Locate part" for p in template.primitives)


def test_every_template_locates_the_part_before_it_moves_to_grasp(library):
    for template in library.templates:
        labels = [p.label for p in template.primitives]
        assert labels.index("Locate part") + 1 == labels.index("Transfer init to approach grasp"), template.taskType


def test_peg_in_hole_search_loop(library):
    prims = {p.label: p for p in template_for(library, "PegInHole").primitives}
    approaching = prims["Transfer approach hole to hole (approaching)"]
    assert [s.label for s in approaching.successors] == ["Inserting peg", "Transfer hole to depart hole (departing)"]
    nxt = prims["Transfer depart hole to approach hole-next (next_holeposition)"]
    assert [s.label for s in nxt.successors] == ["Transfer approach hole to hole (approaching)"]
    assert prims["Inserting peg"].complianceFrame.frameName == "hole"


def test_one_template_per_task_type_and_the_sensors_of_section_v_c(library):
    assert sorted(t.taskType.name for t in library.templates) == sorted(
        ["PegInHole", "PegInHoleN", "Screwing", "PutDown", "Alignment"])
    assert [s.name for s in library.sensors] == ["Ip", "Ig", "Ef", "Ep", "St", "Sa", "Sf"]
    assert all(s.kind.name == s.name for s in library.sensors)
    for t in library.templates:
        assert t.description and len(t.primitives) >= 4
        for p in t.primitives:
            assert p.description, p.label
            assert p.goal is not None and p.start is not None, p.label


def test_other_templates_have_their_designed_steps(library):
    labels = {t.taskType.name: [p.label for p in t.primitives] for t in library.templates}
    assert "Transfer approach place to place (guarded)" in labels["PutDown"]
    assert labels["PegInHoleN"][6:11] == ["Transfer approach hole to hole (first contact)", "Align pegs",
                                          "Transfer hole to depart hole (departing)",
                                          "Transfer depart hole to approach hole-next (next_holeposition)",
                                          "Inserting pegs"]
    align = {p.label: p for p in template_for(library, "PegInHoleN").primitives}["Align pegs"]
    assert [s.label for s in align.successors] == ["Inserting pegs", "Transfer hole to depart hole (departing)"]
    assert "S_St(elapsed) ≥ align_time" in render(align.goal)
    assert labels["Screwing"][0] == "Change to screw driver" and labels["Screwing"][-1] == "Change back to gripper"
    screwing = {p.label: p for p in template_for(library, "Screwing").primitives}["Screwing"]
    assert render(screwing.goal).startswith("S_Ef(torque) ≥ screw_torque")
    assert {a.name for a in screwing.complianceFrame.freeAxes} == {"tx", "ty", "tz", "rz"}
    alignment = {p.label: p for p in template_for(library, "Alignment").primitives}
    assert alignment["Slide against face {k}"].forEach == "against"
    assert alignment["Slide against face {k}"].action.eClass.name == "HybridMove"
    assert alignment["Check coplanar"].action.eClass.name == "LocateObject"


def test_parameters_are_documented_defaults(library):
    params = library_parameters(library)
    for name in ("epsilon", "force_limit", "timeout", "pose_tolerance", "angle_tolerance", "approach_offset",
                 "depart_offset", "tilt_angle", "search_step", "searcharea_xy", "hole_topz", "speed",
                 "insertion_force", "screw_torque"):
        assert name in params, name
        assert params[name].description
    assert params["epsilon"].value == 3.0 and params["epsilon"].unit == "N"
    assert params["hole_topz"].value == 0.0
    assert params["entered_z"].value == -0.0006 and params["entered_z"].unit == "m"


def test_the_shipped_file_is_canonical():
    path = default_library_path()
    models = ModelSet()
    lib = models.load(path)
    assert serialize(lib, path.resolve()) == path.read_bytes()
    root = etree.parse(str(path)).getroot()
    assert root.get("{http://www.w3.org/2001/XMLSchema-instance}schemaLocation").endswith("../metamodel/task.ecore")


def test_two_templates_for_one_type_is_a_located_error(tmp_path):
    target = tmp_path / "generators" / "lib.xmi"
    target.parent.mkdir()
    tree = etree.parse(str(default_library_path()))
    root = tree.getroot()
    templates = root.findall("templates")
    templates[1].set("taskType", "PegInHole")
    (tmp_path / "metamodel").symlink_to(default_library_path().parent.parent / "metamodel")
    tree.write(str(target), xml_declaration=True, encoding="UTF-8")
    with pytest.raises(TransformError) as info:
        load_library(target)
    err = info.value
    assert "second template for the task type PegInHole" in err.message
    assert err.line == templates[1].sourceline
    assert err.file == str(target)


def test_a_copy_of_the_library_loads(tmp_path):
    shutil.copy(default_library_path(), tmp_path / "lib.xmi")
    lib = load_library(tmp_path / "lib.xmi")
    assert len(template_for(lib, "PegInHole").primitives) == 12


def test_a_condition_reading_an_unlisted_sensor_is_a_located_error(tmp_path):
    target = tmp_path / "lib.xmi"
    tree = etree.parse(str(default_library_path()))
    prim = tree.getroot().find("templates").findall("primitives")[1]  # Table II row 1: sensors Ip Ig St Sa Sf
    assert prim.get("label") == "Transfer init to approach grasp"
    prim.set("sensors", "Ig St Sa Sf")
    tree.write(str(target), xml_declaration=True, encoding="UTF-8")
    with pytest.raises(TransformError) as info:
        load_library(target)
    err = info.value
    assert "reads the sensor(s) Ip in its conditions but does not list them" in err.message
    assert err.line == prim.sourceline
