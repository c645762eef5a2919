"""A step the skill library cannot decompose is completed by hand in the task model:
decompose keeps the hand-written primitives, generate generates them, the controller
runs them on the kinematic robot; without them generate refuses and the runtime never
reports the step as done."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from highlap_mde.cli import main
from highlap_mde.model.resource import ModelSet
from highlap_mde.runtime import Status
from highlap_mde.runtime.kinematic import KinematicRobot
from highlap_mde.runtime.program import TaskSpec
from highlap_mde.runtime.runner import run_program

MODELS = Path(__file__).resolve().parent / "models"
#: a block slid into a corner with two 'against' SSRs and no 'coplanar' one: LDS quadrant,
#: which no row of Table I classifies (Alignment needs a coplanar SSR)
SLIDE = MODELS / "handwritten" / "slide.assembly.xmi"
#: the same parts with the coplanar SSR: an Alignment the library decomposes, whose
#: primitives the "user" copies by hand into the unclassified task
CORNER = MODELS / "tasks" / "corner.assembly.xmi"


def _decompose(model: Path, out: Path, capsys: pytest.CaptureFixture[str]) -> dict:
    assert main(["decompose", str(model), "-o", str(out), "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def _hand_written(corner_tasks: Path) -> str:
    """The task content a user writes in Eclipse: frames, parameters and primitives with
    the metamodel's classes (here those of the decomposed Alignment, without the trace
    links to the library, which hand-written primitives do not have)."""
    text = corner_tasks.read_text()
    body = text[text.index("<tasks "):text.index("</tasks>")]
    parts = re.findall(r"(    <(?:frames|parameters|primitives)\b.*?\n    </(?:frames|parameters|primitives)>\n"
                       r"|    <(?:frames|parameters|primitives)\b[^\n]*/>\n)", body, re.S)
    return re.sub(r"\s*<template href=\"[^\"]*\"/>", "", "".join(parts))


def _completed_by_hand(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> tuple[dict, Path, str]:
    """The slide decomposed into ``tmp_path/slide`` (its task unclassified), then completed
    by hand in its task model: (the corner's decompose document, that task model, its text)."""
    corner = _decompose(CORNER, tmp_path / "corner", capsys)
    _decompose(SLIDE, tmp_path / "slide", capsys)
    tasks = tmp_path / "slide" / "slide.tasks.xmi"
    edited = tasks.read_text().replace("    <hyperarc ", _hand_written(tmp_path / "corner" / "corner.tasks.xmi")
                                       + "    <hyperarc ", 1)
    tasks.write_text(edited)
    return corner, tasks, edited


def test_without_hand_written_primitives_generate_refuses(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    doc = _decompose(SLIDE, tmp_path, capsys)
    assert doc["tasks"][0]["type"] == "unclassified" and doc["tasks"][0]["primitives"] == []
    tasks = tmp_path / "slide.tasks.xmi"
    line = next(k for k, t in enumerate(tasks.read_text().splitlines(), start=1) if "<tasks " in t)
    assert main(["generate", str(tasks), "-o", str(tmp_path / "gen")]) == 1
    err = capsys.readouterr().err
    assert (f"{tasks}:{line}: error: RT_1 (Unclassified: Block -> Corner; SSRs: Block.Bottom against Corner.Floor, "
            f"Block.Left against Corner.Wall) has no skill primitives") in err
    assert not (tmp_path / "gen").exists()


def test_a_task_without_primitives_is_never_reported_as_done() -> None:
    robot = KinematicRobot()
    report = run_program(robot, "demo", [TaskSpec("RT_1", "Unclassified", primitives=())])
    assert not report.ok
    assert report.tasks[0].status is Status.NOT_EXECUTABLE and "no skill primitives" in report.tasks[0].message


def test_hand_written_primitives_are_kept_generated_and_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    corner, tasks, _ = _completed_by_hand(tmp_path, capsys)
    out = tasks.parent
    assert main(["validate", str(tasks)]) == 0
    capsys.readouterr()
    # decompose again (the plan is made anew): the hand-written primitives stay, marked so
    doc = _decompose(SLIDE, out, capsys)
    labels = [p["label"] for p in doc["tasks"][0]["primitives"]]
    assert labels == [p["label"] for p in corner["tasks"][0]["primitives"]] and len(labels) > 5
    assert doc["handwritten"] == ["RT_1"] and doc["orphaned"] == []
    program = ModelSet().load(tasks)
    assert program.tasks[0].userPrimitives is True and program.tasks[0].type.name == "Unclassified"
    assert all(sp.template is None for sp in program.tasks[0].primitives)
    assert "written by hand in the task model" in (out / "slide.tasks.md").read_text()
    # generated like any other task, and run on the kinematic robot
    assert main(["generate", str(tasks), "-o", str(out / "gen")]) == 0
    run = subprocess.run([sys.executable, "-m", "slide.controller"], capture_output=True, text=True, cwd=out / "gen")
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    report = json.loads(run.stdout)
    assert report["ok"] and [p["label"] for p in report["tasks"][0]["primitives"]][-len(labels):] == labels
    tests = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(out / "gen" / "slide")],
                           capture_output=True, text=True, cwd=out / "gen")
    assert tests.returncode == 0, tests.stdout[-3000:]


def test_hand_written_primitives_of_a_task_the_plan_lost_are_orphaned(tmp_path: Path,
                                                                      capsys: pytest.CaptureFixture[str]) -> None:
    _, tasks, edited = _completed_by_hand(tmp_path, capsys)
    out = tasks.parent
    # the plan changes: the block is now the passive part (the model's roles swapped)
    swapped = tmp_path / "slide.assembly.xmi"
    swapped.write_text(SLIDE.read_text().replace('fixed="true"', 'fixed="false"', 1)
                       .replace('<components xmi:id="Block" name="Block"', '<components xmi:id="Block" name="Block" '
                                'fixed="true"', 1))
    assert main(["decompose", str(swapped), "-o", str(out), "--json"]) == 0
    captured = capsys.readouterr()
    doc = json.loads(captured.out)
    assert [o["name"] for o in doc["orphaned"]] == ["RT_1"] and doc["handwritten"] == []
    kept = Path(doc["orphaned_file"])
    assert kept.name == "slide.tasks.xmi.orphaned" and kept.read_text() == edited
    assert "has hand-written primitives but the plan has no such task any more" in captured.err
    assert "Orphaned hand-written primitives" in (out / "slide.tasks.md").read_text()


def test_hand_written_primitives_survive_a_plan_whose_hyperarcs_changed(tmp_path: Path,
                                                                       capsys: pytest.CaptureFixture[str]) -> None:
    _, tasks, text = _completed_by_hand(tmp_path, capsys)
    out = tasks.parent
    tasks.write_text(text.replace('slide.andor.xmi#hyperarc1"', 'slide.andor.xmi#hyperarc99"'))  # a trace link gone
    assert main(["validate", str(tasks)]) == 1  # the previous model no longer loads as it is
    capsys.readouterr()
    doc = _decompose(SLIDE, out, capsys)
    assert doc["handwritten"] == ["RT_1"] and len(doc["tasks"][0]["primitives"]) > 5
    assert sorted(p.name for p in out.iterdir() if p.name.startswith(".")) == []  # no temporary file left
