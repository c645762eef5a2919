"""Robustness of the Cranfield program under feeder noise, with and without LocateObject.

For each seed the whole Cranfield program runs on the pybullet workcell with every
supplied part's start pose perturbed by up to ±MM and ±DEG (uniform, seeded) and the
camera's position noise (standard deviation ``--locate-noise`` mm), twice:

* with the shipped skill library (``Locate part`` before each grasp: the committed
  ``generated/cranfield`` controllers);
* with the library as the paper gives it (the same file without ``Locate part``,
  ``highlap_mde.transform.library.write_library_without_locate``), decomposed and
  generated afresh: it grasps where the model says the part is.

A run succeeds when every task is ok and every part lies within 1 mm and 1° of its
assembled pose, within the cycle-time bound ``--max-sim-seconds`` (300 s simulated, about
3x the noise-free run's 94 s: a spiral search that has not found a hole 2 mm off after
~60 points is stopped and the run counts as failed, status ``cycle_time``; without it one
such run of the library without LocateObject searched for hours). Prints one line per run and the counts; ``--json`` prints the record:
``seeds``, ``succeeded``, ``succeeded_without_locate``, the noise, and per run the
failing task, primitive, status and condition.

``--jobs N`` runs N of the runs at a time, each in its own process (a pybullet
client per process; default 1). The record is the same for any N, in seed order.

    python bench/sim_noise.py [--seeds 20] [--first-seed 0 | --seed-list 0,5,7] [--noise 2,2]
                              [--locate-noise 0.2] [--jobs 1] [--json] [--out bench/sim_noise.json]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import sys
import tempfile
import time
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
PROGRAM = ROOT / "generated" / "cranfield"
EXAMPLE = ROOT / "examples" / "cranfield" / "cranfield.assembly.xmi"


def _paper_program(work: Path) -> Path:
    """Decompose and generate Cranfield with the library without LocateObject; the program folder."""
    from highlap_mde.cli import main
    from highlap_mde.codegen import generate
    from highlap_mde.transform.library import write_library_without_locate

    library = write_library_without_locate(work / "paper_library.xmi")
    models = work / "models"
    # its JSON document is the decompose command's, not the bench's: kept off the bench's stdout
    with contextlib.redirect_stdout(io.StringIO()):
        status = main(["decompose", str(EXAMPLE), "-o", str(models), "--library", str(library), "--json"])
    if status != 0:
        raise SystemExit("decompose with the paper's library failed")
    generate(models / "cranfield.tasks.xmi", work / "generated", ["python_controller"])
    return work / "generated" / "cranfield"


class _CycleTime(Exception):
    """The run went past the bench's bound on simulated time."""


def _run(program: Path, seed: int, mm: float, deg: float, locate_mm: float,
         max_sim: float | None = None) -> dict[str, Any]:
    from highlap_mde.commands.simulate import simulate_program
    from highlap_mde.simreport import SimulationSettings
    from highlap_mde.simreport.recorder import Activity

    settings = SimulationSettings(seed=seed, noise_mm=mm, noise_deg=deg, locate_noise_mm=locate_mm, plots=False,
                                  keyframes=False)
    stopped: list[Activity] = []

    def bound(a: Activity) -> None:
        """Stop the run once its simulated time passes ``max_sim`` (s): the cycle-time bound."""
        if max_sim is not None and a.time > max_sim and not stopped:
            stopped.append(a)
            raise _CycleTime(f"over {max_sim:g} s simulated")

    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as out:
        try:
            doc = simulate_program(program, Path(out), settings, assembly=str(EXAMPLE), progress=bound).document
        except _CycleTime:  # raised by the last progress call, after the program had ended past the bound
            a = stopped[0]
            doc = {"ok": False, "failure": None, "tasks": [], "parts": [], "sim_seconds": a.time,
                   "peak_force": None, "real_time_factor": None}
    failure = doc["failure"]
    if stopped:  # the program ended in the bound's exception: say so instead of "the backend failed"
        a = stopped[0]
        failure = {"task": a.task, "primitive": a.command, "status": "cycle_time", "condition": "",
                   "message": f"stopped by the bench after {max_sim:g} s simulated (the cycle-time bound) "
                              f"in {a.task}, {a.command!r}"}
    return {"seed": seed, "ok": doc["ok"] and not stopped, "failure": failure,
            "tasks_ok": sum(1 for t in doc["tasks"] if t["ok"]),
            "search_steps": sum(t["search_steps"] for t in doc["tasks"]),
            "task_search_steps": {t["name"]: t["search_steps"] for t in doc["tasks"] if t["search_steps"]},
            "worst_position_error_mm": max((p["position_error_mm"] for p in doc["parts"]), default=None),
            "worst_angle_error_deg": max((p["angle_error_deg"] for p in doc["parts"]), default=None),
            "sim_seconds": doc["sim_seconds"], "peak_force": doc["peak_force"],
            "real_time_factor": doc["real_time_factor"], "wall_seconds": round(time.perf_counter() - started, 1)}


def _report(key: str, run: dict[str, Any], runs: dict[str, list[dict[str, Any]]], quiet: bool) -> None:
    """Keep ``run`` under ``key`` and, unless ``quiet``, print its line."""
    runs[key].append(run)
    if quiet:
        return
    f = run["failure"]
    why = "" if run["ok"] else (f" {f['task']} '{f['primitive']}' {f['status']}: "
                                f"{f['condition'] or f['message']}" if f else "")
    print(f"seed {run['seed']:2d} {key:15s} {'ok  ' if run['ok'] else 'FAIL'} "
          f"{run['tasks_ok']}/9 tasks, worst {run['worst_position_error_mm']} mm, "
          f"{run['search_steps']} search steps, {run['wall_seconds']} s{why}", flush=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=20, help="number of seeds (0, 1, ...)")
    parser.add_argument("--first-seed", type=int, default=0,
                        help="the first seed: the seeds run are FIRST, FIRST+1, ... (a shard of the 20)")
    parser.add_argument("--seed-list", default="",
                        help="comma-separated seeds to run instead (e.g. 0,5,7); --seeds is then their count")
    parser.add_argument("--noise", default="2,2", help="feeder noise MM,DEG (uniform bounds)")
    parser.add_argument("--locate-noise", type=float, default=0.2, help="camera position noise (mm, std dev)")
    parser.add_argument("--without-locate", action=argparse.BooleanOptionalAction, default=True,
                        help="also run the library without LocateObject (default: yes)")
    parser.add_argument("--max-sim-seconds", type=float, default=300.0,
                        help="cycle-time bound: a run not ended after this much simulated time (s) is stopped and "
                             "counts as failed (0: no bound; the noise-free run takes 94 s)")
    parser.add_argument("--jobs", type=int, default=1, help="runs at a time, each in its own process")
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.add_argument("--out", default=str(Path(__file__).with_name("sim_noise.json")), help="JSON file written")
    args = parser.parse_args(argv)
    mm, deg = (float(v) for v in args.noise.split(","))
    if args.jobs < 1:
        parser.error("--jobs is at least 1")
    try:
        seeds = ([int(v) for v in args.seed_list.split(",")] if args.seed_list
                 else list(range(args.first_seed, args.first_seed + args.seeds)))
    except ValueError:
        parser.error(f"--seed-list: {args.seed_list!r} is not a comma-separated list of integers")
    args.seeds = len(seeds)
    bound = args.max_sim_seconds if args.max_sim_seconds > 0 else None
    runs: dict[str, list[dict[str, Any]]] = {"with_locate": [], "without_locate": []}
    started = time.perf_counter()
    out = Path(args.out)

    def record(complete: bool) -> dict[str, Any]:
        """The record of the runs ended so far (``complete`` once every run has ended)."""
        for key in runs:
            runs[key].sort(key=lambda r: int(r["seed"]))
        return {
            "seeds": args.seeds, "seed_list": seeds, "complete": complete, "max_sim_seconds": bound, "noise_mm": mm,
            "noise_deg": deg,
            "locate_noise_mm": args.locate_noise,
            "succeeded": sum(1 for r in runs["with_locate"] if r["ok"]),
            "succeeded_without_locate": (sum(1 for r in runs["without_locate"] if r["ok"])
                                         if args.without_locate else None),
            "runs_ended": {key: len(v) for key, v in runs.items()},
            "runs": runs, "jobs": args.jobs, "wall_seconds": round(time.perf_counter() - started, 1),
            "machine": f"shared {os.cpu_count()}-core machine (other jobs running)",
        }

    def ended(key: str, run: dict[str, Any]) -> None:
        _report(key, run, runs, args.json)
        _write(out, record(False))  # after every run: an interrupted bench keeps what has ended

    with tempfile.TemporaryDirectory() as work:
        programs = {"with_locate": PROGRAM}
        if args.without_locate:
            programs["without_locate"] = _paper_program(Path(work))
        # every seed with LocateObject first (the figure the bench is for), then the comparison
        jobs = [(seed, key, program) for key, program in programs.items() for seed in seeds]
        if args.jobs == 1:
            for seed, key, program in jobs:
                ended(key, _run(program, seed, mm, deg, args.locate_noise, bound))
        else:
            with ProcessPoolExecutor(max_workers=args.jobs) as pool:
                futures: dict[Future[dict[str, Any]], str] = {
                    pool.submit(_run, program, seed, mm, deg, args.locate_noise, bound): key
                    for seed, key, program in jobs}
                for future in as_completed(futures):  # printed as they end, kept in seed order
                    ended(futures[future], future.result())
    final = record(True)
    _write(out, final)
    if args.json:
        print(json.dumps(final, indent=1))
    else:
        print(f"{final['succeeded']}/{args.seeds} seeds assembled the product with LocateObject, "
              f"{final['succeeded_without_locate']}/{args.seeds} without ({final['wall_seconds']} s wall, "
              f"{args.jobs} jobs)")
    return 0


def _write(path: Path, record: dict[str, Any]) -> None:
    """Write ``record`` to ``path`` whole (a temporary file renamed over it)."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
    os.replace(tmp, path)


if __name__ == "__main__":
    sys.exit(main())
