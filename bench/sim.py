"""Speed of the whole Cranfield program on the pybullet workcell (DIRECT mode).

Runs the committed controllers (``generated/cranfield``) through ``highlap simulate``'s
own code path (no plots, keyframes or video), then measures in the same workcell the
cost of bare ``stepSimulation`` with the same bodies, and profiles where the time goes:

* ``real_time_factor`` — simulated seconds / wall seconds of the program run;
* ``control_step_ms`` — wall time per control step of the run (executor, controller,
  backend control law and physics);
* ``physics_step_ms`` — wall time of the ``control_substeps`` ``stepSimulation`` calls per
  control step, timed around those calls during the run (the same bodies in the same states);
* ``executor_overhead_pct`` — (control_step_ms − physics_step_ms) / physics_step_ms × 100:
  what the executor, the generated controller, the recorder and the backend's control and
  sensing add to the physics they drive (everything in the run's wall time that is not a
  ``stepSimulation`` call);
* ``per_task`` — per task: control steps, simulated seconds, ``stepSimulation`` wall time per
  control step and the mean contact count (the workcell's samples, one a second): where
  the physics time goes;
* ``bare_step_ms`` and ``final_scene_overhead_pct`` — the same against bare
  ``stepSimulation`` timed after the run in the final scene (the figure of the first
  version of this bench: the final scene may be cheaper or dearer than the run's scenes);
* ``old_vs_new`` — in that final scene, the two costs this backend cut, timed both ways:
  bare steps with the table awake (before) and asleep (now), and the deepest-contact
  sample of every 5th control step over all contact points (before) and over the moving
  bodies' contacts (now), per control step;
* ``profile`` — the functions with the largest own time (cProfile) in a second, profiled
  run of one task (``--profile-task``, default 2), in seconds; the profiler slows that run,
  so its figures are shares, not speeds;
* ``runs`` — the program run twice, with ``physics.fuse_seated`` off (``unfused``: every part
  stays free and in contact with its neighbours) and on (``fused``: a part seated by a task is
  fixed to the product once the next task begins, without collision with it); per run ``ok``,
  tasks ok, the real-time factor, wall and CPU seconds, control step, physics step, overhead,
  the worst part errors, the peak force and the physics per task. The top-level figures are
  those of the run with the shipped ``sim/workcell.json`` setting (``fuse_seated``); the
  ``--fuse on|off`` option runs one of the two only.

Wall times on the shared 2-core machine depend on the load: ``cpu_seconds`` (this process's
CPU time during the run) and ``load_average`` stand beside them.

    python bench/sim.py [--json] [--task N] [--profile-task N] [--fuse both|on|off] [--out bench/sim.json]
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import pstats
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
PROGRAM = ROOT / "generated" / "cranfield"


def _profile_rows(profile: cProfile.Profile, count: int = 15) -> list[dict[str, Any]]:
    stats = pstats.Stats(profile)
    rows = []
    for (file, line, name), (_cc, calls, own, cumulative, _callers) in stats.stats.items():  # type: ignore[attr-defined]
        rows.append({"function": f"{Path(file).name}:{line}:{name}", "calls": calls,
                     "own_s": round(own, 3), "cumulative_s": round(cumulative, 3)})
    rows.sort(key=lambda r: -r["own_s"])
    return rows[:count]


def _bare(p: Any, steps: int) -> float:
    """Wall time (ms) of one bare stepSimulation, the mean of ``steps``."""
    started = time.perf_counter()
    for _ in range(steps):
        p.stepSimulation()
    return (time.perf_counter() - started) / steps * 1000.0


def _old_vs_new(cell: Any, steps: int) -> dict[str, float]:
    """The final scene's cost per control step, the way the first version of the backend
    paid it and the way it pays it now (ms)."""
    import pybullet

    p = cell.p
    asleep = _bare(p, steps) * cell.substeps
    p.changeDynamics(cell.table, -1, activationState=pybullet.ACTIVATION_STATE_WAKE_UP)
    awake = _bare(p, steps) * cell.substeps
    p.changeDynamics(cell.table, -1, activationState=pybullet.ACTIVATION_STATE_SLEEP)
    n = 50
    started = time.perf_counter()
    for _ in range(n):
        min((c[8] for c in p.getContactPoints()), default=0.0)
    every_point = (time.perf_counter() - started) / n * 1000.0 / 5
    started = time.perf_counter()
    for _ in range(n):
        cell._deepest_contact()
    moving = (time.perf_counter() - started) / n * 1000.0 / 5
    return {"physics_ms_table_awake": round(awake, 4), "physics_ms_table_asleep": round(asleep, 4),
            "deepest_contact_ms_all_points": round(every_point, 4),
            "deepest_contact_ms_moving_bodies": round(moving, 4)}


def _count_per_task(cell: Any, out: dict[str, dict[str, Any]]) -> None:
    """Wrap ``cell``'s begin_task and step to count, per task, control steps, stepSimulation wall
    time and sampled contact counts (reads only: the run is the same)."""
    begin, step = cell.begin_task, cell.step
    current: list[dict[str, Any]] = []

    def begin_task(task: Any) -> None:
        row = out.setdefault(task.name, {"control_steps": 0, "sim_seconds": 0.0, "physics_ms_per_step": 0.0,
                                         "mean_contacts": 0.0, "_physics": 0.0, "_from": len(cell.contact_samples)})
        if current:
            current[0]["_to"] = len(cell.contact_samples)
        current[:] = [row]
        begin(task)

    def counted() -> None:
        before = cell.physics_wall
        step()
        if not current:
            return
        row = current[0]
        row["_physics"] += cell.physics_wall - before
        row["control_steps"] += 1

    cell.begin_task, cell.step = begin_task, counted

    def finish() -> None:
        for row in out.values():
            n = max(row["control_steps"], 1)
            row["sim_seconds"] = row["control_steps"] * cell.dt
            row["physics_ms_per_step"] = row.pop("_physics") / n * 1000.0
            # the workcell's own samples (every 250 control steps), those taken while the task ran
            samples = cell.contact_samples[row.pop("_from"):row.pop("_to", len(cell.contact_samples))]
            row["mean_contacts"] = sum(samples) / max(len(samples), 1)

    cell._per_task_finish = finish


def _config(fuse: bool) -> str:
    """A copy of the shipped workcell description with ``physics.fuse_seated`` set to ``fuse`` (a file)."""
    from highlap_mde.sim import load_config

    config = load_config(None)
    config["physics"]["fuse_seated"] = fuse
    handle, name = tempfile.mkstemp(prefix="highlap-bench-workcell-", suffix=".json")
    with os.fdopen(handle, "w", encoding="utf-8") as out:
        json.dump(config, out)
    return name


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.add_argument("--task", type=int, help="run task N alone instead of the whole program")
    parser.add_argument("--profile-task", type=int, default=2, help="the task run under the profiler")
    parser.add_argument("--bare-steps", type=int, default=2000, help="bare stepSimulation calls timed")
    parser.add_argument("--fuse", choices=("both", "on", "off"), default="both",
                        help="run the program with physics.fuse_seated off and on (both), or one of them")
    parser.add_argument("--out", default=str(Path(__file__).with_name("sim.json")), help="JSON file written")
    args = parser.parse_args(argv)

    from highlap_mde.commands import simulate as command
    from highlap_mde.sim import load_config
    from highlap_mde.simreport import SimulationSettings, load_program, simulate

    program = load_program(PROGRAM)
    shipped = bool(load_config(None)["physics"].get("fuse_seated", False))
    load_start = [round(x, 2) for x in os.getloadavg()]

    def run(task: int | None, fuse: bool, per_task: dict[str, dict[str, Any]] | None,
            profile: cProfile.Profile | None = None) -> tuple[Any, Any, float]:
        settings = SimulationSettings(task=task, plots=False, keyframes=False)
        config = _config(fuse)
        try:
            robot, scene = command.make_backend(PROGRAM, program, settings, None, config, False)
        finally:
            os.unlink(config)
        if per_task is not None:
            _count_per_task(robot, per_task)
        with tempfile.TemporaryDirectory() as out:
            if profile is not None:
                profile.enable()
            cpu = time.process_time()
            result = simulate(program, robot, scene, Path(out), settings)
            cpu = time.process_time() - cpu
            if profile is not None:
                profile.disable()
        return robot, result.document, cpu

    def figures(cell: Any, doc: Any, cpu: float, per_task: dict[str, dict[str, Any]]) -> dict[str, Any]:
        steps = sum(p["steps"] for t in doc["tasks"] for p in t["primitives"])
        control_ms = doc["wall_seconds"] / max(steps, 1) * 1000.0
        # the stepSimulation calls' own wall time per control step (not a share of Workcell.step's time:
        # the executor, the controller and the recorder run outside it)
        physics_ms = cell.statistics()["physics_time"] / max(steps, 1) * 1000.0
        finish = getattr(cell, "_per_task_finish", None)
        if callable(finish):
            finish()
        return {
            "ok": doc["ok"], "failure": doc["failure"], "tasks_ok": sum(1 for t in doc["tasks"] if t["ok"]),
            "sim_seconds": doc["sim_seconds"], "wall_seconds": doc["wall_seconds"], "cpu_seconds": round(cpu, 2),
            "real_time_factor": doc["real_time_factor"], "control_steps": steps,
            "control_step_ms": round(control_ms, 4), "physics_step_ms": round(physics_ms, 4),
            "executor_overhead_pct": round((control_ms - physics_ms) / physics_ms * 100.0, 1) if physics_ms > 0 else None,
            "peak_force": doc["peak_force"],
            "worst_position_error_mm": max((q["position_error_mm"] for q in doc["parts"]), default=None),
            "worst_angle_error_deg": max((q["angle_error_deg"] for q in doc["parts"]), default=None),
            "per_task": [{"task": name, **{k: round(v, 4) if isinstance(v, float) else v for k, v in row.items()}}
                         for name, row in per_task.items()],
        }

    profile = cProfile.Profile()
    profiled, _, _ = run(args.profile_task, shipped, None, profile)
    profiled.close()
    settings = {"both": [shipped, not shipped], "on": [True], "off": [False]}[args.fuse]
    runs: dict[str, dict[str, Any]] = {}
    record: dict[str, Any] = {}
    for fuse in settings:
        per_task: dict[str, dict[str, Any]] = {}
        robot, doc, cpu = run(args.task, fuse, per_task)
        try:
            cell: Any = robot
            row = figures(cell, doc, cpu, per_task)
            row["load_average"] = [round(x, 2) for x in os.getloadavg()]
            runs["fused" if fuse else "unfused"] = row
            if not record:  # the first run: the shipped setting (or the one --fuse names)
                p = cell.p
                bare_ms = _bare(p, args.bare_steps) * cell.substeps
                record = {
                    "program": "cranfield", "task": args.task, "fuse_seated": fuse,
                    "tasks": len(program.tasks) if args.task is None else 1,
                    **{k: v for k, v in row.items() if k not in ("per_task", "load_average")},
                    "bare_step_ms": round(bare_ms, 4),
                    "final_scene_overhead_pct": round((row["control_step_ms"] - bare_ms) / bare_ms * 100.0, 1)
                    if bare_ms > 0 else None,
                    "old_vs_new": _old_vs_new(cell, args.bare_steps),
                    "per_task": row["per_task"], "final_contacts": len(p.getContactPoints()),
                }
        finally:
            close = getattr(robot, "close", None)
            if callable(close):
                close()
    record.update({
        "runs": runs, "profile_task": args.profile_task, "profile": _profile_rows(profile),
        "machine": "shared 2-core machine (other jobs running)",
        "load_average_start": load_start, "load_average": [round(x, 2) for x in os.getloadavg()],
    })
    Path(args.out).write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
    if args.json:
        print(json.dumps(record, indent=1))
    else:
        print(f"cranfield (fuse_seated {record['fuse_seated']}): {record['tasks_ok']}/{record['tasks']} tasks ok, "
              f"sim {record['sim_seconds']:.1f} s in {record['wall_seconds']:.1f} s (CPU {record['cpu_seconds']:.1f} s): "
              f"{record['real_time_factor']:.2f}x real time")
        print(f"control step {record['control_step_ms']:.3f} ms, its stepSimulation x{cell.substeps} "
              f"{record['physics_step_ms']:.3f} ms: executor+controller+backend overhead "
              f"{record['executor_overhead_pct']} % ({record['final_scene_overhead_pct']} % against bare steps "
              f"in the final scene, {record['bare_step_ms']:.3f} ms)")
        print(f"old vs new, final scene: {record['old_vs_new']}")
        for name, row in runs.items():
            print(f"{name}: ok {row['ok']}, {row['tasks_ok']} tasks ok, {row['real_time_factor']:.2f}x real time "
                  f"(wall {row['wall_seconds']:.1f} s, CPU {row['cpu_seconds']:.1f} s), physics "
                  f"{row['physics_step_ms']:.3f} ms per control step, overhead {row['executor_overhead_pct']} %, "
                  f"worst part {row['worst_position_error_mm']} mm / {row['worst_angle_error_deg']} deg")
            for t in row["per_task"]:
                print(f"  {t['task']}: {t['control_steps']} control steps, stepSimulation "
                      f"{t['physics_ms_per_step']:.3f} ms per control step, {t['mean_contacts']:.0f} contacts")
        for row in record["profile"]:
            print(f"  {row['own_s']:8.3f} s own {row['cumulative_s']:8.3f} s cum {row['calls']:9d}  {row['function']}")
    return 0 if all(r["ok"] for r in runs.values()) else 1

if __name__ == "__main__":
    sys.exit(main())
