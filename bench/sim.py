"""Speed of the whole Cranfield program on the pybullet workcell (DIRECT mode).

Runs the committed controllers (``generated/cranfield``) through ``highlap simulate``'s
own code path (no plots, keyframes or video), then measures in the same workcell the
cost of bare ``stepSimulation`` with the same bodies, and profiles where the time goes:

* ``real_time_factor`` — simulated seconds / wall seconds of the program run;
* ``control_step_ms`` — wall time per control step of the run (executor, controller,
  backend control law and physics);
* ``bare_step_ms`` — wall time of the ``control_substeps`` bare ``stepSimulation`` calls
  one control step makes, in the final scene (every body present, the product assembled);
* ``executor_overhead_pct`` — (control_step_ms − bare_step_ms) / bare_step_ms × 100: what
  the executor, the generated controller and the backend's control and sensing add;
* ``profile`` — the functions with the largest own time (cProfile) in a second, profiled
  run of one task (``--profile-task``, default 2), in seconds; the profiler slows that run,
  so its figures are shares, not speeds.

    python bench/sim.py [--json] [--task N] [--profile-task N] [--out bench/sim.json]
"""

from __future__ import annotations

import argparse
import cProfile
import json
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

    def run(task: int | None, profile: cProfile.Profile | None = None) -> tuple[Any, Any]:
        settings = SimulationSettings(task=task, plots=False, keyframes=False)
        robot, scene = command.make_backend(PROGRAM, program, settings, None, None, False)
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
        started = time.perf_counter()
        for _ in range(args.bare_steps):
            p.stepSimulation()
        bare_ms = (time.perf_counter() - started) / args.bare_steps * 1000.0 * cell.substeps
        contacts = len(p.getContactPoints())
    finally:
        close = getattr(robot, "close", None)
        if callable(close):
            close()
    record = {
        "program": "cranfield", "task": args.task, "ok": doc["ok"], "failure": doc["failure"],
        "tasks_ok": sum(1 for t in doc["tasks"] if t["ok"]), "tasks": len(program.tasks) if args.task is None else 1,
        "sim_seconds": doc["sim_seconds"], "wall_seconds": doc["wall_seconds"],
        "real_time_factor": doc["real_time_factor"], "control_steps": steps,
        "control_step_ms": round(control_ms, 4), "bare_step_ms": round(bare_ms, 4),
        "executor_overhead_pct": round((control_ms - bare_ms) / bare_ms * 100.0, 1) if bare_ms > 0 else None,
        "final_contacts": contacts, "peak_force": doc["peak_force"],
        "worst_position_error_mm": max((q["position_error_mm"] for q in doc["parts"]), default=None),
        "worst_angle_error_deg": max((q["angle_error_deg"] for q in doc["parts"]), default=None),
        "profile_task": args.profile_task, "profile": _profile_rows(profile),
        "machine": "shared 2-core machine (other jobs running)",
    }
    Path(args.out).write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
    if args.json:
        print(json.dumps(record, indent=1))
    else:
        print(f"cranfield: {record['tasks_ok']}/{record['tasks']} tasks ok, sim {record['sim_seconds']:.1f} s in "
              f"{record['wall_seconds']:.1f} s: {record['real_time_factor']:.2f}x real time")
        print(f"control step {control_ms:.3f} ms, bare stepSimulation x{cell.substeps} {bare_ms:.3f} ms: "
              f"executor+controller+backend overhead {record['executor_overhead_pct']} %")
        for row in record["profile"]:
            print(f"  {row['own_s']:8.3f} s own {row['cumulative_s']:8.3f} s cum {row['calls']:9d}  {row['function']}")
    return 0 if doc["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
