"""Diagnostics a person can read: one per missing document, long lists capped on the
terminal (the --json document keeps all)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from highlap_mde.cli import main
from highlap_mde.errors import TERMINAL_LIMIT

ROOT = Path(__file__).resolve().parents[1]
MOTOR = ROOT / "examples" / "motor" / "motor.assembly.xmi"


def test_a_moved_output_folder_is_one_diagnostic_per_missing_file(tmp_path: Path,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "a").mkdir()
    shutil.copy(MOTOR, tmp_path / "a" / "motor.assembly.xmi")
    assert main(["plan", str(tmp_path / "a" / "motor.assembly.xmi"), "-o", str(tmp_path / "a" / "out")]) == 0
    (tmp_path / "b").mkdir()
    moved = tmp_path / "b" / "out"
    shutil.move(tmp_path / "a" / "out", moved)
    plan = moved / "motor.andor.xmi"
    refs = plan.read_text().count("motor.assembly.xmi#")
    assert refs > 20
    capsys.readouterr()
    assert main(["validate", str(plan), "--json"]) == 1
    [d] = json.loads(capsys.readouterr().out)["diagnostics"]
    first = next(k for k, t in enumerate(plan.read_text().splitlines(), start=1) if "motor.assembly.xmi#" in t)
    assert d["line"] == first
    assert "the file '../motor.assembly.xmi' does not exist" in d["message"]
    assert f"{refs} references of this file point into it, the first here" in d["message"]


def test_the_terminal_shows_at_most_a_hundred_diagnostics(tmp_path: Path,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    text = MOTOR.read_text()
    head, sep, tail = text.partition("  <tools ")
    extra = "".join(f'  <tools name="t{k}" kind="jaw_gripper" color="red"/>\n' for k in range(150))
    model = tmp_path / "many.assembly.xmi"
    model.write_text(head + extra + sep + tail)
    assert main(["validate", str(model)]) == 1
    lines = capsys.readouterr().err.splitlines()
    assert sum(": error: " in line for line in lines) == TERMINAL_LIMIT
    assert "... and 50 more (50 error(s), 0 warning(s)); --json lists them all" in lines
    assert main(["validate", str(model), "--json"]) == 1
    assert len(json.loads(capsys.readouterr().out)["diagnostics"]) == 150
