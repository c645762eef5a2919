"""The command line contract (DESIGN section 5): exit codes 0/1/2, ``--json`` prints
exactly one JSON document on stdout, ``--help`` for every subcommand, never a traceback."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from highlap_mde import cli
from highlap_mde.cli import main

MODELS = Path(__file__).resolve().parent / "models"
VALID = MODELS / "valid" / "peg_in_block.assembly.xmi"
BROKEN = MODELS / "broken" / "unknown_attribute.assembly.xmi"
SUBCOMMANDS = [name for name, *_ in cli.COMMANDS()]


def run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    try:
        code = main(list(args))
    except SystemExit as exc:  # argparse: --help and usage errors
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out, err


def test_every_stage_has_a_subcommand() -> None:
    assert set(SUBCOMMANDS) >= {"validate", "plan", "classify", "decompose", "generate", "simulate", "run"}


@pytest.mark.parametrize("name", SUBCOMMANDS)
def test_help_of_each_subcommand(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, name, "--help")
    assert code == 0
    assert f"usage: highlap {name}" in out
    assert "--json" in out
    help_text = next(h for n, h, *_ in cli.COMMANDS() if n == name)
    assert len(help_text) > 20  # says what the command does
    assert help_text.split()[0] in " ".join(out.split())


def test_top_level_help_lists_the_subcommands(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "--help")
    assert code == 0
    for name in SUBCOMMANDS:
        assert name in out


@pytest.mark.parametrize("args", [[], ["frobnicate"], ["validate"], ["validate", "--no-such-option", "x.xmi"]])
def test_bad_usage_exits_2(args: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, *args)
    assert code == 2
    assert out == ""
    assert "usage:" in err


def test_validate_valid_model(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "validate", str(VALID))
    assert code == 0
    assert f"{VALID}: valid" in out


def test_validate_json_is_one_document(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "validate", "--json", str(VALID), str(BROKEN))
    assert code == 1
    document = json.loads(out)  # the whole of stdout is one JSON document
    assert set(document) == {"ok", "diagnostics"}
    assert document["ok"] is False
    (d,) = document["diagnostics"]
    assert set(d) == {"file", "line", "severity", "message", "path"}
    assert (d["file"], d["line"], d["severity"], d["path"]) == (str(BROKEN), 19, "error", "/components[Peg]")
    assert "unknown attribute 'colour'" in d["message"]


def test_validate_text_output_is_gcc_style(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "validate", str(BROKEN))
    assert code == 1
    assert err.startswith(f"{BROKEN}:19: error: unknown attribute 'colour' on Component")
    assert "[/components[Peg]]" in err
    assert "1 error(s)" in err


@pytest.mark.parametrize("content,message", [
    (b"\x00\xff\xfe garbage \x01", "malformed XML"),
    (b"<html><body/></html>", "wrong namespace"),
    (b"   \n\n ", "the file is empty"),
    (b"<?xml version='1.0'?>\n<a:Assembly xmlns:a='http://highlap-mde.org/assembly/1.0'", "truncated"),
])
def test_garbage_input(content: bytes, message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    file = tmp_path / "x.assembly.xmi"
    file.write_bytes(content)
    code, out, err = run(capsys, "validate", "--json", str(file))
    assert code == 1
    (d,) = json.loads(out)["diagnostics"]
    assert message in d["message"]
    assert d["line"] >= 1


@pytest.mark.parametrize("target", ["missing.assembly.xmi", "."])
def test_unreadable_input(target: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / target
    code, out, err = run(capsys, "validate", "--json", str(path))
    assert code == 1
    (d,) = json.loads(out)["diagnostics"]
    assert "cannot read the model" in d["message"]


@pytest.mark.parametrize("name", [n for n in SUBCOMMANDS if n not in ("validate", "examples")])
def test_other_subcommands_fail_cleanly_on_a_missing_model(name: str, tmp_path: Path,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, name, "--json", str(tmp_path / "missing.assembly.xmi"),
                         "-o", str(tmp_path / "out"))
    assert code == 1
    document = json.loads(out)
    assert document["ok"] is False


def test_internal_errors_are_one_line_without_traceback(monkeypatch: pytest.MonkeyPatch,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    from highlap_mde.geometry import validation  # what the command runs

    def boom(path: object, models: object = None) -> list[object]:
        raise RuntimeError("boom")

    monkeypatch.setattr(validation, "validate", boom)
    code, out, err = run(capsys, "validate", "--json", str(VALID))
    assert code == 1
    document = json.loads(out)
    assert "internal error: RuntimeError: boom" in document["error"]


def test_real_process(tmp_path: Path) -> None:
    """Once through a real interpreter: exit status, one JSON document, no traceback."""
    for path, status in ((VALID, 0), (MODELS / "broken" / "fits_radii_mismatch.assembly.xmi", 1)):
        proc = subprocess.run([sys.executable, "-m", "highlap_mde.cli", "validate", "--json", str(path)],
                              capture_output=True, text=True, timeout=120, cwd=tmp_path)
        assert proc.returncode == status, proc.stderr
        assert "Traceback" not in proc.stdout + proc.stderr
        document = json.loads(proc.stdout)
        assert document["ok"] is (status == 0)
        if status:
            assert document["diagnostics"][0]["line"] == 40
            assert "the radii do not match" in document["diagnostics"][0]["message"]


def test_every_json_document_has_ok(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    model = MODELS / "tasks" / "put_down.assembly.xmi"
    out = tmp_path / "out"
    calls = {
        "validate": [str(model)],
        "plan": [str(model), "-o", str(out)],
        "classify": [str(out / "put_down.andor.xmi")],
        "decompose": [str(out / "put_down.andor.xmi"), "-o", str(out)],
        "generate": [str(out / "put_down.tasks.xmi"), "-o", str(out / "generated")],
        "run": [str(model), "-o", str(tmp_path / "run"), "--no-simulate"],
        "examples": [],
    }
    assert set(calls) | {"simulate"} >= set(SUBCOMMANDS)
    for name, args in calls.items():
        code, stdout, err = run(capsys, name, *args, "--json")
        document = json.loads(stdout)
        assert code == 0 and document["ok"] is True, (name, err)
    code, stdout, _ = run(capsys, "generate", "--list-targets", "--json")
    assert code == 0 and json.loads(stdout)["ok"] is True


@pytest.mark.parametrize("name", SUBCOMMANDS)
def test_a_bad_option_after_a_subcommand_prints_its_usage(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, name, "x.xmi", "--no-such-option")
    assert code == 2 and out == ""
    assert err.startswith(f"usage: highlap {name} ")
    assert f"highlap {name}: error: unrecognized arguments: --no-such-option" in err
