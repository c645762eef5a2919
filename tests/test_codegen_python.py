"""The python_controller and validation_tests targets on a hand-built Table II program."""

from __future__ import annotations

import ast
import difflib
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from codegen_models import build_program, save_program

from highlap_mde.cli import main
from highlap_mde.codegen import generate

PY = [sys.executable]
RUFF = shutil.which("ruff") or str(Path(sys.executable).with_name("ruff"))
ROOT = Path(__file__).resolve().parents[1]


def _tree(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and "__pycache__" not in p.parts}


@pytest.fixture
def demo(tmp_path: Path) -> Path:
    tasks = save_program(tmp_path)
    generate(tasks, tmp_path / "out")
    return tmp_path


def test_one_module_per_task_and_a_controller(demo: Path) -> None:
    pkg = demo / "out" / "demo"
    assert sorted(p.name for p in pkg.glob("*.py")) == ["__init__.py", "controller.py", "t01_rt_1.py"]
    text = (pkg / "t01_rt_1.py").read_text()
    assert "# Generated from demo.tasks.xmi by highlap-mde" in text
    assert "Do not edit outside user-code regions; regenerate with `highlap generate`." in text
    # Table II reads in it: one call per primitive, conditions over sensor readings
    assert text.count("    Primitive(\n") == 11
    assert 'Ef("gripper") >= param("epsilon"),' in text
    # the pose written once, in FRAMES, with keyword arguments; the Move names it
    assert '    "assembly": Frame(z=0.13, qw=0.0, qx=1.0),\n' in text
    assert 'HybridMove("assembly", FRAMES["assembly"], speed=0.01),' in text
    assert 'successors=("Inserting peg", "Transfer hole to depart hole"),' in text
    assert (pkg / "tests" / "test_demo_tasks.py").is_file()


def test_generated_code_compiles_lints_and_imports_only_the_runtime(demo: Path) -> None:
    pkg = demo / "out" / "demo"
    files = sorted(str(p) for p in pkg.rglob("*.py"))
    subprocess.run([*PY, "-m", "py_compile", *files], check=True)
    lint = subprocess.run([RUFF, "check", "--no-cache", "--config", str(ROOT / "pyproject.toml"),
                           "--config", "lint.isort.known-first-party = ['highlap_mde']", str(pkg)],
                          capture_output=True, text=True)
    assert lint.returncode == 0, lint.stdout + lint.stderr
    fmt = subprocess.run([RUFF, "format", "--check", "--no-cache", "--config", str(ROOT / "pyproject.toml"), str(pkg)],
                         capture_output=True, text=True)
    assert fmt.returncode == 0, fmt.stdout + fmt.stderr
    for f in pkg.glob("*.py"):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 0:
                assert node.module == "highlap_mde.runtime" or node.module in sys.stdlib_module_names, \
                    f"{f.name} imports {node.module}"
            elif isinstance(node, ast.Import):
                for alias in node.names:
                    assert alias.name.split(".")[0] in sys.stdlib_module_names, f"{f.name} imports {alias.name}"


def test_generating_twice_gives_identical_bytes(demo: Path, tmp_path: Path) -> None:
    first = _tree(demo / "out")
    result = generate(demo / "demo.tasks.xmi", demo / "out")
    assert result.written == [] and len(result.unchanged) == len(result.files)
    generate(demo / "demo.tasks.xmi", tmp_path / "again")
    assert _tree(tmp_path / "again") == first


def test_editing_epsilon_changes_exactly_the_affected_line(demo: Path) -> None:
    module = demo / "out" / "demo" / "t01_rt_1.py"
    before = module.read_text().splitlines()
    save_program(demo, epsilon=3.5)
    result = generate(demo / "demo.tasks.xmi", demo / "out")
    # the task module and the Table II reports show epsilon; nothing else changes
    assert sorted(Path(w).name for w in result.written) == ["demo.tasks.html", "demo.tasks.md", "t01_rt_1.py"]
    after = module.read_text().splitlines()
    changed = [line for line in difflib.unified_diff(before, after, lineterm="", n=0)
               if line[:1] in "+-" and not line.startswith(("+++", "---"))]
    assert changed == ['-    "epsilon": 2.0,  # N: contact force threshold',
                       '+    "epsilon": 3.5,  # N: contact force threshold']


def test_user_region_survives_a_model_edit(demo: Path) -> None:
    module = demo / "out" / "demo" / "t01_rt_1.py"
    module.write_text(module.read_text().replace("    # region user: after\n",
                                                 "    # region user: after\n    report.message += ' (checked)'\n"))
    save_program(demo, epsilon=4.0)
    generate(demo / "demo.tasks.xmi", demo / "out")
    text = module.read_text()
    assert '"epsilon": 4.0' in text and "report.message += ' (checked)'" in text


def test_generated_validation_tests_pass(demo: Path) -> None:
    # the demo is a hand-built task model, not a product of the workcell: its home pose
    # (0.2, 0, 0.3) lies out of the Panda's reach with the jaws as the tasks hold them, so
    # its generated physics test (marked slow) is left out here; the kinematic tests run
    run = subprocess.run([*PY, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-m", "not slow",
                          str(demo / "out" / "demo")],
                         capture_output=True, text=True, cwd=demo)
    assert run.returncode == 0, run.stdout[-3000:]
    assert "7 passed" in run.stdout


def test_generated_validation_tests_catch_a_broken_model(tmp_path: Path) -> None:
    prog = build_program()
    grasp = prog.tasks[0].primitives[1]
    grasp.sensors.remove(next(s for s in grasp.sensors if s.name == "Ep"))  # the goal reads Ep
    far = prog.tasks[0].primitives[0].action.frame
    far.x = 2.0  # out of reach
    from highlap_mde.model.resource import ModelSet

    ms = ModelSet()
    ms.save(prog.assembly, tmp_path / "demo.assembly.xmi")
    ms.save(prog, tmp_path / "demo.tasks.xmi")
    generate(tmp_path / "demo.tasks.xmi", tmp_path / "out")
    run = subprocess.run([*PY, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(tmp_path / "out" / "demo")],
                         capture_output=True, text=True, cwd=tmp_path)
    assert run.returncode == 1
    assert "test_conditions_reference_declared_sensors" in run.stdout
    assert "test_move_targets_are_reachable_in_the_workcell" in run.stdout
    assert "not among the primitive's sensors" in run.stdout


def test_controller_main_runs_on_the_kinematic_robot(demo: Path) -> None:
    run = subprocess.run([*PY, "-m", "demo.controller"], capture_output=True, text=True, cwd=demo / "out")
    assert run.returncode == 0, run.stderr
    report = json.loads(run.stdout)
    assert report["ok"] and report["tasks"][0]["primitives"][-1]["label"] == "Transfer to depart assembly"


def test_class_diagram_of_the_metamodel(tmp_path: Path) -> None:
    generate(save_program(tmp_path), tmp_path / "out", ["class_diagram"])
    puml = (tmp_path / "out" / "metamodel" / "metamodel.puml").read_text()
    assert "@startuml metamodel" in puml and "abstract class task.PrimitiveSpec" in puml
    assert "task.PrimitiveSpec <|-- task.SkillPrimitive" in puml
    assert 'task.RobotTask *-- "[0..*]" task.SkillPrimitive : primitives' in puml
    dot = (tmp_path / "out" / "metamodel" / "metamodel.dot").read_text()
    assert '"task.SkillPrimitive" -> "task.PrimitiveSpec" [arrowhead=empty];' in dot


def test_class_diagram_svg_with_graphviz(tmp_path: Path, graphviz: str) -> None:
    generate(save_program(tmp_path), tmp_path / "out", ["class_diagram"])
    assert (tmp_path / "out" / "metamodel" / "metamodel.svg").read_text().lstrip().startswith("<?xml")


def test_cli_json_and_refusal(demo: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["generate", str(demo / "demo.tasks.xmi"), "-o", str(demo / "out"), "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0 and doc["written"] == 0 and doc["removed"] == 0 and doc["unchanged"] == len(doc["files"])
    controller = demo / "out" / "demo" / "controller.py"
    controller.write_text(controller.read_text().replace('NAME = "demo"', 'NAME = "mine"'))
    code = main(["generate", str(demo / "demo.tasks.xmi"), "-o", str(demo / "out"), "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert code == 1 and "edited by hand" in doc["diagnostics"][0]["message"]
    assert main(["generate", str(demo / "demo.tasks.xmi"), "-o", str(demo / "out"), "--force"]) == 0
    assert 'NAME = "demo"' in controller.read_text()


def test_targets_are_registered_in_a_fresh_process() -> None:
    run = subprocess.run([*PY, "-m", "highlap_mde.cli", "generate", "--list-targets", "--json"],
                         capture_output=True, text=True)
    targets = json.loads(run.stdout)["targets"]
    assert {"python_controller", "validation_tests", "class_diagram", "task_report"} <= set(targets)


def test_class_diagram_shows_every_class_of_the_current_metamodel(tmp_path: Path) -> None:
    from highlap_mde.model.metamodel import metamodel

    generate(build_program(), tmp_path, ["class_diagram"])
    puml = (tmp_path / "metamodel" / "metamodel.puml").read_text()
    for pkg in metamodel().packages():
        for c in pkg.epackage.eClassifiers:
            kind = "enum" if c.eClass.name == "EEnum" else "class"
            assert f"{kind} {pkg.name}.{c.name}" in puml, f"{pkg.name}.{c.name} missing"
            for f in getattr(c, "eStructuralFeatures", []):
                assert f.name in puml


def test_a_refusal_in_one_folder_writes_nothing_in_another(demo: Path) -> None:
    from highlap_mde.errors import CodegenError

    generate(demo / "demo.tasks.xmi", demo / "out", ["python_controller", "class_diagram"])
    puml = demo / "out" / "metamodel" / "metamodel.puml"
    puml.write_text(puml.read_text() + "' mine\n")
    save_program(demo, epsilon=7.0)
    with pytest.raises(CodegenError, match="edited by hand"):
        generate(demo / "demo.tasks.xmi", demo / "out", ["python_controller", "class_diagram"])
    assert '"epsilon": 2.0' in (demo / "out" / "demo" / "t01_rt_1.py").read_text()


def test_cli_default_output_is_highlap_out_never_generated(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    tasks = save_program(tmp_path / "models")
    work = tmp_path / "work"
    (work / "generated" / "demo").mkdir(parents=True)
    committed = work / "generated" / "demo" / "controller.py"
    committed.write_text("# committed output\n")
    monkeypatch.chdir(work)
    assert main(["generate", str(tasks)]) == 0
    assert committed.read_text() == "# committed output\n"
    assert (work / "highlap-out" / "demo" / "generated" / "demo" / "controller.py").is_file()
    assert "highlap-out/demo/generated" in capsys.readouterr().err


def test_numbers_are_printed_at_the_precision_that_means_something() -> None:
    from highlap_mde.codegen.pyexpr import pyfloat

    assert pyfloat(-0.07199999999999998) == "-0.072"
    assert pyfloat(0.0002999999999999999) == "0.0003"
    assert pyfloat(0.7071067811865476) == "0.707106781"
    assert pyfloat(-1e-12) == "0.0" and pyfloat(2) == "2.0"


def test_output_that_is_no_python_is_a_codegen_error() -> None:
    from highlap_mde.codegen.formatting import format_python
    from highlap_mde.errors import CodegenError

    assert format_python("x=( 1,2 )\n") == "x = (1, 2)\n"
    with pytest.raises(CodegenError, match="the output of python_controller/task.py.j2 is not valid Python"):
        format_python("def f(:\n", "python_controller/task.py.j2")


def test_refusal_names_the_first_edited_line_and_force_keeps_the_edit(demo: Path,
                                                                     capsys: pytest.CaptureFixture[str]) -> None:
    controller = demo / "out" / "demo" / "controller.py"
    original = controller.read_text()
    edited = original.replace('NAME = "demo"', 'NAME = "mine"')
    line = next(k for k, t in enumerate(edited.splitlines(), start=1) if t == 'NAME = "mine"')
    assert line > 1
    controller.write_text(edited)
    assert main(["generate", str(demo / "demo.tasks.xmi"), "-o", str(demo / "out")]) == 1
    err = capsys.readouterr().err
    assert f"{controller}:{line}: error: refusing to overwrite: its generated part was edited by hand " \
           f"(the first edited line: 'NAME = \"mine\"')" in err
    assert controller.read_text() == edited
    assert main(["generate", str(demo / "demo.tasks.xmi"), "-o", str(demo / "out"), "--force", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    kept = controller.with_name("controller.py.orig")
    assert doc["ok"] and doc["kept"] == [str(kept)]
    assert kept.read_text() == edited and controller.read_text() == original
    controller.write_text(edited)  # a second forced run keeps the older copy too
    assert main(["generate", str(demo / "demo.tasks.xmi"), "-o", str(demo / "out"), "--force"]) == 0
    assert kept.read_text() == edited and controller.with_name("controller.py.orig.1").read_text() == edited


def test_a_file_equal_to_the_fresh_generation_is_no_hand_edit(demo: Path) -> None:
    from highlap_mde.codegen.engine import MANIFEST

    record = demo / "out" / "demo" / MANIFEST
    doc = json.loads(record.read_text())
    doc["files"]["controller.py"]["sha256"] = "0" * 64  # a record from another generator version
    record.write_text(json.dumps(doc))
    assert main(["generate", str(demo / "demo.tasks.xmi"), "-o", str(demo / "out")]) == 0
    assert not (demo / "out" / "demo" / "controller.py.orig").exists()
