"""Run a generated program on a robot backend, record it, and write the report and pictures.

:func:`simulate` wraps the backend in a :class:`~highlap_mde.simreport.recorder.Recorder`,
runs the program's own ``run(robot)`` (or one task of it), takes a keyframe at the
end of every task and video pictures at ``video_hz`` of sim time when the backend
has a :class:`~highlap_mde.simreport.scene.Scene`, then writes into ``output``::

    report.json, report.html        the report (schema: highlap_mde.simreport.report)
    plots/<task>.png                force and insertion-axis position over time, per task
    <frames>/<task>.png             the workcell at the end of each task (default output/frames)
    <video>                         .gif (or .mp4 with imageio-ffmpeg), only when asked

An exception raised by the backend while the program runs does not escape: the
task it happened in ends with status ``error`` and the report says where.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from highlap_mde.runtime.report import ProgramReport, Status, TaskReport
from highlap_mde.runtime.robot import Robot
from highlap_mde.simreport.pictures import plot_task, save_png, write_video
from highlap_mde.simreport.program import Program
from highlap_mde.simreport.recorder import Activity, Recorder, TaskTrace
from highlap_mde.simreport.report import failure_of, part_entry, task_entry, write_report
from highlap_mde.simreport.scene import Scene

__all__ = ["SimulationSettings", "SimulationResult", "simulate"]


@dataclass
class SimulationSettings:
    """What the backend was asked for (recorded in the report) and which pictures to make.
    Noise in mm and degrees; picture sizes in pixels; ``video_hz`` pictures per sim second."""

    backend: str = "workcell"
    seed: int = 0
    noise_mm: float = 0.0
    noise_deg: float = 0.0
    locate_noise_mm: float = 0.0
    task: int | None = None
    plots: bool = True
    frames: Path | None = None
    keyframes: bool = True
    video: Path | None = None
    video_hz: float = 4.0
    real_time: bool = False
    keyframe_size: tuple[int, int] = (640, 480)
    video_size: tuple[int, int] = (320, 240)


@dataclass
class SimulationResult:
    """The report document, the program report and the recorded traces."""

    document: dict[str, Any]
    program: ProgramReport
    traces: list[TaskTrace] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return bool(self.document["ok"])


def simulate(program: Program, robot: Robot, scene: Scene | None, output: Path,
             settings: SimulationSettings | None = None,
             progress: Callable[[Activity], None] | None = None) -> SimulationResult:
    """Run ``program`` on ``robot`` and write the report and pictures into ``output``."""
    s = settings or SimulationSettings()
    frames_dir = s.frames or output / "frames"
    keyframes: dict[str, Path] = {}
    video: list[Any] = []
    rendering = [0.0]
    next_picture = [0.0]
    last_progress = [0.0]

    def render(size: tuple[int, int]) -> Any | None:
        if scene is None:
            return None
        t = time.perf_counter()
        image = scene.render(*size)
        rendering[0] += time.perf_counter() - t
        return image

    def keyframe(rec: Recorder, upcoming: TaskTrace | None) -> None:
        ended = rec.current
        if ended is None or not s.keyframes:
            return
        image = render(s.keyframe_size)
        if image is not None:
            path = frames_dir / f"{ended.task.name}.png"
            t = time.perf_counter()
            save_png(image, path)
            rendering[0] += time.perf_counter() - t
            keyframes[ended.task.name] = path

    def on_step(rec: Recorder) -> None:
        r = rec.last
        if s.real_time and r is not None:
            ahead = r.time - (time.perf_counter() - started)
            if ahead > 0.0:
                time.sleep(ahead)
        if s.video is not None and r is not None and r.time >= next_picture[0]:
            image = render(s.video_size)
            if image is not None:
                video.append(image)
            next_picture[0] = r.time + 1.0 / s.video_hz
        if progress is not None:
            now = time.perf_counter()
            if now - last_progress[0] >= 0.1:
                last_progress[0] = now
                progress(rec.activity())

    count = 1 if s.task is not None else len(program.tasks)
    recorder = Recorder(robot, count, on_step=on_step, on_task=keyframe)
    started = time.perf_counter()
    try:
        report = program.run(recorder, s.task)
    except Exception as exc:  # the backend failed: the run ends there, reported, no traceback
        report = _error_report(program, recorder, exc, s.task)
    recorder.finish()
    wall = max(time.perf_counter() - started - rendering[0], 1e-9)
    if progress is not None:
        progress(recorder.activity())

    traces = {t.task.name: t for t in recorder.traces}
    files: list[Path] = []
    tasks = []
    for task_report in report.tasks:
        trace = traces.get(task_report.task)
        entry = task_entry(trace, task_report)
        entry["plot"] = entry["keyframe"] = ""
        if s.plots and trace is not None and trace.samples:
            path = output / "plots" / f"{task_report.task}.png"
            plot_task(trace, task_report, path)
            files.append(path)
            entry["plot"] = _relative(path, output)
        if task_report.task in keyframes:
            files.append(keyframes[task_report.task])
            entry["keyframe"] = _relative(keyframes[task_report.task], output)
        tasks.append(entry)
    # the parts that should be in place after the run: the fixed ones and those of the tasks up to the last
    last = s.task if s.task is not None else len(program.tasks)
    placed = {n for t in program.tasks[:last] for n in t.active}
    parts = [p for p in (scene.parts() if scene is not None else []) if p.supply is None or p.name in placed]
    sim_seconds = sum(t["sim_seconds"] for t in tasks)
    document: dict[str, Any] = {
        "ok": report.ok and all(p.in_place for p in parts),
        "program": program.name,
        "backend": s.backend,
        "seed": s.seed,
        "noise": {"position_mm": s.noise_mm, "angle_deg": s.noise_deg, "locate_mm": s.locate_noise_mm},
        "task": s.task,
        "tasks": tasks,
        "not_run": list(report.not_run),
        "parts": [part_entry(p) for p in parts],
        "parts_measured": scene is not None,
        "failure": failure_of(report),
        "sim_seconds": round(sim_seconds, 4),
        "wall_seconds": round(wall, 3),
        "real_time_factor": round(sim_seconds / wall, 4),
        "render_seconds": round(rendering[0], 3),
        "peak_force": max((t["peak_force"] for t in tasks), default=0.0),
        "video": "",
    }
    if document["failure"] is None and not document["ok"]:
        misplaced = [p.name for p in parts if not p.in_place]
        document["failure"] = {"task": "", "primitive": "", "status": "not_in_place",
                               "condition": "", "message": f"parts not in their assembled pose: "
                                                           f"{', '.join(misplaced)}"}
    document["notes"] = []
    if s.video is not None and video:
        write_video(video, s.video, s.video_hz)
        files.append(s.video)
        document["video"] = _relative(s.video, output)
    elif s.video is not None:
        document["notes"].append(f"no video written to {s.video}: this backend renders no pictures")
    report_files = [output / "report.json", output / "report.html"]
    document["files"] = [{"path": str(p), "bytes": p.stat().st_size} for p in files]
    write_report(document, output)
    document["files"] += [{"path": str(p), "bytes": p.stat().st_size} for p in report_files]
    return SimulationResult(document, report, recorder.traces)


def _relative(path: Path, folder: Path) -> str:
    try:
        return path.resolve().relative_to(folder.resolve()).as_posix()
    except ValueError:
        return path.resolve().as_uri()


def _error_report(program: Program, recorder: Recorder, exc: Exception, task: int | None) -> ProgramReport:
    """The program report when the backend raised: the tasks before ran ok, the current one is an error."""
    names = [t.name for t in program.tasks] if task is None else [program.tasks[task - 1].name]
    report = ProgramReport(program.name)
    done = [t.task.name for t in recorder.traces]
    for name in done[:-1]:
        report.tasks.append(TaskReport(name))
    current = done[-1] if done else names[0]
    report.tasks.append(TaskReport(current, Status.ERROR, f"the backend failed during {recorder.command or 'set-up'}: "
                                                     f"{type(exc).__name__}: {exc}"))
    report.not_run = names[names.index(current) + 1:] if current in names else []
    return report
