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
  so its figures are shares, not speeds.

    python bench/sim.py [--json] [--task N] [--profile-task N] [--out bench/sim.json]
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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.add_argument("--task", type=int, help="run task N alone instead of the whole program")
    parser.add_argument("--profile-task", type=int, default=2, help="the task run under the profiler")
    parser.add_argument("--bare-steps", type=int, default=2000, help="bare stepSimulation calls timed")
    parser.add_argument("--out", default=str(Path(__file__).with_name("sim.json")), help="JSON file written")
    args = parser.parse_args(argv)

    from highlap_mde.commands import simulate as command
    from highlap_mde.simreport import SimulationSettings, load_program, simulate

    program = load_program(PROGRAM)

    per_task: dict[str, dict[str, Any]] = {}

    def run(task: int | None, profile: cProfile.Profile | None = None) -> tuple[Any, Any]:
        settings = SimulationSettings(task=task, plots=False, keyframes=False)
        robot, scene = command.make_backend(PROGRAM, program, settings, None, None, False)
        if profile is None:
            _count_per_task(robot, per_task)
        with tempfile.TemporaryDirectory() as out:
            if profile is not None:
                profile.enable()
            result = simulate(program, robot, scene, Path(out), settings)
            if profile is not None:
                profile.disable()
        return robot, result.document

    profile = cProfile.Profile()
    profiled, _ = run(args.profile_task, profile)
    profiled.close()
    robot, doc = run(args.task)
    try:
        cell: Any = robot
        steps = sum(p["steps"] for t in doc["tasks"] for p in t["primitives"])
        control_ms = doc["wall_seconds"] / max(steps, 1) * 1000.0
        p = cell.p
        stats = cell.statistics()
        # the stepSimulation calls' own wall time per control step (not a share of Workcell.step's time:
        # the executor, the controller and the recorder run outside it)
        physics_ms = stats["physics_time"] / max(steps, 1) * 1000.0
        bare_ms = _bare(p, args.bare_steps) * cell.substeps
        contacts = len(p.getContactPoints())
        old_vs_new = _old_vs_new(cell, args.bare_steps)
        finish = getattr(cell, "_per_task_finish", None)
        if callable(finish):
            finish()
    finally:
        close = getattr(robot, "close", None)
        if callable(close):
            close()
    record = {
        "program": "cranfield", "task": args.task, "ok": doc["ok"], "failure": doc["failure"],
        "tasks_ok": sum(1 for t in doc["tasks"] if t["ok"]), "tasks": len(program.tasks) if args.task is None else 1,
        "sim_seconds": doc["sim_seconds"], "wall_seconds": doc["wall_seconds"],
        "real_time_factor": doc["real_time_factor"], "control_steps": steps,
        "control_step_ms": round(control_ms, 4), "physics_step_ms": round(physics_ms, 4),
        "executor_overhead_pct": round((control_ms - physics_ms) / physics_ms * 100.0, 1) if physics_ms > 0 else None,
        "bare_step_ms": round(bare_ms, 4),
        "final_scene_overhead_pct": round((control_ms - bare_ms) / bare_ms * 100.0, 1) if bare_ms > 0 else None,
        "old_vs_new": old_vs_new,
        "per_task": [{"task": name, **{k: round(v, 4) if isinstance(v, float) else v for k, v in row.items()}}
                     for name, row in per_task.items()],
        "final_contacts": contacts, "peak_force": doc["peak_force"],
        "worst_position_error_mm": max((q["position_error_mm"] for q in doc["parts"]), default=None),
        "worst_angle_error_deg": max((q["angle_error_deg"] for q in doc["parts"]), default=None),
        "profile_task": args.profile_task, "profile": _profile_rows(profile),
        "machine": "shared 2-core machine (other jobs running)",
        "load_average": [round(x, 2) for x in os.getloadavg()],
    }
    Path(args.out).write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
    if args.json:
        print(json.dumps(record, indent=1))
    else:
        print(f"cranfield: {record['tasks_ok']}/{record['tasks']} tasks ok, sim {record['sim_seconds']:.1f} s in "
              f"{record['wall_seconds']:.1f} s: {record['real_time_factor']:.2f}x real time")
        print(f"control step {control_ms:.3f} ms, its stepSimulation x{cell.substeps} {physics_ms:.3f} ms: "
              f"executor+controller+backend overhead {record['executor_overhead_pct']} % "
              f"({record['final_scene_overhead_pct']} % against bare steps in the final scene, {bare_ms:.3f} ms)")
        print(f"old vs new, final scene: {old_vs_new}")
        for row in record["per_task"]:
            print(f"  {row['task']}: {row['control_steps']} control steps, stepSimulation "
                  f"{row['physics_ms_per_step']:.3f} ms per control step, {row['mean_contacts']:.0f} contacts")
        for row in record["profile"]:
            print(f"  {row['own_s']:8.3f} s own {row['cumulative_s']:8.3f} s cum {row['calls']:9d}  {row['function']}")
    return 0 if doc["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
