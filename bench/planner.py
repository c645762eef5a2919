"""Connected-cut enumeration against the brute-force baseline (section III-B).

For chain, cycle, star, 2 x k grid and complete liaison graphs, from n = 4 up to
the size where one enumeration takes about ``--limit`` seconds, both in the same
run: the top-down csg-cmp-pair enumeration (:func:`connected_cuts`) and a baseline
that tries every bipartition of every node. Connectivity only (no geometry, no
stability). Prints nodes, hyperarcs, plans, seconds, the ratio and the time per
hyperarc; ``--json`` prints one JSON list of records instead. On a shared machine a
single timing is at the mercy of the other processes: an enumeration that takes under
a second is timed ``--repeat`` times and the fastest run kept (the baseline twice when
that is short), so that the ratio compares undisturbed runs.

    python bench/planner.py [--json] [--limit 10] [--repeat 5] [--out bench/planner.json]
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


def run_one(graph: LiaisonGraph, cuts, repeat: int = 1) -> tuple[int, int, int, float]:
    """(nodes, hyperarcs, plans, seconds): the fastest of ``repeat`` enumerations (on a
    shared machine the minimum is the run least disturbed by other processes)."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        e = enumerate_nodes(graph, cuts=cuts)
        best = min(best, time.perf_counter() - t0)
    arcs = [Arc(c.parent, c.first, c.second) for cs in e.cuts.values() for c in cs]
    return len(e.nodes), len(arcs), count_plans(arcs, e.root), best


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", action="store_true", help="print one JSON list of records")
    parser.add_argument("--limit", type=float, default=10.0, help="stop a shape when one run exceeds this (s)")
    parser.add_argument("--out", default=str(Path(__file__).with_name("planner.json")), help="JSON file written")
    parser.add_argument("--repeat", type=int, default=5,
                        help="time each enumeration under a second this many times and keep the fastest (default 5)")
    args = parser.parse_args(argv)
    records = []
    steps = {"chain": 4, "cycle": 4, "star": 1, "grid": 2, "complete": 1}
    for name in ("chain", "cycle", "star", "grid", "complete"):
        n = 4
        baseline_on = True
        while True:
            g = shape(name, n)
            nodes, arcs, plans, seconds = run_one(g, connected_cuts)
            if seconds < 1.0 and args.repeat > 1:  # short runs: the fastest of several
                nodes, arcs, plans, seconds = run_one(g, connected_cuts, args.repeat)
            baseline = None
            if baseline_on or (name == "star" and g.n <= 16):
                _, barcs, _, baseline = run_one(g, brute_force_cuts, 1 if seconds * 50 > 20 else 2)
                assert barcs == arcs, (name, n, barcs, arcs)
                if baseline > args.limit:
                    baseline_on = False
            rec = {"shape": name, "n": g.n, "nodes": nodes, "hyperarcs": arcs, "plans": plans,
                   "seconds": round(seconds, 6),
                   "baseline_seconds": None if baseline is None else round(baseline, 6)}
            records.append(rec)
            if not args.json:
                ratio = f"{baseline / seconds:8.1f}x" if baseline else "       -"
                per = seconds / max(arcs, 1) * 1e6
                print(f"{name:8s} n={g.n:3d} nodes={nodes:9d} hyperarcs={arcs:10d} plans={plans:.3e} "
                      f"t={seconds:8.3f}s baseline={'-' if baseline is None else f'{baseline:8.3f}s'} "
                      f"ratio={ratio} {per:6.2f} us/hyperarc", flush=True)
            if seconds > args.limit:
                break
            n += steps[name]
    Path(args.out).write_text(json.dumps(records, indent=1) + "\n")
    if args.json:
        print(json.dumps(records))
    else:
        print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
