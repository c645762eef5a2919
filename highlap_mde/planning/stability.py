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
``scipy.optimize.linprog``. The stable set of gravity vectors is a convex cone (the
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
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linprog

__all__ = ["Body", "ContactPoint", "Equilibrium", "StabilityResult", "DIRECTIONS", "equilibrium", "classify"]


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
class Equilibrium:
    """The outcome for one gravity direction: stable or not, the largest normal
    contact force found (N) and the force on q at each contact point (N, world)."""

    stable: bool
    max_force: float = math.inf
    forces: np.ndarray | None = None


@dataclass
class StabilityResult:
    """TOTAL / PARTIAL / NONE, the stable directions with their largest contact force,
    and the preferred one (index into ``stable``)."""

    kind: str
    stable: list[tuple[np.ndarray, float]] = field(default_factory=list)
    preferred: int | None = None
    held: int | None = None

    @property
    def fraction(self) -> float:
        """The share of the searched directions that are stable."""
        return len(self.stable) / len(DIRECTIONS)


def _tangents(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = np.cross(n, a)
    t1 /= np.linalg.norm(t1)
    return t1, np.cross(n, t1)


class _Programme:
    """The constraint matrix of one subassembly, built once for all gravity directions."""

    def __init__(self, bodies: Sequence[Body], contacts: Sequence[ContactPoint], held: int) -> None:
        self.bodies = bodies
        self.held = held
        free = [i for i in range(len(bodies)) if i != held]
        self.row = {b: k for k, b in enumerate(free)}
        self.free = free
        columns: list[tuple[int, np.ndarray, np.ndarray, int, bool]] = []  # (contact, point, dir, kind)
        for ci, c in enumerate(contacts):
            n = np.asarray(c.normal, float)
            n = n / np.linalg.norm(n)
            x = np.asarray(c.point, float)
            if c.mu > 0:
                t1, t2 = _tangents(n)
                for t in (t1, -t1, t2, -t2):
                    columns.append((ci, x, n + c.mu * t, 0, True))
            else:
                columns.append((ci, x, n, 0, True))
            if c.attached:
                for axis in np.eye(3):
                    columns.append((ci, x, axis, 1, False))
        self.columns = columns
        nvar = len(columns)
        A = np.zeros((6 * len(free), nvar))
        for j, (ci, x, d, _, _) in enumerate(columns):
            c = contacts[ci]
            for body, sign in ((c.q, 1.0), (c.p, -1.0)):
                k = self.row.get(body)
                if k is None:
                    continue
                com = np.asarray(bodies[body].com, float)
                A[6 * k:6 * k + 3, j] += sign * d
                A[6 * k + 3:6 * k + 6, j] += sign * np.cross(x - com, d)
        self.A = A
        self.pushing = np.array([kind for (_, _, _, kind, _) in columns], int) == 0
        self.contact_of = np.array([ci for (ci, _, _, _, _) in columns], int)
        self.ncontacts = len(contacts)
        self.masses = np.array([bodies[b].mass for b in free])

    def rhs(self, g: np.ndarray) -> np.ndarray:
        b = np.zeros(6 * len(self.free))
        for k, m in enumerate(self.masses):
            b[6 * k:6 * k + 3] = -m * g
        return b

    def normal_forces(self, lam: np.ndarray) -> np.ndarray:
        """The normal force at each contact point (sum of its pushing edges)."""
        out = np.zeros(self.ncontacts)
        np.add.at(out, self.contact_of[self.pushing], lam[self.pushing])
        return out

    def solve(self, g: np.ndarray) -> tuple[Equilibrium, np.ndarray | None]:
        if not self.free:
            return Equilibrium(True, 0.0, np.zeros((0, 3))), np.zeros(0)
        nvar = len(self.columns)
        if nvar == 0:
            ok = bool(np.allclose(g, 0))
            return Equilibrium(ok, 0.0 if ok else math.inf), None
        # variables: lambda (pushing >= 0, attachment free), then t
        c = np.zeros(nvar + 1)
        c[-1] = 1.0
        A_eq = np.hstack([self.A, np.zeros((self.A.shape[0], 1))])
        # per contact point: sum of its pushing lambdas <= t
        rows = []
        for ci in range(self.ncontacts):
            sel = self.pushing & (self.contact_of == ci)
            if sel.any():
                r = np.zeros(nvar + 1)
                r[:nvar][sel] = 1.0
                r[-1] = -1.0
                rows.append(r)
        A_ub = np.array(rows) if rows else None
        b_ub = np.zeros(len(rows)) if rows else None
        bounds = [(0, None) if p else (None, None) for p in self.pushing] + [(0, None)]
        res = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=self.rhs(g), bounds=bounds, method="highs")
        if res.status != 0:
            return Equilibrium(False), None
        lam = res.x[:nvar]
        return Equilibrium(True, float(np.max(self.normal_forces(lam), initial=0.0)), self.forces(lam)), lam

    def forces(self, lam: np.ndarray) -> np.ndarray:
        out = np.zeros((self.ncontacts, 3))
        for j, (ci, _, d, _, _) in enumerate(self.columns):
            out[ci] += lam[j] * d
        return out

    def check(self, lam: np.ndarray, g: np.ndarray) -> bool:
        return bool(np.allclose(self.A @ lam, self.rhs(g), atol=1e-7 * max(1.0, float(np.abs(self.rhs(g)).max()))))


def default_held(bodies: Sequence[Body], fixed: Sequence[int] = ()) -> int:
    """The held body: the first fixtured one, else the heaviest (first among equals)."""
    if fixed:
        return fixed[0]
    return max(range(len(bodies)), key=lambda i: (bodies[i].mass, -i))


def equilibrium(bodies: Sequence[Body], contacts: Sequence[ContactPoint], gravity: Sequence[float],
                held: int | None = None) -> Equilibrium:
    """Whether the bodies are stable under ``gravity`` (m/s^2, world) with ``held`` fixed."""
    held = default_held(bodies) if held is None else held
    eq, _ = _Programme(bodies, contacts, held).solve(np.asarray(gravity, float))
    return eq


def classify(bodies: Sequence[Body], contacts: Sequence[ContactPoint], g: float = 9.81,
             held: int | None = None, workcell_down: Sequence[float] = (0.0, 0.0, -1.0)) -> StabilityResult:
    """TOTAL / PARTIAL / NONE over :data:`DIRECTIONS` (gravity magnitude ``g``)."""
    if len(bodies) <= 1:
        return StabilityResult("TOTAL", [(d.copy(), 0.0) for d in DIRECTIONS],
                               preferred=_closest(DIRECTIONS, workcell_down), held=0)
    held = default_held(bodies) if held is None else held
    prog = _Programme(bodies, contacts, held)
    solved: dict[int, np.ndarray] = {}
    stable: list[tuple[np.ndarray, float]] = []
    faces = {tuple(np.round(d * 1).astype(int)): i for i, d in enumerate(DIRECTIONS[:6])}
    for i, d in enumerate(DIRECTIONS):
        lam = None
        if i >= 6:
            # a non-negative combination of stable face directions is stable
            parts = [(faces[tuple(int(s) * e for e in row)], abs(d[k]))
                     for k, row in enumerate(np.eye(3, dtype=int)) for s in [np.sign(d[k])] if s != 0]
            if all(j in solved for j, _ in parts):
                lam = sum(w * solved[j] for j, w in parts)
                if not prog.check(lam, g * d):
                    lam = None
        if lam is None:
            eq, lam = prog.solve(g * d)
            if not eq.stable:
                continue
        assert lam is not None
        solved[i] = lam
        stable.append((d.copy(), float(np.max(prog.normal_forces(lam), initial=0.0))))
    kind = "TOTAL" if len(stable) == len(DIRECTIONS) else ("NONE" if not stable else "PARTIAL")
    preferred = None
    if stable:
        down = np.asarray(workcell_down, float)
        best = min(range(len(stable)), key=lambda k: (round(stable[k][1], 9), -float(stable[k][0] @ down)))
        preferred = best
    return StabilityResult(kind, stable, preferred, held)


def _closest(dirs: np.ndarray, target: Sequence[float]) -> int:
    return int(np.argmax(dirs @ np.asarray(target, float)))
