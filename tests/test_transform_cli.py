"""``highlap classify`` and ``highlap decompose`` on saved plans."""

import json

import pytest
from transform_models import CASES, build_graph

from highlap_mde.cli import main
from highlap_mde.model.metamodel import metamodel
from highlap_mde.model.resource import ModelSet


def run_cli(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def plan_file(tmp_path):
    build_graph("blind_hole.assembly.xmi", CASES["blind_hole"][0], tmp_path)
    return tmp_path / "blind_hole.andor.xmi"


def test_classify_json(plan_file, capsys):
    code, out, _ = run_cli(capsys, "classify", str(plan_file), "--json")
    assert code == 0
    assert json.loads(out) == {"ok": True, "tasks": [{
        "name": "RT_1", "type": "Peg-In-Hole", "n": 1, "active": ["Peg"], "passive": ["Block"],
        "ssr": ["Peg.Shaft1 fits Block.Hole1"], "lds": "halfline", "tool": "jaw_gripper_1"}]}


def test_classify_text(plan_file, capsys):
    code, out, _ = run_cli(capsys, "classify", str(plan_file))
    assert code == 0
    assert out.strip() == "RT_1 = <Peg-In-Hole, {Peg; Block}, {Peg.Shaft1 fits Block.Hole1}, halfline, jaw_gripper_1>"


def test_decompose_writes_the_models_and_the_report(plan_file, tmp_path, capsys):
    out_dir = tmp_path / "out"
    code, out, err = run_cli(capsys, "decompose", str(plan_file), "-o", str(out_dir), "--json")
    assert code == 0, err
    doc = json.loads(out)
    task = doc["tasks"][0]
    assert task["type"] == "Peg-In-Hole" and len(task["primitives"]) == 12
    inserting = task["primitives"][9]
    assert inserting == {
        "label": "Inserting peg", "action": "HybridMove", "target": "assembly", "sensors": ["Ep", "Ig", "Ef", "Ip"],
        "start": "S_Ep(peg) = interrupt ∧ S_Ig(gripper) = on ∧ S_Ef(TCP) ≥ epsilon ∧ S_Ip(peg_tip.z) < entered_z",
        "goal": "S_Ep(peg) = no_peg ∨ S_Ip(peg_tip) = in_hole", "coc": "Tip", "cf": ["tx", "ty", "rx", "ry"]}
    assert task["primitives"][3]["action"] == "OperateTool" and task["primitives"][3]["target"] == "on"
    names = sorted(p.name for p in out_dir.iterdir())
    assert names == ["blind_hole.andor.xmi", "blind_hole.tasks.html", "blind_hole.tasks.md", "blind_hole.tasks.xmi",
                     "skill_library.xmi"]
    assert doc["files"] == [str(out_dir / n) for n in ("blind_hole.andor.xmi", "skill_library.xmi",
                                                       "blind_hole.tasks.xmi", "blind_hole.tasks.md",
                                                       "blind_hole.tasks.html")]
    program = ModelSet().load(out_dir / "blind_hole.tasks.xmi", expected="task.TaskProgram")
    assert program.tasks[0].hyperarc.eResource.uri.plain.endswith("out/blind_hole.andor.xmi")
    # the trace links stay inside the output folder: it does not depend on where the package lives
    assert program.tasks[0].primitives[0].template.eResource.uri.plain.endswith("out/skill_library.xmi")
    assert "| **Inserting peg** |" in (out_dir / "blind_hole.tasks.md").read_text()


def test_decompose_default_output_folder(plan_file, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run_cli(capsys, "decompose", str(plan_file))
    assert code == 0, err
    assert (tmp_path / "highlap-out" / "blind_hole" / "blind_hole.tasks.xmi").is_file()
    assert "1 robot tasks" in out


def test_missing_tool_exits_1_with_a_located_diagnostic_and_no_output(tmp_path, capsys):
    models, graph = build_graph("put_down.assembly.xmi", CASES["put_down"][0], tmp_path, save=False)
    # a copy of the assembly in which the block, which the plan moves, has no tool
    asm_file = tmp_path / "put_down.assembly.xmi"
    block = next(c for c in graph.assembly.components if c.name == "Block")
    block.tool = None
    models.save(graph.assembly, asm_file)
    models.save(graph, tmp_path / "put_down.andor.xmi")
    out_dir = tmp_path / "out"
    code, out, err = run_cli(capsys, "decompose", str(tmp_path / "put_down.andor.xmi"), "-o", str(out_dir), "--json")
    assert code == 1
    doc = json.loads(out)
    assert doc["ok"] is False
    diag = doc["diagnostics"][0]
    assert diag["file"].endswith("put_down.assembly.xmi") and diag["line"] > 1
    assert diag["path"] == "/components[Block]"
    assert "Traceback" not in err
    assert not out_dir.exists()


def test_a_task_model_is_not_an_input(plan_file, tmp_path, capsys):
    run_cli(capsys, "decompose", str(plan_file), "-o", str(tmp_path / "o"))
    code, out, err = run_cli(capsys, "classify", str(tmp_path / "o" / "blind_hole.tasks.xmi"))
    assert code == 1
    assert "expected an assembly model" in err and "Traceback" not in err


def test_classify_writes_when_asked(plan_file, tmp_path, capsys):
    code, _, _ = run_cli(capsys, "classify", str(plan_file), "-o", str(tmp_path / "c"))
    assert code == 0
    program = ModelSet().load(tmp_path / "c" / "blind_hole.tasks.xmi", expected="task.TaskProgram")
    assert program.tasks[0].type is metamodel().task.TaskType.PegInHole
    assert len(program.tasks[0].primitives) == 0
