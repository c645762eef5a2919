"""``highlap run``: every stage into one folder; what it says when a picture cannot be drawn."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from highlap_mde.cli import main

ROOT = Path(__file__).resolve().parents[1]
MOTOR = ROOT / "examples" / "motor" / "motor.assembly.xmi"


def test_run_says_when_it_writes_no_svg(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    import highlap_mde.codegen.graphviz as graphviz

    monkeypatch.setattr(graphviz.shutil, "which", lambda *a, **k: None)  # a machine without Graphviz
    assert main(["run", str(MOTOR), "-o", str(tmp_path), "--no-simulate"]) == 0
    out = capsys.readouterr().out
    assert "plan: Graphviz 'dot' is not installed: no SVG" in out
    assert not list(tmp_path.glob("*.svg")) and (tmp_path / "motor.andor.dot").is_file()
    assert main(["run", str(MOTOR), "-o", str(tmp_path), "--json", "--no-simulate"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["ok"] and "no SVG" in doc["stages"][0]["result"]["note"]
