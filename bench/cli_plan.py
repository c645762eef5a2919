"""``highlap plan`` on Cranfield as a user runs it: a fresh process, imports, validation,
planning and every output file (XMI, Fig. 6 text, DOT, HTML, SVG when Graphviz is there).

Each run is ``python -m highlap_mde.cli plan MODEL -o DIR`` in a new process, timed from
start to exit (wall seconds) together with the child's CPU time (user + system, from
``getrusage``: on a shared machine the wall time also holds the time spent waiting for a
core; the processes the command forks, see ``HIGHLAP_FORK`` in ``docs/planning.md``,
count too: it waits for them). The command process's own CPU time, without the processes
it forks (``own_cpu_seconds``), is recorded too: where those run on another core it is
the command's critical path, so it says what an idle machine would take when the load
keeps the wall time from saying it. For it the command runs as
``python -c "<run highlap_mde.cli.main(), then write os.times()>" plan MODEL -o DIR``, the
same code and arguments as ``-m highlap_mde.cli`` (``main()`` reads them from ``sys.argv``
and, being the program, may leave its objects to the exit). With ``--old TREE`` (a source tree of an earlier commit,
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

#: ``python -m highlap_mde.cli`` that also writes its own CPU times (os.times: user, system,
#: and those of the children it waited for) to the file named by HIGHLAP_BENCH_TIMES
_TIMED = ("import json, os, sys\n"
          "from highlap_mde.cli import main\n"
          "try:\n"
          "    code = main()\n"
          "finally:\n"
          "    t = os.times()\n"
          "    with open(os.environ['HIGHLAP_BENCH_TIMES'], 'w') as f:\n"
          "        json.dump([t.user, t.system, t.children_user, t.children_system], f)\n"
          "sys.exit(code)\n")


def one_run(model: Path, tree: Path | None, args: list[str], bytecode: bool = True) -> dict[str, Any]:
    """One ``highlap plan`` process: wall and CPU seconds, exit status, files written."""
    env = dict(os.environ)
    if bytecode:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
    else:
        env["PYTHONDONTWRITEBYTECODE"] = "1"
    if tree is not None:
        env["PYTHONPATH"] = str(tree) + os.pathsep + env.get("PYTHONPATH", "")
    with tempfile.TemporaryDirectory(prefix="highlap-cli-") as out, \
            tempfile.TemporaryDirectory(prefix="highlap-times-") as aside:
        times_file = Path(aside) / "times.json"
        env["HIGHLAP_BENCH_TIMES"] = str(times_file)
        cmd = [sys.executable, "-c", _TIMED, "plan", str(model), "-o", out, *args]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        load = os.getloadavg()[0]
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=out)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        files = sorted(p.name for p in Path(out).iterdir())
        times = json.loads(times_file.read_text()) if times_file.exists() else None
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"code": "old" if tree is not None else "current", "seconds": round(wall, 4),
            "cpu_seconds": round(cpu, 4),
            "own_cpu_seconds": None if times is None else round(times[0] + times[1], 4),
            "returncode": proc.returncode, "files": files, "loadavg_1min": round(load, 2)}


def summary(runs: list[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for code in ("current", "old"):
        mine = [r for r in runs if r["code"] == code and r["returncode"] == 0]
        if not mine:
            continue
        wall = [r["seconds"] for r in mine]
        cpu = [r["cpu_seconds"] for r in mine]
        own = [r["own_cpu_seconds"] for r in mine if r.get("own_cpu_seconds") is not None]
        out[code] = {"runs": len(mine), "best_seconds": min(wall), "median_seconds": round(statistics.median(wall), 4),
                     "best_cpu_seconds": min(cpu), "median_cpu_seconds": round(statistics.median(cpu), 4)}
        if own:
            out[code] |= {"best_own_cpu_seconds": min(own), "median_own_cpu_seconds": round(statistics.median(own), 4)}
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
            own = "" if r["own_cpu_seconds"] is None else f" ({r['own_cpu_seconds']:.3f} s its own)"
            print(f"{r['code']:7s} run {k + 1}: {r['seconds']:.3f} s wall, {r['cpu_seconds']:.3f} s CPU{own}, "
                  f"load {r['loadavg_1min']:.2f}, exit {r['returncode']}, {len(r['files'])} files", flush=True)
    document = {"model": str(model.relative_to(REPO)) if model.is_relative_to(REPO) else str(model),
                "command": "python -m highlap_mde.cli plan MODEL -o DIR " + " ".join(args.plan_args),
                "cpus": os.cpu_count(), "bytecode": "cached (one warm-up run first)" if bytecode else "none",
                "fork_policy": os.environ.get("HIGHLAP_FORK", "auto"),
                "runs": runs, "summary": summary(runs)}
    Path(args.out).write_text(json.dumps(document, indent=1) + "\n")
    for code, s in document["summary"].items():
        own = (f"; its own CPU best {s['best_own_cpu_seconds']:.3f} s, median {s['median_own_cpu_seconds']:.3f} s"
               if "best_own_cpu_seconds" in s else "")
        print(f"{code}: best {s['best_seconds']:.3f} s, median {s['median_seconds']:.3f} s wall; "
              f"CPU best {s['best_cpu_seconds']:.3f} s, median {s['median_cpu_seconds']:.3f} s{own} ({s['runs']} runs)")
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
