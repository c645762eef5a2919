"""``highlap examples``: the shipped examples are listed and copied out with their metamodel."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from highlap_mde.cli import main
from highlap_mde.geometry.validation import has_errors, validate
from highlap_mde.model.resource import ModelSet


def test_examples_lists_the_shipped_ones(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["examples"]) == 0
    out = capsys.readouterr().out
    assert "cranfield: The Cranfield benchmark" in out and "motor: " in out
    assert main(["examples", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["ok"] and {e["name"] for e in doc["examples"]} == {"cranfield", "motor"}
    assert all(Path(e["model"]).is_file() for e in doc["examples"])


def test_copy_out_gives_a_valid_model_that_finds_its_metamodel(tmp_path: Path,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    dest = tmp_path / "mine"
    assert main(["examples", "cranfield", "-o", str(dest)]) == 0
    assert "highlap run" in capsys.readouterr().out
    model = dest / "cranfield.assembly.xmi"
    assert (dest / "README.md").is_file() and (dest / "metamodel" / "assembly.ecore").is_file()
    text = model.read_text(encoding="utf-8")
    assert 'xsi:schemaLocation="http://highlap-mde.org/assembly/1.0 metamodel/assembly.ecore"' in text
    assert not has_errors(validate(model))
    assert len(ModelSet().load(model).components) == 10


def test_copy_out_never_overwrites(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    dest = tmp_path / "mine"
    dest.mkdir()
    (dest / "motor.assembly.xmi").write_text("my edit")
    assert main(["examples", "motor", "-o", str(dest)]) == 1
    err = capsys.readouterr().err
    assert f"{dest / 'motor.assembly.xmi'}: error: exists already" in err
    assert (dest / "motor.assembly.xmi").read_text() == "my edit"
    assert not (dest / "metamodel").exists()


def test_unknown_example_is_bad_usage(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["examples", "nosuch", "-o", str(tmp_path / "x")]) == 2
    assert "the examples are: cranfield, motor" in capsys.readouterr().err
