"""``highlap plan`` on Cranfield as a user runs it: a fresh process, imports, validation,
planning and every output file (XMI, Fig. 6 text, DOT, HTML, SVG when Graphviz is there).

Each run is ``python -m highlap_mde.cli plan MODEL -o DIR`` in a new process, timed from
start to exit (wall seconds) together with the child's CPU time (user + system, from
``getrusage``: on a shared machine the wall time also holds the time spent waiting for a
core; the processes the command forks, see ``HIGHLAP_FORK`` in ``docs/planning.md``,
count too: it waits for them). With ``--old TREE`` (a source tree of an earlier commit,
e.g. ``git archive <commit> | tar -x -C TREE``) the old code runs too, alternating with
the current one run by run, so both see the same machine load. Prints the best and the median of each, and writes
one JSON document ``{"runs": [...], "summary": {...}}`` to ``--out``.

The runs import compiled bytecode, as an installed command does: the child processes may
write ``__pycache__`` (``PYTHONDONTWRITEBYTECODE`` is removed from their environment) and
one uncounted warm-up run of each code comes first. ``--no-bytecode`` measures the other
case (every module of the package compiled from source in every run).

    python bench/cli_plan.py [--runs 7] [--old TREE] [--model examples/cranfield/cranfield.assembly.xmi]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
REPO = HERE.parent


def one_run(model: Path, tree: Path | None, args: list[str], bytecode: bool = True) -> dict[str, Any]:
    """One ``highlap plan`` process: wall and CPU seconds, exit status, files written."""
    env = dict(os.environ)
    if bytecode:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
    else:
        env["PYTHONDONTWRITEBYTECODE"] = "1"
    if tree is not None:
        env["PYTHONPATH"] = str(tree) + os.pathsep + env.get("PYTHONPATH", "")
    with tempfile.TemporaryDirectory(prefix="highlap-cli-") as out:
        cmd = [sys.executable, "-m", "highlap_mde.cli", "plan", str(model), "-o", out, *args]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        load = os.getloadavg()[0]
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=out)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        files = sorted(p.name for p in Path(out).iterdir())
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"code": "old" if tree is not None else "current", "seconds": round(wall, 4),
            "cpu_seconds": round(cpu, 4), "returncode": proc.returncode, "files": files,
            "loadavg_1min": round(load, 2)}


def summary(runs: list[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for code in ("current", "old"):
        mine = [r for r in runs if r["code"] == code and r["returncode"] == 0]
        if not mine:
            continue
        wall = [r["seconds"] for r in mine]
        cpu = [r["cpu_seconds"] for r in mine]
        out[code] = {"runs": len(mine), "best_seconds": min(wall), "median_seconds": round(statistics.median(wall), 4),
                     "best_cpu_seconds": min(cpu), "median_cpu_seconds": round(statistics.median(cpu), 4)}
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--model", default=str(REPO / "examples" / "cranfield" / "cranfield.assembly.xmi"))
    parser.add_argument("--runs", type=int, default=7, help="runs of each code (default 7)")
    parser.add_argument("--old", metavar="TREE", help="also run the highlap_mde of this source tree, alternating")
    parser.add_argument("--out", default=str(HERE / "cli_plan.json"), help="the JSON file written")
    parser.add_argument("--no-bytecode", action="store_true",
                        help="compile every module from source in every run (PYTHONDONTWRITEBYTECODE=1)")
    parser.add_argument("plan_args", nargs="*", help="more arguments for highlap plan (after --)")
    args = parser.parse_args(argv)
    model = Path(args.model).resolve()
    old = Path(args.old).resolve() if args.old else None
    trees = [None, old] if old is not None else [None]
    bytecode = not args.no_bytecode
    if bytecode:
        for tree in trees:  # the warm-up: writes the bytecode the counted runs import
            one_run(model, tree, args.plan_args)
    runs = []
    for k in range(args.runs):
        for tree in trees:
            r = one_run(model, tree, args.plan_args, bytecode)
            r["run"] = k + 1
            runs.append(r)
            print(f"{r['code']:7s} run {k + 1}: {r['seconds']:.3f} s wall, {r['cpu_seconds']:.3f} s CPU, "
                  f"load {r['loadavg_1min']:.2f}, exit {r['returncode']}, {len(r['files'])} files", flush=True)
    document = {"model": str(model.relative_to(REPO)) if model.is_relative_to(REPO) else str(model),
                "command": "python -m highlap_mde.cli plan MODEL -o DIR " + " ".join(args.plan_args),
                "cpus": os.cpu_count(), "bytecode": "cached (one warm-up run first)" if bytecode else "none",
                "fork_policy": os.environ.get("HIGHLAP_FORK", "auto"),
                "runs": runs, "summary": summary(runs)}
    Path(args.out).write_text(json.dumps(document, indent=1) + "\n")
    for code, s in document["summary"].items():
        print(f"{code}: best {s['best_seconds']:.3f} s, median {s['median_seconds']:.3f} s wall; "
              f"CPU best {s['best_cpu_seconds']:.3f} s, median {s['median_cpu_seconds']:.3f} s ({s['runs']} runs)")
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
