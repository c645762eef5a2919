"""The planner's output is the recorded one on every model in examples/ and tests/.

``tests/models/plan_fingerprints.json`` was recorded from the planner before its caches,
lazy checks and streaming output (see ``plan_fingerprints.py``): every node, hyperarc,
cost, stability and plan, and the bytes of the saved XMI, must come out the same.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from plan_fingerprints import CASES, FILE, fingerprint, plan_case

RECORDED = json.loads(FILE.read_text())


def _first_difference(a: object, b: object, where: str = "") -> str | None:
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                return f"{where}/{k}: only in one"
            d = _first_difference(a[k], b[k], f"{where}/{k}")
            if d:
                return d
        return None
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return f"{where}: {len(a)} items, recorded {len(b)}"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            d = _first_difference(x, y, f"{where}[{i}]")
            if d:
                return d
        return None
    return None if a == b else f"{where}: {a!r}, recorded {b!r}"


def test_every_case_is_recorded() -> None:
    assert sorted(RECORDED) == sorted(name for name, _, _ in CASES)


@pytest.mark.parametrize(("name", "spec", "options"), CASES, ids=[c[0] for c in CASES])
def test_plan_is_the_recorded_one(name: str, spec: str, options: dict, tmp_path: Path) -> None:
    graph, target = plan_case(spec, options, tmp_path)
    got = fingerprint(graph, target)
    diff = _first_difference(got, RECORDED[name])
    assert diff is None, diff


BEST_ONLY = [c for c in CASES if not c[2].get("connectivity_only") and c[2].get("k_best", 1) == 1]


@pytest.mark.parametrize(("name", "spec", "options"), BEST_ONLY, ids=[c[0] for c in BEST_ONLY])
def test_best_only_finds_the_recorded_best_plan(name: str, spec: str, options: dict, tmp_path: Path) -> None:
    """The top-down search without the whole graph keeps the same best plan: the same
    hyperarcs (nodes, stabilities, costs, depart directions) in the same order, the same cost."""
    graph, target = plan_case(spec, {**options, "best_only": True}, tmp_path)
    got = fingerprint(graph, target)
    recorded = RECORDED[name]
    diff = _first_difference(got["best"], recorded["best"], "best")
    assert diff is None, diff
    assert got["plans"][0][1] == pytest.approx(recorded["plans"][0][1], abs=1e-12)
    assert got["plan_count"] is None  # not counted without the whole graph
    # the graph holds the plan only: one node per subassembly of the plan tree
    assert got["counts"] == [2 * len(graph.assembly.components) - 1, len(graph.assembly.components) - 1]
