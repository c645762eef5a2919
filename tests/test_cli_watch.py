"""``highlap run MODEL --watch``: the stages re-run after each save of the model (from the
plan on) or of the skill library (from decompose on), and say which outputs changed."""

from __future__ import annotations

import argparse
import shutil
import threading
from pathlib import Path

import pytest

from highlap_mde.cli import main
from highlap_mde.commands import run as run_command
from highlap_mde.commands._common import Log
from highlap_mde.transform.library import default_library_path

MODELS = Path(__file__).resolve().parent / "models"
PUT_DOWN = MODELS / "tasks" / "put_down.assembly.xmi"
EPSILON = '  <parameters name="epsilon" value="3.5" unit="N"/>\n</assembly:Assembly>'


def _setup(tmp_path: Path) -> argparse.Namespace:
    """A copy of a model and of the skill library (with their metamodel beside them)."""
    (tmp_path / "metamodel").symlink_to(PUT_DOWN.parents[3] / "metamodel")
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    shutil.copy(PUT_DOWN, work / "put_down.assembly.xmi")
    (tmp_path / "generators").mkdir()
    shutil.copy(default_library_path(), tmp_path / "generators" / "skill_library.xmi")
    return argparse.Namespace(model=str(work / "put_down.assembly.xmi"), output=str(tmp_path / "out"), force=False,
                              library=str(tmp_path / "generators" / "skill_library.xmi"), watch=True, json=False,
                              debug=False, no_simulate=True)


def test_the_watch_loop_reruns_what_each_save_needs(tmp_path: Path) -> None:
    args = _setup(tmp_path)
    model, library = Path(args.model), Path(args.library)
    printed: list[str] = []

    def saves():  # what watchfiles would report after each save
        model.write_text(model.read_text().replace("</assembly:Assembly>", EPSILON))
        yield {(2, str(model))}
        library.write_text(library.read_text().replace('name="force_limit" value="100.0"',
                                                       'name="force_limit" value="90.0"'))
        yield {(2, str(library))}
        yield {(2, str(tmp_path / "unrelated.txt"))}

    outcome = run_command.watch(args, Log(quiet=True), changes=saves(), echo=printed.append)
    assert printed.pop(1).startswith("watching ")
    assert outcome.code == 0 and outcome.document == {"ok": True, "runs": 3, "failed_runs": 0,
                                                       "output": args.output}
    first, model_run, library_run = printed[0], printed[2], printed[4]
    assert "+ put_down.andor.xmi" in first and "+ generated/put_down/t01_rt_1.py" in first
    assert printed[1].startswith("changed: put_down.assembly.xmi: re-running from the plan")
    assert "~ put_down.tasks.xmi" in model_run and "~ generated/put_down/t01_rt_1.py" in model_run
    assert printed[3].startswith("changed: skill_library.xmi: re-running from decompose")
    assert "validate+plan" not in library_run and "put_down.andor.xmi" not in library_run.split("changed in")[1]
    assert "~ generated/put_down/t01_rt_1.py" in library_run
    assert len(printed) == 5  # the unrelated file ran nothing


def test_a_broken_save_is_reported_and_watching_goes_on(tmp_path: Path) -> None:
    args = _setup(tmp_path)
    model = Path(args.model)
    good = model.read_text()
    printed: list[str] = []

    def saves():
        model.write_text(good.replace('name="Block"', 'name="Block" colour="red"'))
        yield {(2, str(model))}
        model.write_text(good)
        yield {(2, str(model))}

    outcome = run_command.watch(args, Log(quiet=True), changes=saves(), echo=printed.append)
    assert printed.pop(1).startswith("watching ")
    assert outcome.document["runs"] == 2 and outcome.document["failed_runs"] == 1
    assert "put_down.assembly.xmi:" in printed[2] and "colour" in printed[2] and "watching:" in printed[2]
    assert "no output changed" in printed[4]


def test_watch_sees_a_real_save(tmp_path: Path) -> None:
    args = _setup(tmp_path)
    model = Path(args.model)
    stop = threading.Event()
    printed: list[str] = []
    saw_change = threading.Event()

    edited = model.read_text().replace("</assembly:Assembly>", EPSILON)

    def user() -> None:  # saves, once a second, until the watcher (started after its first run) reacts
        for _ in range(60):
            if saw_change.wait(timeout=1.0):
                return
            if len(printed) >= 2:
                model.write_text(edited)

    def echo(text: str) -> None:
        printed.append(text)
        if len(printed) > 3:
            saw_change.set()
            stop.set()

    result: list[object] = []
    thread = threading.Thread(target=lambda: result.append(run_command.watch(args, Log(quiet=True), stop=stop,
                                                                             echo=echo)))
    thread.start()
    saver = threading.Thread(target=user)
    saver.start()
    saw_change.wait(timeout=120)
    saver.join(timeout=5)
    stop.set()
    thread.join(timeout=60)
    assert not thread.is_alive()
    assert saw_change.is_set(), printed
    assert printed[2].startswith("changed: put_down.assembly.xmi") and "~ put_down.tasks.xmi" in printed[3]


def test_watch_and_json_do_not_go_together(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", str(PUT_DOWN), "--watch", "--json"]) == 2
    assert "--watch" in capsys.readouterr().err
