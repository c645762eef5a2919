"""Cranfield end to end without the planner: the paper's plan (section V-B) over the
shipped example -> decomposition -> generated controllers and validation tests."""

from __future__ import annotations

import difflib
import subprocess
import sys
from pathlib import Path

from test_transform_cranfield import CRANFIELD, EXPECTED
from transform_models import build_graph

from highlap_mde._resources import data_dir
from highlap_mde.codegen import generate
from highlap_mde.transform import classify, decompose


def test_paper_plan_generates_controllers_that_pass_their_validation_tests(tmp_path: Path) -> None:
    arcs = [dict(active=e[2], passive=e[3], lds=e[4]) for e in EXPECTED]
    models, graph = build_graph(CRANFIELD, arcs, tmp_path)
    program = classify(graph)
    decompose(program)
    models.save(program, tmp_path / "cranfield.tasks.xmi")
    result = generate(tmp_path / "cranfield.tasks.xmi", tmp_path / "out")
    pkg = tmp_path / "out" / "cranfield"
    modules = sorted(p.name for p in pkg.glob("t*.py"))
    assert len(modules) == 9 and modules[0] == "t01_rt_1.py"
    assert str(pkg / "controller.py") in result.files
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(pkg)],
                         capture_output=True, text=True, cwd=tmp_path)
    assert run.returncode == 0, run.stdout[-3000:]
    assert " passed" in run.stdout and "failed" not in run.stdout


def _program(folder: Path, library: Path | None) -> Path:
    from highlap_mde.transform.library import load_library

    arcs = [dict(active=e[2], passive=e[3], lds=e[4]) for e in EXPECTED]
    models, graph = build_graph(CRANFIELD, arcs, folder)
    program = classify(graph)
    decompose(program, load_library(library, models) if library else None)
    return models.save(program, folder / "cranfield.tasks.xmi")


def test_editing_epsilon_in_the_skill_library_changes_exactly_the_epsilon_lines(tmp_path: Path) -> None:
    out = tmp_path / "out"
    generate(_program(tmp_path / "a", None), out, ["python_controller", "validation_tests"])
    before = {p.name: p.read_text() for p in (out / "cranfield").glob("*.py")}
    shipped = (data_dir("generators") / "skill_library.xmi").read_text(encoding="utf-8")
    edited = shipped.replace('<parameters name="epsilon" value="3.0"', '<parameters name="epsilon" value="3.5"')
    assert edited != shipped
    (tmp_path / "lib.xmi").write_text(edited, encoding="utf-8")
    result = generate(_program(tmp_path / "b", tmp_path / "lib.xmi"), out, ["python_controller", "validation_tests"])
    assert sorted(Path(w).name for w in result.written) == [f"t0{i}_rt_{i}.py" for i in range(1, 10)]
    for name, old in before.items():
        new = (out / "cranfield" / name).read_text()
        changed = [d for d in difflib.unified_diff(old.splitlines(), new.splitlines(), lineterm="", n=0)
                   if d[:1] in "+-" and not d.startswith(("+++", "---"))]
        if name.startswith("t0"):
            assert len(changed) == 2 and changed[0].startswith('-    "epsilon": 3.0,'), changed
            assert changed[1].startswith('+    "epsilon": 3.5,'), changed
        else:
            assert changed == []
