"""Recorded fingerprints of the planner's output on every model in examples/ and tests/.

A fingerprint is everything the AND/OR graph says -- digests of every node (its
components, node cost, stability, stable orientations with their forces, preferred
orientation) and of every hyperarc (its three nodes, SSRs, local depart space, depart
direction, cost and cost terms), the plans with their costs, the best plan in full and
the plan count -- plus the SHA-256 of the XMI bytes the graph saves as. ``tests/models/plan_fingerprints.json`` holds them as the
planner computed them before its caches, lazy checks and streaming output existed;
``test_planning_equality.py`` plans again and compares.

    python tests/plan_fingerprints.py --record   # rewrite the file (only when a change
                                                  # of the planner's results is intended)
"""

from __future__ import annotations

import argparse
import hashlib
import json
import re
import sys
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parent.parent
FILE = Path(__file__).with_name("models") / "plan_fingerprints.json"
sys.path.insert(0, str(REPO / "bench"))

#: (case name, model file relative to the repository or ``synthetic:<family>:<n>``, planner options)
CASES: list[tuple[str, str, dict[str, Any]]] = [
    (f"{p.relative_to(REPO)}", str(p.relative_to(REPO)), {})
    for p in sorted([*REPO.glob("examples/*/*.assembly.xmi"), *REPO.glob("tests/models/valid/*.assembly.xmi"),
                     *REPO.glob("tests/models/tasks/*.assembly.xmi")])
] + [
    ("motor k=3", "examples/motor/motor.assembly.xmi", {"k_best": 3}),
    ("motor weights", "examples/motor/motor.assembly.xmi",
     {"weights": {"stability": 2.0, "parallelism": 0.0, "directionality": 0.5}}),
    ("motor stable-only", "examples/motor/motor.assembly.xmi", {"stable_only": True}),
    ("cranfield connectivity-only", "examples/cranfield/cranfield.assembly.xmi", {"connectivity_only": True}),
    ("cranfield k=4", "examples/cranfield/cranfield.assembly.xmi", {"k_best": 4}),
    ("pegs5", "synthetic:pegs:5", {}),
    ("stack3", "synthetic:stack:3", {}),
]


def model_file(spec: str, folder: Path) -> Path:
    """The model file of a case (synthetic families are written into ``folder``)."""
    if spec.startswith("synthetic:"):
        import synthetic

        _, family, n = spec.split(":")
        return synthetic.write(family, int(n), folder)
    return REPO / spec


def _v(values: Any) -> list[float]:
    return [float(x) for x in values]


def fingerprint(graph: Any, target: Path) -> dict[str, Any]:
    """The fingerprint of an ``andor.AndOrGraph`` as it would be saved at ``target``."""
    from highlap_mde.model.resource import serialize

    def node(n: Any) -> list[Any]:
        orient = [[_v(o.gravity), float(o.maxContactForce)] for o in n.stableOrientations]
        pref = list(n.stableOrientations).index(n.preferred) if n.preferred is not None else None
        return [[c.name for c in n.components], float(n.nodeCost),
                n.stability.name if n.stability is not None else None, orient, pref]

    def arc(h: Any) -> list[Any]:
        t = h.costs
        terms = [float(getattr(t, k)) for k in ("stability", "separability", "parallelism", "directionality",
                                                 "reorientations")] if t is not None else None
        return [h.parent.number, h.active.number, h.passive.number, [s.eClass.name + ":" + str(s._internal_id)
                                                                     for s in h.ssrs],
                h.localDepartSpace.name if h.localDepartSpace is not None else None, _v(h.departDirection),
                float(h.arcCost), terms, h.stability.name if h.stability is not None else None]

    nodes = [node(n) for n in graph.nodes]
    arcs = [arc(h) for h in graph.hyperarcs]

    def named(h: Any) -> list[Any]:  # a hyperarc of a plan by what it joins, not by its numbers
        return [[node(n) for n in (h.parent, h.active, h.passive)], *arc(h)[3:]]

    return {
        "counts": [len(nodes), len(arcs)],
        "nodes_sha256": _digest(nodes),
        "hyperarcs_sha256": _digest(arcs),
        "plans": [[p.rank, float(p.totalCost), [h.number for h in p.hyperarcs]] for p in graph.plans],
        "best": [named(h) for h in graph.plans[0].hyperarcs] if graph.plans else None,
        "plan_count": int(graph.planCount) if graph.planCount is not None else None,
        "root": graph.root.number if graph.root is not None else None,
        # the schema location is the one part that depends on where the file is
        "sha256": hashlib.sha256(re.sub(rb'xsi:schemaLocation="[^"]*"', b"", serialize(graph, target))).hexdigest(),
    }


def _digest(value: Any) -> str:
    return hashlib.sha256(json.dumps(value, separators=(",", ":")).encode()).hexdigest()


def plan_case(spec: str, options: dict[str, Any], folder: Path) -> tuple[Any, Path]:
    """(AND/OR graph, the path it would be saved at) of one case."""
    from highlap_mde.model.resource import ModelSet
    from highlap_mde.planning import PlanOptions, plan

    path = model_file(spec, folder)
    assembly = ModelSet().load(path, expected="assembly.Assembly")
    graph = plan(assembly, PlanOptions(**options))
    return graph, path.with_name(path.name.replace(".assembly.xmi", ".andor.xmi"))


def record() -> None:
    import tempfile

    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, spec, options in CASES:
            graph, target = plan_case(spec, options, Path(tmp) / "synthetic")
            out[name] = fingerprint(graph, target)
            print(f"{name}: {out[name]['counts'][0]} nodes, {out[name]['counts'][1]} hyperarcs", flush=True)
    FILE.write_text(json.dumps(out, separators=(",", ":")) + "\n")
    print(f"wrote {FILE}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--record", action="store_true", help="plan every case and rewrite the file")
    if parser.parse_args().record:
        record()
