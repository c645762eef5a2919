"""``highlap simulate``: run the generated controllers on the pybullet workcell and report.

``highlap simulate TASKS|GENERATED_DIR [--task N] [--seed N] [--noise MM,DEG]
[--locate-noise MM] [--frames DIR] [--video FILE] [--gui] [--backend NAME] [-o DIR] [--json]``

The input is a generated controller package (a folder written by ``highlap
generate``) or a task model, which is first generated into a temporary folder;
either way the package's own ``run(robot)`` runs, not a re-reading of the task
model. Writes ``report.json``, ``report.html``, ``plots/`` and ``frames/`` into
``-o DIR`` (default ``highlap-out/<name>/sim/``). Exit 0 only when every task is
ok and every part in place; 1 with the failing primitive, its status and the
condition that fired.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import math
import os
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

from highlap_mde._resources import data_dir
from highlap_mde.commands._common import Log, Outcome, UsageError, model_name
from highlap_mde.errors import SimulationError
from highlap_mde.runtime.robot import Robot
from highlap_mde.simreport.pictures import VIDEO_SUFFIXES, mp4_available
from highlap_mde.simreport.program import Program, find_program_folder, load_program
from highlap_mde.simreport.recorder import Activity
from highlap_mde.simreport.scene import PartState, Scene
from highlap_mde.simreport.simulate import SimulationResult, SimulationSettings, simulate

NAME = "simulate"
HELP = ("run generated controllers on the pybullet workcell with a wrist force/torque sensor; "
        "writes report.json/.html, plots and keyframes into -o DIR (default ./highlap-out/<name>/sim/)")

BACKENDS = ("workcell", "kinematic")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("model", metavar="TASKS|GENERATED_DIR",
                        help="a task model (*.tasks.xmi) or a folder written by 'highlap generate'")
    parser.add_argument("-o", "--output", metavar="DIR",
                        help="the report folder (default: ./highlap-out/<name>/sim/)")
    parser.add_argument("--task", type=int, metavar="N", help="run task N (1-based) alone, from its start state")
    parser.add_argument("--seed", type=int, default=0, metavar="N", help="seed of the feeder and locate noise")
    parser.add_argument("--noise", metavar="MM,DEG", default="0,0",
                        help="feeder noise: each supplied part's start pose moved by up to ±MM and turned "
                             "by up to ±DEG (uniform, seeded)")
    parser.add_argument("--locate-noise", type=float, default=0.0, metavar="MM",
                        help="standard deviation of the camera's LocateObject position noise (mm)")
    parser.add_argument("--frames", metavar="DIR", help="where the keyframes go (default: <output>/frames)")
    parser.add_argument("--video", metavar="FILE", help="write a video of the run (.gif, or .mp4 with imageio-ffmpeg)")
    parser.add_argument("--gui", action="store_true", help="open pybullet's window and run in real time")
    parser.add_argument("--assembly", metavar="FILE",
                        help="the assembly model (default: the one the task model references, else the shipped "
                             "example of the program's name)")
    parser.add_argument("--workcell", metavar="FILE", help="the workcell description (default: sim/workcell.json)")
    parser.add_argument("--backend", choices=BACKENDS, default="workcell",
                        help="workcell: the pybullet physics (default); kinematic: the kinematic test robot "
                             "(no physics, no part poses, no pictures)")


def _noise(text: str) -> tuple[float, float]:
    try:
        mm, deg = (float(v) for v in text.split(","))
    except ValueError:
        raise UsageError(f"--noise {text!r}: write MM,DEG (e.g. 2,2)") from None
    if mm < 0 or deg < 0:
        raise UsageError(f"--noise {text!r}: the bounds are not negative")
    return mm, deg


def _settings(args: argparse.Namespace) -> SimulationSettings:
    mm, deg = _noise(args.noise)
    if args.locate_noise < 0:
        raise UsageError("--locate-noise is a standard deviation: not negative")
    video = Path(args.video) if args.video else None
    if video is not None:
        if video.suffix.lower() not in VIDEO_SUFFIXES:
            raise UsageError(f"--video {args.video}: name a .gif or .mp4 file")
        if video.suffix.lower() == ".mp4" and not mp4_available():
            raise UsageError("--video .mp4 needs the imageio-ffmpeg package (pip install imageio-ffmpeg); "
                             "a .gif needs nothing more")
    if args.gui and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise UsageError("--gui opens pybullet's window and needs a display (DISPLAY is not set); "
                         "without it the run is headless and --video FILE records it")
    if args.backend == "kinematic" and (mm or deg or args.locate_noise or args.gui):
        raise UsageError("the kinematic test robot has no feeder, camera or window: "
                         "--noise, --locate-noise and --gui need --backend workcell")
    return SimulationSettings(backend=args.backend, seed=args.seed, noise_mm=mm, noise_deg=deg,
                              locate_noise_mm=args.locate_noise, task=args.task, real_time=args.gui,
                              frames=Path(args.frames) if args.frames else None, video=video)


def _program(path: Path, work: Path, log: Log) -> Program:
    """Import the program in ``path``: a generated folder, or a task model generated into ``work``."""
    if path.is_dir():
        return load_program(find_program_folder(path))
    if not path.is_file():
        raise SimulationError("cannot read the program: no such file or folder; name a task model "
                              "(*.tasks.xmi) or a folder written by 'highlap generate'", str(path))
    if not path.name.endswith(".xmi"):
        raise UsageError(f"{path}: name a task model (*.tasks.xmi) or a folder written by 'highlap generate'")
    from highlap_mde.codegen import generate

    log(f"highlap simulate: generating the controllers of {path}")
    result = generate(path, work, ["python_controller"])
    folders = sorted({(work / f).parent for f in result.as_dict()["files"]})
    return load_program(find_program_folder(folders[0] if len(folders) == 1 else work))


def _assembly_path(source: Path, program: Program, option: str | None) -> Path:
    """The assembly model the program was generated from: ``--assembly``, else the task
    model's reference (a TASKS input, or ``<name>.tasks.xmi`` beside the generated folder as
    ``highlap run`` lays it out), else the shipped example of that name."""
    if option:
        return Path(option)
    candidates = [source] if source.is_file() else []
    candidates += [d / f"{program.name}.tasks.xmi" for d in (program.folder.parent, program.folder.parent.parent)]
    for tasks in candidates:
        if tasks.is_file():
            from highlap_mde.model.resource import ModelSet

            models = ModelSet()
            loaded = models.load(tasks, expected="task.TaskProgram")
            resource = loaded.assembly.eResource if loaded.assembly is not None else None
            if resource is not None:
                return Path(resource.uri.plain)
    shipped = data_dir("examples") / program.name / f"{program.name}.assembly.xmi"
    if shipped.is_file():
        return shipped
    raise SimulationError(f"cannot find the assembly model of the program {program.name} (the workcell is "
                          "built from its solids); pass --assembly FILE", str(program.folder))


class _Parts:
    """The workcell as the report's :class:`Scene`: its parts and its camera."""

    def __init__(self, workcell: Any) -> None:
        self.workcell = workcell

    def parts(self) -> list[PartState]:
        held = getattr(self.workcell, "held", None)
        name = getattr(held, "name", None)
        return [PartState(p.name, p.pose, p.assembled, p.supply, p.name == name) for p in self.workcell.parts()]

    def render(self, width: int, height: int) -> Any:
        return self.workcell.render(width, height)


def make_backend(source: Path, program: Program, s: SimulationSettings, assembly: str | None,
             workcell: str | None, gui: bool) -> tuple[Robot, Scene | None]:
    if s.backend == "kinematic":
        from highlap_mde.runtime.kinematic import KinematicRobot

        return KinematicRobot(), None
    if importlib.util.find_spec("highlap_mde.sim") is None:
        raise SimulationError("the pybullet workcell (highlap_mde.sim) is not built yet; "
                              "--backend kinematic runs the controllers on the kinematic test robot",
                              str(program.folder))
    sim = importlib.import_module("highlap_mde.sim")
    from highlap_mde.model.resource import ModelSet

    model = ModelSet().load(_assembly_path(source, program, assembly), expected="assembly.Assembly")
    config = sim.load_config(workcell)
    config["camera"]["noise_position"] = s.locate_noise_mm / 1000.0
    feeder = config.setdefault("feeder", {})
    feeder["position"] = s.noise_mm / 1000.0
    feeder["angle"] = math.radians(s.noise_deg)
    cell = sim.Workcell(model, program.tasks, config, start_after=(s.task or 1) - 1, seed=s.seed, gui=gui)
    return cell, _Parts(cell)


def simulate_program(source: Path, output: Path, settings: SimulationSettings | None = None, *,
                     assembly: str | None = None, workcell: str | None = None, gui: bool = False,
                     log: Log | None = None, progress: Callable[[Activity], None] | None = None) -> SimulationResult:
    """Import the program in ``source`` (a generated folder or a task model), run it on the
    backend of ``settings`` and write the report into ``output``; the result."""
    s = settings or SimulationSettings()
    with tempfile.TemporaryDirectory(prefix="highlap-simulate-") as work:
        program = _program(source, Path(work), log or Log(quiet=True))
        if s.task is not None and not 1 <= s.task <= len(program.tasks):
            raise UsageError(f"--task {s.task}: the program {program.name} has tasks 1..{len(program.tasks)}")
        robot, scene = make_backend(source, program, s, assembly, workcell, gui)
        try:
            return simulate(program, robot, scene, output, s, progress=progress)
        finally:
            close = getattr(robot, "close", None)
            if callable(close):
                close()


class _ProgressLine:
    """One line per task on a terminal, rewritten in place: task, primitive, sim time, force."""

    def __init__(self) -> None:
        self.task = ""

    def __call__(self, a: Activity) -> None:
        if a.task != self.task and self.task:
            sys.stderr.write("\n")
        self.task = a.task
        line = (f"[{a.task_number}/{a.task_count}] {a.task} {a.task_type}: {a.command[:48]:<48} "
                f"t={a.time:7.2f} s |F|={a.force:6.1f} N")
        sys.stderr.write("\r\033[K" + line)
        sys.stderr.flush()

    def close(self) -> None:
        if self.task:
            sys.stderr.write("\n")
            sys.stderr.flush()


def summary(doc: dict[str, Any]) -> str:
    """The readable summary of a report: tasks ok, parts' errors, peak force, real-time factor."""
    tasks = doc["tasks"]
    ok = sum(1 for t in tasks if t["ok"])
    total = len(tasks) + len(doc["not_run"])
    backend = "pybullet workcell" if doc["backend"] == "workcell" else f"{doc['backend']} test robot"
    head = f"{doc['program']} on the {backend}: {ok}/{total} tasks ok"
    if doc["parts_measured"]:
        parts = doc["parts"]
        placed = sum(1 for p in parts if p["in_place"])
        worst_mm = max((p["position_error_mm"] for p in parts), default=0.0)
        worst_deg = max((p["angle_error_deg"] for p in parts), default=0.0)
        dropped = [p["name"] for p in parts if p["dropped"]]
        head += (f", {placed}/{len(parts)} parts in place (worst {worst_mm:.2f} mm, {worst_deg:.2f}°), "
                 f"{'dropped: ' + ', '.join(dropped) if dropped else 'none dropped'}")
    else:
        head += ", part poses not measured on this backend"
    head += (f"; peak force {doc['peak_force']:.1f} N; sim {doc['sim_seconds']:.1f} s in "
             f"{doc['wall_seconds']:.1f} s ({doc['real_time_factor']:.2f}x real time)")
    lines = [head]
    for t in tasks:
        lines.append(f"  {t['name']} {t['type']}: {t['status']}, {t['sim_seconds']:.2f} s, peak {t['peak_force']:.1f} N"
                     + (f", {t['search_steps']} search steps" if t["search_steps"] else ""))
    failure = doc.get("failure")
    if failure and failure["primitive"]:
        lines.append(f"{failure['task']}: '{failure['primitive']}' ended {failure['status']}: "
                     f"{failure['condition'] or failure['message']}")
    elif failure:
        lines.append(failure["message"])
    return "\n".join(lines)


def simulate_outcome(result: SimulationResult, output: Path) -> Outcome:
    doc = dict(result.document)
    doc["output"] = str(output)
    text = "\n".join([summary(doc), *doc.get("notes", []), f"report: {output / 'report.html'}"])
    return Outcome(doc, text, 0 if result.ok else 1)


def default_output(source: Path) -> Path:
    """``highlap-out/<name>/sim`` for the program in ``source``."""
    return Path("highlap-out") / model_name(source.name if source.is_dir() else source) / "sim"


def run(args: argparse.Namespace, log: Log) -> Outcome:
    s = _settings(args)
    source = Path(args.model)
    output = Path(args.output) if args.output else default_output(source)
    progress = getattr(args, "progress", not args.json)
    line = _ProgressLine() if progress and sys.stderr.isatty() else None
    try:
        result = simulate_program(source, output, s, assembly=args.assembly, workcell=args.workcell, gui=args.gui,
                                  log=Log(quiet=True) if args.json else log, progress=line)
    finally:
        if line is not None:
            line.close()
    return simulate_outcome(result, output)


COMMAND = (NAME, HELP, add_arguments, run)
