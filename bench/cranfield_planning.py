"""Full planning of the shipped examples (geometry, sweeps, stability): time and where it goes.

Runs ``highlap_mde.planning.plan_with_result`` on each model ``--repeat`` times in a
fresh process state (mesh caches cleared) and reports the fastest run: wall seconds,
CPU seconds of this process, and the planner's own breakdown (contacts and their mesh
check, meshing and convex pieces, local depart spaces, sweeps, stability programmes,
enumeration, search), plus the counts. Target: Cranfield under 2 s on a 2-core machine.

    python bench/cranfield_planning.py [--json] [--repeat 3] [MODEL ...]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from highlap_mde.geometry import clear_cache
from highlap_mde.model.resource import ModelSet
from highlap_mde.planning import plan_with_result

REPO = Path(__file__).resolve().parent.parent
DEFAULT = [REPO / "examples" / "cranfield" / "cranfield.assembly.xmi", REPO / "examples" / "motor" / "motor.assembly.xmi"]


def measure(path: Path, repeat: int) -> dict:
    best = None
    for _ in range(repeat):
        clear_cache()
        assembly = ModelSet().load(path)
        w0, c0 = time.perf_counter(), time.process_time()
        graph, result = plan_with_result(assembly)
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        if best is None or wall < best["seconds"]:
            best = {"model": path.name, "seconds": round(wall, 4), "cpu_seconds": round(cpu, 4),
                    "nodes": len(graph.nodes), "hyperarcs": len(graph.hyperarcs), "plans": int(graph.planCount),
                    "breakdown": {k: round(v, 4) for k, v in result.timings.items()},
                    "best_plan": [[c.name for c in h.active.components] for h in graph.plans[0].hyperarcs]}
    assert best is not None
    return best


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("models", nargs="*", type=Path, default=DEFAULT)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--out", default=str(Path(__file__).with_name("cranfield_planning.json")))
    args = parser.parse_args(argv)
    records = [measure(p, args.repeat) for p in args.models]
    Path(args.out).write_text(json.dumps(records, indent=1) + "\n")
    if args.json:
        print(json.dumps(records))
        return 0
    for r in records:
        print(f"{r['model']}: {r['seconds']:.3f} s wall, {r['cpu_seconds']:.3f} s CPU; {r['nodes']} nodes, "
              f"{r['hyperarcs']} hyperarcs, {r['plans']} plans")
        for k, v in r["breakdown"].items():
            print(f"    {k:12s} {v:8.3f} s")
        print("    best plan (active part of each step): " + " | ".join(", ".join(a) for a in r["best_plan"]))
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
