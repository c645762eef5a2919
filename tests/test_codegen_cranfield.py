"""Cranfield end to end without the planner: the paper's plan (section V-B) over the
shipped example -> decomposition -> generated controllers and validation tests."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from test_transform_cranfield import CRANFIELD, EXPECTED
from transform_models import build_graph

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
    # 9 tasks x 5 invariant/run checks, 7 search checks (the Peg-In-Hole tasks), the program run
    assert " passed" in run.stdout and "failed" not in run.stdout
