"""The local depart space (LDS) of a cut and a depart direction chosen from it.

With ``n_i`` the contact normals between the two halves, oriented from the passive
half into the active one, the LDS is the polyhedral cone of infinitesimal
translations of the active half::

    C = {d : n_i . d >= 0 for all i}

Let ``L = {d : n_i . d = 0 for all i}`` be its lineality space and ``dim C`` the
dimension of its linear span. ``dim C = 3 - rank(N_eq)`` where ``N_eq`` are the
*implicit equalities*: the normals with ``n_i . d = 0`` on all of C. A normal is an
implicit equality exactly when ``-n_i`` lies in the cone spanned by the normals
(Farkas), which a non-negative least-squares fit decides. The kinds (DESIGN §4):

====== ======= ==========================================
dim C  dim L   kind
====== ======= ==========================================
(no contact)   space
3      2       halfspace (all normals parallel)
3      1       quadrant (a wedge, e.g. two walls)
3      0       polygon (a pointed cone)
2      2       plane (opposite normals)
2      1       halfplane
2      0       sector
1      1       line (shaft in a through hole)
1      0       halfline (shaft against a shoulder)
0      0       point (no motion at all)
====== ======= ==========================================

``empty`` is not a cone: it is reported when the halves interpenetrate in the
assembled pose (the contacts contradict the geometry); the caller decides that.
Directions are unit vectors in the frame of the assembled product.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["DepartSpace", "depart_space", "unique_directions", "KINDS", "TOL"]

#: the eleven kinds, in the order of the metamodel's LocalDepartSpace literals
KINDS = ("space", "halfspace", "quadrant", "polygon", "plane", "halfplane", "sector", "line", "halfline",
         "point", "empty")

#: angular tolerance for parallel normals and zero dot products
TOL = 1e-7

_TABLE = {(3, 2): "halfspace", (3, 1): "quadrant", (3, 0): "polygon", (2, 2): "plane", (2, 1): "halfplane",
          (2, 0): "sector", (1, 1): "line", (1, 0): "halfline", (0, 0): "point"}


@dataclass(frozen=True)
class DepartSpace:
    """The cone C: its kind, its dimension and lineality, the (deduplicated) normals,
    which of them are implicit equalities, and a central direction (unit, or zero)."""

    kind: str
    dimension: int
    lineality: int
    normals: np.ndarray
    equalities: np.ndarray
    central: np.ndarray

    def contains(self, d: Sequence[float], tol: float = 1e-9) -> bool:
        """Whether the direction ``d`` is a translation the cone allows."""
        v = np.asarray(d, float)
        return bool(self.normals.size == 0 or np.all(self.normals @ v >= -tol))


def unique_directions(normals: Sequence[Sequence[float]] | np.ndarray, tol: float = 1e-6) -> np.ndarray:
    """Unit normals with (numerically) repeated directions removed, in first-seen order."""
    N = np.asarray(normals, float).reshape(-1, 3)
    norms = np.linalg.norm(N, axis=1)
    N = N[norms > 1e-12] / norms[norms > 1e-12, None]
    if len(N) == 0:
        return np.zeros((0, 3))
    # keep the first of each group of (numerically) equal directions
    dots = N @ N.T
    keep = np.ones(len(N), bool)
    for i in range(1, len(N)):
        if np.any(dots[i, :i][keep[:i]] > 1 - tol):
            keep[i] = False
    return N[keep]


def _rank(rows: np.ndarray) -> int:
    if rows.size == 0:
        return 0
    return int(np.linalg.matrix_rank(rows, tol=1e-6))


def depart_space(normals: Sequence[Sequence[float]] | np.ndarray) -> DepartSpace:
    """Classify the cone of the given normals (passive -> active, any frame)."""
    N = unique_directions(normals)
    if len(N) == 0:
        return DepartSpace("space", 3, 3, N, np.zeros(0, bool), np.zeros(3))
    eq = _implicit_equalities(N)
    lineality = 3 - _rank(N)
    dimension = 3 - _rank(N[eq])
    kind = _TABLE.get((dimension, lineality))
    if kind is None:  # cannot happen for a real cone; keep the classification total
        raise ValueError(f"unexpected cone: dimension {dimension}, lineality {lineality}")
    return DepartSpace(kind, dimension, lineality, N, eq, _central(N, eq, dimension))


def _implicit_equalities(N: np.ndarray) -> np.ndarray:
    """Which normals satisfy ``n_i . d = 0`` on all of C (``-n_i`` in cone(N)).

    Cheap certificates first: a direction of C with ``n_i . d > 0`` proves n_i strict
    (candidates: each normal and their sum); an exact non-negative combination
    proves it an equality. What neither settles goes to an LP feasibility test."""
    m = len(N)
    eq = np.zeros(m, bool)
    cand = np.vstack([N, N.sum(axis=0)])
    ok = np.all(N @ cand.T >= -1e-9, axis=0)
    strict = np.any((N @ cand[ok].T) > 1e-9, axis=1) if ok.any() else np.zeros(m, bool)
    for i in range(m):
        if strict[i]:
            continue
        if np.any(N @ -N[i] > 1 - 1e-9):
            eq[i] = True
            continue
        from scipy.optimize import nnls  # imported when needed: scipy.optimize takes a second to import

        x, _ = nnls(N.T, -N[i])
        if np.linalg.norm(N.T @ x + N[i]) < 1e-9:  # recomputed: nnls' own residual is not trusted
            eq[i] = True
            continue
        from scipy.optimize import linprog

        res = linprog(np.zeros(m), A_eq=N.T, b_eq=-N[i], bounds=[(0, None)] * m, method="highs")
        eq[i] = res.status == 0
    return eq


def _central(N: np.ndarray, eq: np.ndarray, dimension: int) -> np.ndarray:
    """The direction of C farthest from its facets: maximise s subject to
    ``n_i . d >= s`` (strict normals), ``n_i . d = 0`` (implicit equalities),
    ``|d|_inf <= 1``; then normalise. A cone with no strict normals (a plane or line
    through its lineality) returns a direction of its span, the zero vector for a point."""
    if dimension == 0:
        return np.zeros(3)
    strict = N[~eq]
    if len(strict) == 0:
        # a linear subspace: pick its first basis vector (deterministic)
        _, _, vt = np.linalg.svd(N[eq]) if eq.any() else (None, None, np.eye(3))
        basis = vt[_rank(N[eq]):]
        d = basis[0]
        # orient deterministically: largest component positive
        return d / np.linalg.norm(d) * (1 if d[np.argmax(np.abs(d))] > 0 else -1)
    if eq.any():
        _, _, vt = np.linalg.svd(N[eq])
        span = vt[_rank(N[eq]):]
    else:
        span = np.eye(3)
    mean = span.T @ (span @ strict.sum(axis=0))
    if np.linalg.norm(mean) > 1e-9:
        mean = mean / np.linalg.norm(mean)
        if np.all(strict @ mean > 1e-9):
            return mean
    c = np.zeros(4)
    c[3] = -1.0
    A_ub = np.hstack([-strict, np.ones((len(strict), 1))])
    b_ub = np.zeros(len(strict))
    A_eq = np.hstack([N[eq], np.zeros((int(eq.sum()), 1))]) if eq.any() else None
    b_eq = np.zeros(int(eq.sum())) if eq.any() else None
    from scipy.optimize import linprog

    res = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=b_eq,
                  bounds=[(-1, 1)] * 3 + [(0, 2)], method="highs")
    d = res.x[:3] if res.status == 0 else strict.sum(axis=0)
    norm = np.linalg.norm(d)
    if norm < 1e-12:
        return np.zeros(3)
    return d / norm
