"""`highlap simulate` and its report layer: the generated package runs unchanged on a
backend, the report says what each primitive did, pictures are written, bad input is
a clear error. These run on the kinematic test robot (and a tiny pybullet scene for
the pictures); the physics runs are in tests/test_sim_cranfield.py."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import pytest
from codegen_models import save_program

from highlap_mde.cli import main
from highlap_mde.errors import SimulationError
from highlap_mde.runtime import Frame, KinematicRobot
from highlap_mde.simreport import PartState, load_program, simulate
from highlap_mde.simreport.simulate import SimulationSettings

ROOT = Path(__file__).resolve().parents[1]
CRANFIELD = ROOT / "generated" / "cranfield"

PRIMITIVE_KEYS = {"label", "action", "target", "status", "condition", "sim_seconds", "steps", "peak_force",
                  "peak_torque", "message"}


def _json(capsys: pytest.CaptureFixture[str]) -> dict[str, Any]:
    out = capsys.readouterr().out
    doc: dict[str, Any] = json.loads(out)
    return doc


def test_simulate_runs_the_generated_package_and_reports_every_primitive(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["simulate", str(CRANFIELD), "--backend", "kinematic", "-o", str(tmp_path / "sim"), "--json"])
    doc = _json(capsys)
    assert code == 0, doc.get("failure")
    assert doc["ok"] is True and doc["program"] == "cranfield" and doc["seed"] == 0
    assert [t["name"] for t in doc["tasks"]] == [f"RT_{i}" for i in range(1, 10)]
    for task in doc["tasks"]:
        assert {"name", "type", "ok", "sim_seconds", "peak_force", "primitives", "search_steps"} <= set(task)
        assert task["ok"] and task["sim_seconds"] > 0.0
        assert all(set(p) == PRIMITIVE_KEYS for p in task["primitives"])
        # every primitive but a one-step action was ended by a named condition
        assert all(p["condition"] for p in task["primitives"] if p["status"] == "ok")
        assert (tmp_path / "sim" / task["plot"]).stat().st_size > 10_000
    assert doc["parts_measured"] is False and doc["parts"] == []
    assert doc["real_time_factor"] > 0
    saved = json.loads((tmp_path / "sim" / "report.json").read_text())
    assert saved["tasks"] == doc["tasks"]
    page = (tmp_path / "sim" / "report.html").read_text()
    assert "Inserting peg" in page and 'src="plots/RT_3.png"' in page


def test_one_task_runs_alone(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["simulate", str(CRANFIELD), "--backend", "kinematic", "--task", "3", "-o", str(tmp_path), "--json"])
    doc = _json(capsys)
    assert code == 0 and [t["name"] for t in doc["tasks"]] == ["RT_3"] and doc["task"] == 3


def test_a_task_model_is_generated_then_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    tasks = save_program(tmp_path)
    code = main(["simulate", str(tasks), "--backend", "kinematic", "-o", str(tmp_path / "sim"), "--json"])
    doc = _json(capsys)
    assert code == 0 and doc["program"] == "demo" and len(doc["tasks"]) == 1
    labels = [p["label"] for p in doc["tasks"][0]["primitives"]]
    assert "Inserting peg" in labels


class _Emergency(KinematicRobot):
    """The emergency input goes on after ``after`` control steps of the run."""

    def __init__(self, after: int) -> None:
        super().__init__()
        self.after = after
        self.steps = 0

    def step(self) -> None:
        super().step()
        self.steps += 1
        if self.steps == self.after:
            self.press_emergency()


def test_a_failure_names_the_primitive_status_and_condition(tmp_path: Path) -> None:
    program = load_program(CRANFIELD)
    robot = _Emergency(after=700)
    result = simulate(program, robot, None, tmp_path, SimulationSettings(backend="kinematic"))
    doc = result.document
    assert doc["ok"] is False
    failure = doc["failure"]
    assert failure["status"] == "emergency" and failure["condition"] == "S_Sa(emergency) = On"
    task = next(t for t in doc["tasks"] if not t["ok"])
    assert task["primitives"][-1]["label"] == failure["primitive"]
    # the emergency ended the primitive in the control step it was raised
    assert sum(p["steps"] for t in doc["tasks"] for p in t["primitives"]) == 700
    assert doc["not_run"], "the tasks after the failed one do not run"


def test_the_cli_exits_1_with_the_failing_primitive(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    import highlap_mde.runtime.kinematic as kinematic

    monkeypatch.setattr(kinematic, "KinematicRobot", lambda: _Emergency(after=1000))
    code = main(["simulate", str(CRANFIELD), "--backend", "kinematic", "-o", str(tmp_path / "sim")])
    err = capsys.readouterr().err
    assert code == 1
    failure = json.loads((tmp_path / "sim" / "report.json").read_text())["failure"]
    assert failure["task"] == "RT_2" and failure["primitive"] not in ("", "home")
    assert f"RT_2: '{failure['primitive']}' ended emergency: S_Sa(emergency) = On" in err


class _Exploding(KinematicRobot):
    def __init__(self, after: int) -> None:
        super().__init__()
        self.after, self.steps = after, 0

    def step(self) -> None:
        super().step()
        self.steps += 1
        if self.steps == self.after:
            raise RuntimeError("joint 3 beyond its limit")


def test_a_backend_exception_ends_the_run_reported_not_raised(tmp_path: Path) -> None:
    result = simulate(load_program(CRANFIELD), _Exploding(after=1500), None, tmp_path,
                      SimulationSettings(backend="kinematic"))
    failure = result.document["failure"]
    assert result.document["ok"] is False and failure["status"] == "error"
    assert "joint 3 beyond its limit" in failure["message"] and failure["task"] == "RT_2"
    assert [t["ok"] for t in result.document["tasks"]] == [True, False]
    assert (tmp_path / "report.json").is_file()


class _BoxScene:
    """A pybullet scene of one box on a plane, rendered offscreen; the box is the only part."""

    def __init__(self, name: str, offset_mm: float = 0.0) -> None:
        import pybullet as p
        import pybullet_data

        self.p = p
        self.client = p.connect(p.DIRECT)
        p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=self.client)
        p.loadURDF("plane.urdf", physicsClientId=self.client)
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.05] * 3, physicsClientId=self.client)
        visual = p.createVisualShape(p.GEOM_BOX, halfExtents=[0.05] * 3, rgbaColor=[0.8, 0.3, 0.2, 1],
                                     physicsClientId=self.client)
        self.box = p.createMultiBody(0.2, shape, visual, basePosition=[0, 0, 0.05], physicsClientId=self.client)
        self.offset = offset_mm / 1000.0
        self.name = name
        self.renders: list[tuple[int, int]] = []

    def parts(self) -> list[PartState]:
        pos, q = self.p.getBasePositionAndOrientation(self.box, physicsClientId=self.client)
        pose = Frame(pos[0], pos[1], pos[2], q[3], q[0], q[1], q[2])
        return [PartState(self.name, pose, Frame(self.offset, 0.0, 0.05), Frame(self.offset, 0.2, 0.05)),
                PartState("Elsewhere", Frame(1.0, 1.0, 0.0), Frame(), Frame(1.0, 1.0, 0.0))]

    def render(self, width: int, height: int) -> Any:
        import numpy as np

        p = self.p
        self.renders.append((width, height))
        view = p.computeViewMatrix([0.4, -0.4, 0.4], [0, 0, 0.05], [0, 0, 1])
        proj = p.computeProjectionMatrixFOV(50, width / height, 0.01, 3)
        _, _, rgba, _, _ = p.getCameraImage(width, height, view, proj, renderer=p.ER_TINY_RENDERER,
                                            physicsClientId=self.client)
        return np.reshape(np.asarray(rgba, dtype=np.uint8), (height, width, 4))[:, :, :3]

    def close(self) -> None:
        self.p.disconnect(self.client)


def test_keyframes_video_and_part_errors(tmp_path: Path) -> None:
    import imageio.v3 as iio

    scene = _BoxScene("Spacer2")  # the part of RT_3: the box stands for it
    try:
        settings = SimulationSettings(backend="kinematic", task=3, video=tmp_path / "run.gif", video_hz=2.0,
                                      keyframe_size=(160, 120), video_size=(80, 60))
        result = simulate(load_program(CRANFIELD), KinematicRobot(), scene, tmp_path / "sim", settings)
    finally:
        scene.close()
    doc = result.document
    assert doc["ok"] is True, doc["failure"]
    # only the parts the run places are judged (not one a later task would place)
    assert doc["parts"] == [{"name": "Spacer2", "position_error_mm": 0.0, "angle_error_deg": 0.0,
                             "dropped": False, "in_place": True}]
    keyframe = tmp_path / "sim" / doc["tasks"][0]["keyframe"]
    image = iio.imread(keyframe)
    assert image.shape == (120, 160, 3) and image.std() > 5.0, "the keyframe shows the scene, not a blank"
    video = iio.imread(tmp_path / "run.gif", index=None)
    assert video.shape[1:] == (60, 80, 3)
    sim = doc["tasks"][0]["sim_seconds"]
    assert abs(scene.renders.count((80, 60)) - sim * 2.0) <= 2, "pictures at 2 Hz of sim time"
    listed = {Path(f["path"]).name: f["bytes"] for f in doc["files"]}
    assert {"RT_3.png", "run.gif", "report.json", "report.html"} <= set(listed)
    assert all(size > 0 for size in listed.values())


def test_a_part_off_its_pose_fails_the_run(tmp_path: Path) -> None:
    scene = _BoxScene("Sideplate1", offset_mm=3.0)
    try:
        result = simulate(load_program(CRANFIELD), KinematicRobot(), scene, tmp_path,
                          SimulationSettings(backend="kinematic", task=1, keyframes=False, plots=False))
    finally:
        scene.close()
    doc = result.document
    assert doc["ok"] is False and doc["parts"][0]["in_place"] is False
    assert doc["parts"][0]["position_error_mm"] == pytest.approx(3.0, abs=0.01)
    assert doc["failure"]["status"] == "not_in_place" and "Sideplate1" in doc["failure"]["message"]


def test_part_state_dropped() -> None:
    assembled, supply = Frame(0, 0, 0.05), Frame(0, 0.2, 0.05)
    assert not PartState("A", supply, assembled, supply).dropped  # never picked: still supplied
    assert PartState("A", Frame(0.1, 0.1, 0.0), assembled, supply).dropped
    assert not PartState("A", Frame(0.0002, 0, 0.05), assembled, supply).dropped
    assert not PartState("A", Frame(0.1, 0.1, 0.0), assembled, supply, held=True).dropped
    turned = Frame(0, 0, 0.05, 0.99984769515, 0.0174524064, 0.0, 0.0)  # 2 degrees about x
    assert PartState("A", turned, assembled, supply).angle_error_deg == pytest.approx(2.0, abs=1e-6)
    assert not PartState("A", turned, assembled, supply).in_place
    assert not PartState("A", turned, assembled, supply).dropped  # misaligned in the product, not lost


@pytest.mark.parametrize("argv, code, message", [
    (["--noise", "2"], 2, "write MM,DEG"),
    (["--video", "x.avi"], 2, ".gif or .mp4"),
    (["--task", "12"], 2, "tasks 1..9"),
    (["--noise", "1,1"], 2, "need --backend workcell"),
])
def test_bad_usage_is_exit_2(argv: list[str], code: int, message: str, tmp_path: Path,
                             capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", str(CRANFIELD), "--backend", "kinematic", "-o", str(tmp_path), *argv]) == code
    assert message in capsys.readouterr().err
    assert not (tmp_path / "report.json").exists()


def test_a_folder_without_a_program_is_a_located_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", str(tmp_path), "--backend", "kinematic"]) == 1
    assert f"{tmp_path}" in capsys.readouterr().err


def test_a_broken_user_region_is_located(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    broken = tmp_path / "cranfield"
    shutil.copytree(CRANFIELD, broken, ignore=shutil.ignore_patterns("tests", "__pycache__"))
    task = broken / "t04_rt_4.py"
    lines = task.read_text().splitlines(keepends=True)
    at = next(i for i, line in enumerate(lines) if line.startswith("# region user: imports")) + 1
    lines.insert(at, "import not_a_module_anywhere\n")
    task.write_text("".join(lines))
    with pytest.raises(SimulationError) as err:
        load_program(broken)
    assert err.value.file == str(task) and err.value.line == at + 1
    assert main(["simulate", str(broken), "--backend", "kinematic", "-o", str(tmp_path / "sim")]) == 1
    assert f"{task}:{at + 1}:" in capsys.readouterr().err
    assert not (tmp_path / "sim").exists()


def test_the_assembly_of_a_generated_program_is_found(tmp_path: Path) -> None:
    from highlap_mde.codegen import generate
    from highlap_mde.commands.simulate import _assembly_path

    assert _assembly_path(CRANFIELD, load_program(CRANFIELD), None) == \
        ROOT / "examples" / "cranfield" / "cranfield.assembly.xmi"
    # the layout highlap run writes: <out>/demo.tasks.xmi beside <out>/generated/demo/
    tasks = save_program(tmp_path)
    generate(tasks, tmp_path / "generated", ["python_controller"])
    program = load_program(tmp_path / "generated" / "demo")
    assert _assembly_path(tmp_path / "generated", program, None).resolve() == (tmp_path / "demo.assembly.xmi").resolve()
    assert _assembly_path(tasks, program, None).resolve() == (tmp_path / "demo.assembly.xmi").resolve()
    assert _assembly_path(tasks, program, "other.assembly.xmi") == Path("other.assembly.xmi")
    alone = tmp_path / "a" / "b"
    shutil.copytree(tmp_path / "generated" / "demo", alone / "demo")
    with pytest.raises(SimulationError, match="pass --assembly FILE"):
        _assembly_path(alone / "demo", load_program(alone / "demo"), None)


def test_the_progress_names_the_task_and_its_primitive(tmp_path: Path) -> None:
    from highlap_mde.simreport import Recorder

    program = load_program(CRANFIELD)
    commands: list[str] = []

    class Watch(Recorder):
        def step(self) -> None:
            super().step()
            if not commands or commands[-1] != self.command:
                commands.append(self.command)

    program.run(Watch(KinematicRobot(), 1), task=3)
    # every command is named by its primitive, the located grasp frames and the search included
    labels = {p.label for p in program.tasks[2].primitives}
    assert set(commands) <= labels | {"Move init"}, set(commands) - labels
    assert "Inserting peg" in commands and "Locate part" in commands


def test_a_video_the_backend_cannot_render_is_said(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["simulate", str(CRANFIELD), "--backend", "kinematic", "--task", "1", "-o", str(tmp_path),
                 "--video", str(tmp_path / "run.gif")])
    assert code == 0 and not (tmp_path / "run.gif").exists()
    assert "no video written" in capsys.readouterr().out


def test_gui_without_a_display_is_bad_usage(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["simulate", str(CRANFIELD), "--gui", "-o", str(tmp_path)]) == 2
    assert "needs a display" in capsys.readouterr().err
