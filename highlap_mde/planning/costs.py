"""The evaluation criteria of section III-D and their weights.

Every criterion is a number in [0, 1] (0 best) before weighting; a plan's cost is
the sum over its nodes and hyperarcs, so the best plan is an exact minimal-cost
AND tree (:mod:`highlap_mde.planning.search`). All terms are local to one node or
one hyperarc -- that is what makes the search exact -- and each is defined from
the geometry and the stability analysis, never from component names.

Node cost (every OR node)
    ``w_stability * instability``. A subassembly that is handled freely may be put
    down in any orientation: its instability is the share of the searched gravity
    directions in which it is not stable (0 for TOTAL and for a single part, 1 for
    NONE). A subassembly that holds a fixed part stays in the fixture and only ever
    sees the workcell's gravity: its instability is 0 if it is stable in that one
    orientation, else 1. A less stable intermediate subassembly costs more.

Hyperarc terms. The *operation orientation* is the gravity direction in which the
operation runs: for a passive half held in the fixture (it holds a fixed part) the
workcell gravity; otherwise the passive half is turned so that the active half
comes from above (gravity = minus the depart direction) if it is stable that way,
else into the stable orientation closest to that.

``stability``
    0.5 if the passive half is not stable in the operation orientation (it would
    need an extra fixture) plus 0.5 if the result is not stable in it (the active
    half cannot be released).
``separability``
    ``(|active| - 1) / (|parent| - 1)``: moving a single part is easiest; a
    multi-part active half must be grasped and kept together while it moves.
``parallelism``
    ``1 / (n - 1)`` for a purely sequential operation (a single part joined to a
    subassembly of several parts), 0 for an operation that joins two subassemblies
    or two single parts, whose halves can be built side by side. Summed over a
    plan it is the share of sequential operations among the n - 1 of the plan.
``directionality``
    ``(1 - cos a) / 2`` with ``a`` the angle between the assembly motion (minus the
    depart direction) and the operation's gravity: 0 for a top-down motion, 0.5
    horizontal, 1 bottom-up.
``reorientations``
    ``(1 - cos b) / 2`` with ``b`` the angle between the operation orientation and
    the passive half's preferred stable orientation (the one its stability forces
    choose, section III-C): the passive half must be turned from where it rests.
    0 for a passive half in the fixture.

The arc cost is ``sum_k w_k term_k``. Weights come from the options, else from
the model's ``CostWeights``, else :data:`DEFAULT_WEIGHTS` (all 1).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from highlap_mde.errors import PlanningError

__all__ = ["CRITERIA", "DEFAULT_WEIGHTS", "weights_of", "weighted"]

CRITERIA = ("stability", "separability", "parallelism", "directionality", "reorientations")

DEFAULT_WEIGHTS: dict[str, float] = {k: 1.0 for k in CRITERIA}


def weights_of(assembly: Any, override: Mapping[str, float] | None = None) -> dict[str, float]:
    """The weights in force: the model's ``CostWeights`` (if any) updated by ``override``."""
    out = dict(DEFAULT_WEIGHTS)
    w = getattr(assembly, "weights", None)
    if w is not None:
        for k in CRITERIA:
            out[k] = float(getattr(w, k))
    if override:
        for k, v in override.items():
            if k not in CRITERIA:
                raise PlanningError(f"unknown cost criterion {k!r}; use one of {', '.join(CRITERIA)}")
            out[k] = float(v)
    return out


def weighted(terms: Mapping[str, float], weights: Mapping[str, float]) -> float:
    """The weighted sum of criterion values."""
    return float(sum(weights[k] * terms.get(k, 0.0) for k in CRITERIA))
