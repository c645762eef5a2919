"""Stability with friction (section III-C): a linear programme per gravity direction.

A subassembly is a set of rigid bodies, one of which is *held* (the fixtured part
if the subassembly has one, else the heaviest; a subassembly resting on a support
is modelled by holding the support). For a gravity vector ``g`` (world frame of
the assembled product, m/s^2) the subassembly is stable iff contact forces exist
that hold every other body in equilibrium of force and torque:

* at every vertex of every contact region a compressive force inside the
  linearised friction cone: ``f = sum_e lambda_e (n + mu t_e)``, ``lambda_e >= 0``,
  four edges ``t_e = +-t1, +-t2`` (a pyramid inscribed in Coulomb's cone, so the
  test is conservative); ``n`` points from p toward q and ``f`` acts on q, ``-f`` on p;
* frictionless contacts (``mu = 0``) push along ``n`` only;
* attached contacts (glue, pressure fit, screw) add an unbounded force in every
  direction at each vertex;
* per body: ``sum f + m g = 0`` and ``sum (x - c) x f = 0`` about its centre of mass c.

The programme minimises the largest normal force ``t`` (so its optimum is the
*found* force of the orientation, in newtons) and is solved by HiGHS through
``highspy`` (one kept model per subassembly; ``scipy.optimize.linprog`` is the
reference the tests compare it with). The stable set of gravity vectors is a convex cone (the
projection of a polyhedral cone), so a direction that is a non-negative
combination of directions already proven stable is stable too, with the combined
forces as its equilibrium; this saves most programmes for the 26 directions.

:data:`DIRECTIONS` is the documented search set: the 26 directions of a cube's
faces, edges and corners. TOTAL = stable in all, PARTIAL = in some, NONE = in none;
a single part is TOTAL. The preferred orientation is the stable direction with the
smallest largest contact force (ties: the one closest to the workcell gravity).
"""

from __future__ import annotations

import itertools
import math
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, cast

import highspy
import numpy as np

from highlap_mde._fork import note_native_threads
from highlap_mde.geometry.polygon import cross, perpendicular_basis

__all__ = ["Body", "ContactPoint", "ContactArrays", "Equilibrium", "StabilityResult", "DIRECTIONS", "equilibrium", "classify"]


def _directions() -> np.ndarray:
    out = [v for v in itertools.product((-1, 0, 1), repeat=3) if any(v)]
    # faces first, then edges, then corners: the convex-cone shortcut needs faces first
    out.sort(key=lambda v: (sum(map(abs, v)), v))
    return np.array([np.array(v, float) / math.sqrt(sum(map(abs, v))) for v in out])


#: the 26 searched gravity directions (unit vectors): 6 faces, 12 edges, 8 corners
DIRECTIONS = _directions()


@dataclass(frozen=True)
class Body:
    """A rigid body: mass (kg) and centre of mass (m, world frame)."""

    name: str
    mass: float
    com: tuple[float, float, float]


@dataclass(frozen=True)
class ContactPoint:
    """A vertex of a contact region between bodies p and q (indices into the bodies).

    ``normal`` is the unit normal from p toward q; ``mu`` the friction coefficient
    (0: frictionless); ``attached`` true for glue, pressure fit or screw."""

    p: int
    q: int
    point: tuple[float, float, float]
    normal: tuple[float, float, float]
    mu: float = 0.0
    attached: bool = False


@dataclass
class ContactArrays:
    """Contact points as arrays (the planner's fast path): body indices p, q; points and
    normals (k, 3); friction coefficients; attached flags."""

    p: np.ndarray
    q: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    mu: np.ndarray
    attached: np.ndarray

    @staticmethod
    def of(contacts: Sequence[ContactPoint]) -> ContactArrays:
        return ContactArrays(np.array([c.p for c in contacts], int), np.array([c.q for c in contacts], int),
                             np.array([c.point for c in contacts], float).reshape(-1, 3),
                             np.array([c.normal for c in contacts], float).reshape(-1, 3),
                             np.array([c.mu for c in contacts], float), np.array([c.attached for c in contacts], bool))


@dataclass
class Equilibrium:
    """The outcome for one gravity direction: stable or not, the largest normal
    contact force found (N) and the force on q at each contact point (N, world)."""

    stable: bool
    max_force: float = math.inf
    forces: np.ndarray | None = None


@dataclass
class StabilityResult:
    """TOTAL / PARTIAL / NONE, the stable directions with their largest contact force,
    and the preferred one (index into ``stable``); ``solves`` counts the linear
    programmes solved to find it (for the benchmarks; not part of the outcome)."""

    kind: str
    stable: list[tuple[np.ndarray, float]] = field(default_factory=list)
    preferred: int | None = None
    held: int | None = None
    solves: int = field(default=0, compare=False)

    @property
    def fraction(self) -> float:
        """The share of the searched directions that are stable."""
        return len(self.stable) / len(DIRECTIONS)


def _quiet_highs() -> highspy.Highs:
    """A HiGHS instance that prints nothing.

    ``highspy.Highs()`` already calls into HiGHS (it installs its callback hook)
    before any option can be set, and HiGHS then writes its banner to the process's
    standard output, which would corrupt ``highlap plan --json``: the instance is made
    with file descriptor 1 pointed at the null device."""
    note_native_threads("highs")  # HiGHS starts a worker thread when it first solves
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 1)
            h = highspy.Highs()
            h.setOptionValue("output_flag", False)
    finally:
        os.dup2(saved, 1)
        os.close(saved)
    return h


def _csc(A: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The compressed-column form of a dense matrix (column starts, row indices, values;
    the non-zeros column by column, rows ascending), as ``scipy.sparse.csc_matrix`` makes
    it, without importing scipy."""
    cols, rows = np.nonzero(A.T)
    start = np.zeros(A.shape[1] + 1, np.int32)
    np.cumsum(np.bincount(cols, minlength=A.shape[1]), out=start[1:])
    return start, rows.astype(np.int32), np.ascontiguousarray(A[rows, cols], dtype=float)


#: HiGHS instances whose model is no longer used, for the next one (making an instance
#: costs about as much as a small solve)
_IDLE: list[highspy.Highs] = []


class _DirectLP:
    """A HiGHS model kept across solves: only the equality right-hand sides change.

    Same solver as ``scipy.optimize.linprog(method="highs")`` without its per-call set-up;
    a solve starts from the previous basis."""

    def __init__(self, cost: np.ndarray, A: np.ndarray, row_lo: np.ndarray, row_hi: np.ndarray,
                 col_lo: np.ndarray, col_hi: np.ndarray) -> None:
        start, index, value = _csc(A)
        lp = highspy.HighsLp()
        lp.num_col_, lp.num_row_ = A.shape[1], A.shape[0]
        lp.a_matrix_.num_col_, lp.a_matrix_.num_row_ = A.shape[1], A.shape[0]
        lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        lp.col_cost_ = cost
        lp.col_lower_ = col_lo
        lp.col_upper_ = col_hi
        lp.row_lower_ = row_lo
        lp.row_upper_ = row_hi
        lp.a_matrix_.start_ = start
        lp.a_matrix_.index_ = index
        lp.a_matrix_.value_ = value
        self._rows = np.arange(A.shape[0], dtype=np.int32)
        self.highs: Any
        if _IDLE:
            self.highs = _IDLE.pop()  # a new model replaces the last one with its basis and solution
        else:
            self.highs = _quiet_highs()
            self.highs.setOptionValue("presolve", "off")  # keep the basis between right-hand sides
        self.highs.passModel(lp)

    def release(self) -> None:
        """Give the HiGHS instance back for the next model (this one is then unusable)."""
        if self.highs is not None and len(_IDLE) < 4:
            _IDLE.append(self.highs)
        self.highs = None

    def solve(self, rows: int, rhs: np.ndarray, duals: bool = True) -> tuple[bool, np.ndarray, np.ndarray, float]:
        """Set rows 0..rows-1 to equal ``rhs``; (optimal, x, row duals, objective); when
        infeasible, the row duals are HiGHS's dual (Farkas) ray, if it has one. Without
        ``duals`` an optimal solve returns no row duals (empty) and no objective (nan):
        the min-max programme needs its primal solution only."""
        values = np.ascontiguousarray(rhs[:rows], dtype=float)
        # all rows at once (in the binding, missing from highspy's type stubs)
        cast(Any, self.highs).changeRowsBounds(rows, self._rows[:rows], values, values)
        self.highs.run()
        status = self.highs.getModelStatus()
        if status != highspy.HighsModelStatus.kOptimal:
            ray = np.zeros(0)
            if status == highspy.HighsModelStatus.kInfeasible:
                # in the binding, missing from highspy's type stubs
                _, has_ray, values = cast(Any, self.highs).getDualRay()
                if has_ray:
                    ray = np.asarray(values, float)
            return False, np.zeros(0), ray, math.inf
        sol = self.highs.getSolution()
        if not duals:
            return True, np.asarray(sol.col_value), np.zeros(0), math.nan
        return True, np.asarray(sol.col_value), np.asarray(sol.row_dual), float(self.highs.getInfo().objective_function_value)


#: use the kept HiGHS models (True) or one ``linprog`` call per programme (False: the
#: reference the tests compare the kept models with)
DIRECT = True


class _Programme:
    """The constraint matrix of one subassembly, built once for all gravity directions."""

    def __init__(self, bodies: Sequence[Body], contacts: Sequence[ContactPoint] | ContactArrays, held: int) -> None:
        c = contacts if isinstance(contacts, ContactArrays) else ContactArrays.of(contacts)
        self.bodies = bodies
        self.held = held
        free = [i for i in range(len(bodies)) if i != held]
        self.free = free
        row = np.full(len(bodies), -1)
        row[free] = np.arange(len(free))
        k = len(c.p)
        normals = c.normals / np.maximum(np.linalg.norm(c.normals, axis=1, keepdims=True), 1e-300)
        t1, t2 = perpendicular_basis(normals)
        fr = np.nonzero(c.mu > 0)[0]
        nf = np.nonzero(c.mu <= 0)[0]
        at = np.nonzero(c.attached)[0]
        mu = c.mu[fr, None]
        parts_d = [normals[fr] + mu * t1[fr], normals[fr] - mu * t1[fr], normals[fr] + mu * t2[fr],
                   normals[fr] - mu * t2[fr], normals[nf]]
        parts_o = [fr, fr, fr, fr, nf]
        D = np.vstack(parts_d + [np.tile(np.eye(3), (len(at), 1))]).reshape(-1, 3)
        own = np.concatenate(parts_o + [np.repeat(at, 3)]).astype(int)
        kinds = np.concatenate([np.zeros(4 * len(fr) + len(nf), int), np.ones(3 * len(at), int)])
        self.directions = D
        self.pushing = kinds == 0
        self.contact_of = own
        self.ncontacts = k
        nvar = len(D)
        A = np.zeros((6 * len(free), nvar))
        if nvar:
            X = c.points[own]
            coms = np.array([b.com for b in bodies], float)
            cols = np.arange(nvar)
            for body_idx, sign in ((c.q[own], 1.0), (c.p[own], -1.0)):
                r = row[body_idx]
                sel = r >= 0
                if not sel.any():
                    continue
                torque = cross(X[sel] - coms[body_idx[sel]], D[sel])
                # every (row, column) once per pass (a column is one contact point of one
                # pair of bodies, p != q): plain assignment equals adding to the zeros
                rows, cs = 6 * r[sel], cols[sel]
                for j in range(3):
                    A[rows + j, cs] += sign * D[sel, j]
                    A[rows + 3 + j, cs] += sign * torque[:, j]
        self.A = A
        # the columns of the pushing and of the free (attached) forces, for the dual checks
        self._A_push_T = A[:, self.pushing].T
        self._A_free_T = A[:, ~self.pushing].T
        self.masses = np.array([bodies[b].mass for b in free])
        # per contact point: the sum of its pushing lambdas <= t
        push_idx = np.nonzero(self.pushing)[0]
        self._push_idx = push_idx
        self._push_owner = own[push_idx]
        pts, inv = np.unique(own[push_idx], return_inverse=True)
        U = np.zeros((len(pts), nvar + 1))
        U[inv, push_idx] = 1.0
        U[:, -1] = -1.0
        self.U = U
        self._rhs_key: bytes | None = None
        self._rhs_value = np.zeros(0)
        self._minmax: _DirectLP | None = None
        self.last_ray: np.ndarray | None = None
        self._elastic: _DirectLP | None = None
        #: linear programmes solved on this subassembly so far
        self.solves = 0

    def release(self) -> None:
        """Give the HiGHS instances back (when no more programmes of this subassembly follow)."""
        for lp in (self._minmax, self._elastic):
            if lp is not None:
                lp.release()
        self._minmax = self._elastic = None

    def rhs(self, g: np.ndarray) -> np.ndarray:
        """The equality right-hand side under gravity ``g`` (the force rows -m g, torque
        rows 0). The last one is kept (a solve, its check and its certificate ask for the
        same g): callers must not modify it."""
        g = np.asarray(g, float)
        key = g.tobytes()
        if key == self._rhs_key:
            return self._rhs_value
        b = np.zeros(6 * len(self.free))
        b.reshape(-1, 6)[:, :3] = -self.masses[:, None] * g  # the force rows: -m g
        self._rhs_key, self._rhs_value = key, b
        return b

    def normal_forces(self, lam: np.ndarray) -> np.ndarray:
        """The normal force at each contact point (sum of its pushing edges, added in
        column order as ``np.add.at`` would)."""
        return np.bincount(self._push_owner, weights=lam[self._push_idx], minlength=self.ncontacts)

    def max_normal_force(self, lam: np.ndarray) -> float:
        """The largest normal force (N) of the forces ``lam`` (0 without contacts)."""
        return float(np.max(self.normal_forces(lam), initial=0.0))

    def solve(self, g: np.ndarray, forces: bool = True) -> tuple[Equilibrium, np.ndarray | None]:
        """The min-max-force equilibrium under ``g``, or unstable; without ``forces`` the
        equilibrium holds no contact forces (``forces`` None) and its largest force is
        left to :meth:`max_normal_force` of the returned lambdas."""
        if not self.free:
            return Equilibrium(True, 0.0, np.zeros((0, 3))), np.zeros(0)
        nvar = len(self.directions)
        if nvar == 0:
            ok = bool(np.allclose(g, 0))
            return Equilibrium(ok, 0.0 if ok else math.inf), None
        b = self.rhs(g)
        m = self.A.shape[0]
        self.solves += 1
        if DIRECT:
            if self._minmax is None:
                c = np.zeros(nvar + 1)
                c[-1] = 1.0
                A = np.vstack([np.hstack([self.A, np.zeros((m, 1))]), self.U]) if len(self.U) else \
                    np.hstack([self.A, np.zeros((m, 1))])
                lo = np.concatenate([b, np.full(len(self.U), -np.inf)])
                hi = np.concatenate([b, np.zeros(len(self.U))])
                col_lo = np.concatenate([np.where(self.pushing, 0.0, -np.inf), [0.0]])
                self._minmax = _DirectLP(c, A, lo, hi, col_lo, np.full(nvar + 1, np.inf))
            ok, x, ray, _ = self._minmax.solve(m, b, duals=False)
            if not ok:
                self.last_ray = ray[:m] if len(ray) >= m else None
                return Equilibrium(False), None
            lam = x[:nvar]
        else:
            c = np.zeros(nvar + 1)
            c[-1] = 1.0
            A_eq = np.hstack([self.A, np.zeros((m, 1))])
            bounds = [(0, None) if p else (None, None) for p in self.pushing] + [(0, None)]
            from scipy.optimize import linprog  # the reference path only: imported when used

            res = linprog(c, A_ub=self.U if len(self.U) else None,
                          b_ub=np.zeros(len(self.U)) if len(self.U) else None,
                          A_eq=A_eq, b_eq=b, bounds=bounds, method="highs")
            if res.status != 0:
                return Equilibrium(False), None
            lam = res.x[:nvar]
        if not self.check(lam, g):
            return Equilibrium(False), None
        if not forces:
            return Equilibrium(True, math.nan), lam
        return Equilibrium(True, self.max_normal_force(lam), self.forces(lam)), lam

    def ray_certificate(self, g: np.ndarray) -> np.ndarray | None:
        """The certificate of :meth:`certificate` from the dual ray of the last infeasible
        min-max solve (no extra programme), or None when that ray does not verify."""
        y0 = self.last_ray
        if y0 is None or not len(y0):
            return None
        b = self.rhs(g)
        for y in (y0, -y0):
            scale = max(1.0, float(np.abs(y).max()))
            if float(b @ y) <= 1e-9 * scale * max(1.0, float(np.abs(b).max())):
                continue
            if np.any(self._A_push_T @ y > 1e-9 * scale) or np.any(np.abs(self._A_free_T @ y) > 1e-9 * scale):
                continue
            c = np.zeros(3)
            for k, mass in enumerate(self.masses):
                c -= mass * y[6 * k:6 * k + 3]
            return c
        return None

    def certificate(self, g: np.ndarray) -> np.ndarray | None:
        """A vector c with ``c . g' > 0`` for every gravity vector g' proven unstable (see
        :meth:`_elastic_solve`), or None."""
        return self._elastic_solve(g)[0]

    def _elastic_solve(self, g: np.ndarray) -> tuple[np.ndarray | None, float]:
        """A vector c with ``c . g' > 0`` for every gravity vector g' proven unstable, from
        the dual of the elastic programme ``min sum|s|: A lam + s = b(g)`` (Farkas).

        Any dual-feasible y (A_push^T y <= 0, A_free^T y = 0) bounds the elastic optimum
        for every right-hand side from below by ``b(g')^T y``; b(g') = -sum m_k g' on the
        force rows, so ``c = -sum_k m_k y_k`` certifies all g' with ``c . g' > 0``."""
        nvar = len(self.directions)
        m = self.A.shape[0]
        b = self.rhs(g)
        self.solves += 1
        if DIRECT:
            if self._elastic is None:
                cost = np.concatenate([np.zeros(nvar), np.ones(2 * m)])
                A = np.hstack([self.A, np.eye(m), -np.eye(m)])
                col_lo = np.concatenate([np.where(self.pushing, 0.0, -np.inf), np.zeros(2 * m)])
                self._elastic = _DirectLP(cost, A, b, b, col_lo, np.full(nvar + 2 * m, np.inf))
            ok, _, y, fun = self._elastic.solve(m, b)
            if not ok:
                return None, math.inf
            if fun <= 1e-9:
                return None, fun
        else:
            cost = np.concatenate([np.zeros(nvar), np.ones(2 * m)])
            A_eq = np.hstack([self.A, np.eye(m), -np.eye(m)])
            bounds = [(0, None) if p else (None, None) for p in self.pushing] + [(0, None)] * (2 * m)
            from scipy.optimize import linprog

            res = linprog(cost, A_eq=A_eq, b_eq=b, bounds=bounds, method="highs")
            if res.status != 0:
                return None, math.inf
            fun = float(res.fun)
            if fun <= 1e-9:
                return None, fun
            y = np.asarray(res.eqlin.marginals, float)
        # keep only a certificate that is dual feasible to a safe margin
        scale = max(1.0, float(np.abs(y).max()))
        if np.any(self._A_push_T @ y > 1e-9 * scale) or np.any(np.abs(self._A_free_T @ y) > 1e-9 * scale):
            return None, fun
        c = np.zeros(3)
        for k, mass in enumerate(self.masses):
            c -= mass * y[6 * k:6 * k + 3]
        return c, fun

    def forces(self, lam: np.ndarray) -> np.ndarray:
        out = np.zeros((self.ncontacts, 3))
        np.add.at(out, self.contact_of, lam[:, None] * self.directions)
        return out

    def check(self, lam: np.ndarray, g: np.ndarray) -> bool:
        b = self.rhs(g)
        # np.allclose(A @ lam, b, atol=...) without its generic set-up (same test: rtol 1e-5)
        scale = np.abs(b)
        atol = 1e-7 * max(1.0, float(scale.max(initial=0.0)))
        return bool(np.all(np.abs(self.A @ lam - b) <= atol + 1e-05 * scale))


def default_held(bodies: Sequence[Body], fixed: Sequence[int] = ()) -> int:
    """The held body: the first fixtured one, else the heaviest (first among equals)."""
    if fixed:
        return fixed[0]
    return max(range(len(bodies)), key=lambda i: (bodies[i].mass, -i))


def equilibrium(bodies: Sequence[Body], contacts: Sequence[ContactPoint] | ContactArrays, gravity: Sequence[float],
                held: int | None = None) -> Equilibrium:
    """Whether the bodies are stable under ``gravity`` (m/s^2, world) with ``held`` fixed."""
    held = default_held(bodies) if held is None else held
    prog = _Programme(bodies, contacts, held)
    try:
        eq, _ = prog.solve(np.asarray(gravity, float))
    finally:
        prog.release()
    return eq


def classify(bodies: Sequence[Body], contacts: Sequence[ContactPoint] | ContactArrays, g: float = 9.81,
             held: int | None = None, workcell_down: Sequence[float] = (0.0, 0.0, -1.0),
             exhaustive: bool = False) -> StabilityResult:
    """TOTAL / PARTIAL / NONE over :data:`DIRECTIONS` (gravity magnitude ``g``).

    ``exhaustive`` solves one programme per direction (no cone shortcuts; for tests)."""
    if len(bodies) <= 1:
        return StabilityResult("TOTAL", [(d.copy(), 0.0) for d in DIRECTIONS],
                               preferred=_closest(DIRECTIONS, workcell_down), held=0)
    held = default_held(bodies) if held is None else held
    prog = _Programme(bodies, contacts, held)
    try:
        return _classify(prog, g, workcell_down, exhaustive)
    finally:
        prog.release()


def _classify(prog: _Programme, g: float, workcell_down: Sequence[float], exhaustive: bool) -> StabilityResult:
    solved: dict[int, np.ndarray] = {}
    stable: list[tuple[np.ndarray, float]] = []
    #: (certificate c, its threshold 1e-7 max(1, |c| g)): c.d g above it proves d unstable
    certificates: list[tuple[np.ndarray, float]] = []
    # faces first: the combinations need them (the order was measured: this one needs
    # the fewest programmes on the shipped examples)
    for i, d in enumerate(DIRECTIONS):
        if not exhaustive and any(float(c @ d) * g > bound for c, bound in certificates):
            continue  # proven unstable by an earlier programme's dual
        lam = None
        if i >= 6 and not exhaustive:
            # a non-negative combination of stable face directions is stable (convex cone)
            parts = _FACE_PARTS[i]
            if all(j in solved for j, _ in parts):
                combo = sum(w * solved[j] for j, w in parts)
                if isinstance(combo, np.ndarray) and prog.check(combo, g * d):
                    lam = combo
        if lam is None:
            if exhaustive:
                eq, lam = prog.solve(g * d, forces=False)
                if not eq.stable:
                    continue
            else:
                # the min-max programme; when infeasible, its dual ray (or else the dual
                # of the elastic programme) certifies a whole half-space of directions
                eq, lam = prog.solve(g * d, forces=False)
                if not eq.stable:
                    cert = prog.ray_certificate(g * d)
                    if cert is None:
                        cert = prog.certificate(g * d)
                    if cert is not None:
                        certificates.append((cert, 1e-7 * max(1.0, float(np.linalg.norm(cert)) * g)))
                    continue
        assert lam is not None
        solved[i] = lam
        stable.append((d.copy(), prog.max_normal_force(lam)))
    stable.sort(key=lambda item: _index(item[0]))
    kind = "TOTAL" if len(stable) == len(DIRECTIONS) else ("NONE" if not stable else "PARTIAL")
    preferred = None
    if stable:
        down = np.asarray(workcell_down, float)
        best = min(range(len(stable)), key=lambda k: (round(stable[k][1], 9), -float(stable[k][0] @ down)))
        preferred = best
    return StabilityResult(kind, stable, preferred, prog.held, solves=prog.solves)


def _face_parts() -> list[list[tuple[int, float]]]:
    """Per direction of :data:`DIRECTIONS`: the face directions (indices) it combines, with
    their non-negative weights (its components)."""
    faces = {tuple(int(x) for x in np.round(d)): i for i, d in enumerate(DIRECTIONS[:6])}
    return [[(faces[tuple(int(np.sign(d[k])) * int(e) for e in np.eye(3, dtype=int)[k])], abs(float(d[k])))
             for k in range(3) if d[k] != 0] for d in DIRECTIONS]


_FACE_PARTS = _face_parts()


def _index(d: np.ndarray) -> int:
    return int(np.argmax(DIRECTIONS @ d))


def _closest(dirs: np.ndarray, target: Sequence[float]) -> int:
    return int(np.argmax(dirs @ np.asarray(target, float)))
