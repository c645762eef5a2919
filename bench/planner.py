"""Connected-cut enumeration against the brute-force baseline (section III-B).

For chain, cycle, star, 2 x k grid and complete liaison graphs, from n = 4 up to
the size where one enumeration takes about ``--limit`` seconds, both in the same
run: the top-down csg-cmp-pair enumeration (:func:`connected_cuts`) and a baseline
that tries every bipartition of every node. Connectivity only (no geometry, no
stability). Prints nodes, hyperarcs, plans, seconds, the ratio and the time per
hyperarc; ``--json`` prints one JSON list of records instead. On a shared machine a
single timing is at the mercy of the other processes: an enumeration that takes under
a second is timed ``--repeat`` times and the fastest run kept (the baseline twice when
that is short, and on the star; three times on the 16-part star), in wall time and in
CPU time of the process (``cpu_seconds``, ``ratio_cpu``: the time the process waited for
a core left out), so that the ratio compares undisturbed runs.

    python bench/planner.py [--json] [--limit 10] [--repeat 5] [--out bench/planner.json] [--shapes star]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from highlap_mde.planning.cutsets import brute_force_cuts, connected_cuts, enumerate_nodes
from highlap_mde.planning.liaison import LiaisonGraph
from highlap_mde.planning.search import Arc, count_plans


def shape(name: str, n: int) -> LiaisonGraph:
    if name == "chain":
        return LiaisonGraph(n, [(i, i + 1) for i in range(n - 1)])
    if name == "cycle":
        return LiaisonGraph(n, [(i, (i + 1) % n) for i in range(n)])
    if name == "star":
        return LiaisonGraph(n, [(0, i) for i in range(1, n)])
    if name == "grid":
        k = n // 2
        edges = [(i, i + 1) for i in range(k - 1)] + [(k + i, k + i + 1) for i in range(k - 1)]
        return LiaisonGraph(2 * k, edges + [(i, k + i) for i in range(k)])
    if name == "complete":
        return LiaisonGraph(n, [(i, j) for i in range(n) for j in range(i + 1, n)])
    raise ValueError(name)


def run_one(graph: LiaisonGraph, cuts, repeat: int = 1) -> tuple[int, int, int, float, float]:
    """(nodes, hyperarcs, plans, seconds, cpu seconds): the fastest of ``repeat``
    enumerations, in wall time and in this process's CPU time (on a shared machine the
    minimum is the run least disturbed by other processes, and the CPU time leaves out
    the time the process waited for a core)."""
    best = best_cpu = float("inf")
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        e = enumerate_nodes(graph, cuts=cuts)
        best_cpu = min(best_cpu, time.process_time() - c0)
        best = min(best, time.perf_counter() - t0)
    arcs = [Arc(c.parent, c.first, c.second) for cs in e.cuts.values() for c in cs]
    return len(e.nodes), len(arcs), count_plans(arcs, e.root), best, best_cpu


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", action="store_true", help="print one JSON list of records")
    parser.add_argument("--limit", type=float, default=10.0, help="stop a shape when one run exceeds this (s)")
    parser.add_argument("--out", default=str(Path(__file__).with_name("planner.json")), help="JSON file written")
    parser.add_argument("--repeat", type=int, default=5,
                        help="time each enumeration under a second this many times and keep the fastest (default 5)")
    parser.add_argument("--shapes", help="comma-separated shapes to run (default all); the records of the other "
                                         "shapes in the --out file are kept")
    args = parser.parse_args(argv)
    shapes = args.shapes.split(",") if args.shapes else ["chain", "cycle", "star", "grid", "complete"]
    records = []
    steps = {"chain": 4, "cycle": 4, "star": 1, "grid": 2, "complete": 1}
    for name in shapes:
        n = 4
        baseline_on = True
        while True:
            g = shape(name, n)
            nodes, arcs, plans, seconds, cpu = run_one(g, connected_cuts)
            if seconds < 1.0 and args.repeat > 1:  # short runs: the fastest of several
                nodes, arcs, plans, seconds, cpu = run_one(g, connected_cuts, args.repeat)
            baseline = baseline_cpu = None
            if baseline_on or (name == "star" and g.n <= 16):
                # the baseline's fastest of two runs too (three for the star of the done-when
                # figure), so that neither side of the ratio is a lucky or an unlucky run
                runs = 3 if name == "star" and g.n == 16 else 2 if seconds * 50 < 20 or name == "star" else 1
                _, barcs, _, baseline, baseline_cpu = run_one(g, brute_force_cuts, runs)
                assert barcs == arcs, (name, n, barcs, arcs)
                if baseline > args.limit:
                    baseline_on = False
            rec = {"shape": name, "n": g.n, "nodes": nodes, "hyperarcs": arcs, "plans": plans,
                   "seconds": round(seconds, 6),
                   "baseline_seconds": None if baseline is None else round(baseline, 6),
                   "cpu_seconds": round(cpu, 6),
                   "baseline_cpu_seconds": None if baseline_cpu is None else round(baseline_cpu, 6),
                   # the ratio of the fastest CPU times (the least disturbed runs of both)
                   "ratio_cpu": None if not baseline_cpu or not cpu else round(baseline_cpu / cpu, 2)}
            records.append(rec)
            if not args.json:
                ratio = f"{baseline / seconds:8.1f}x" if baseline else "       -"
                ratio_cpu = f"{rec['ratio_cpu']:8.1f}x" if rec["ratio_cpu"] else "       -"
                per = seconds / max(arcs, 1) * 1e6
                print(f"{name:8s} n={g.n:3d} nodes={nodes:9d} hyperarcs={arcs:10d} plans={plans:.3e} "
                      f"t={seconds:8.3f}s baseline={'-' if baseline is None else f'{baseline:8.3f}s'} "
                      f"ratio={ratio} cpu ratio={ratio_cpu} {per:6.2f} us/hyperarc", flush=True)
            if seconds > args.limit:
                break
            n += steps[name]
    if args.shapes and Path(args.out).exists():  # keep the other shapes' records, in the shapes' order
        kept = [r for r in json.loads(Path(args.out).read_text()) if r["shape"] not in shapes]
        order = ["chain", "cycle", "star", "grid", "complete"]
        records = sorted(kept + records, key=lambda r: order.index(r["shape"]) if r["shape"] in order else len(order))
    Path(args.out).write_text(json.dumps(records, indent=1) + "\n")
    if args.json:
        print(json.dumps(records))
    else:
        print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
