"""The planning engine: from an assembly model to an evaluated AND/OR graph (in memory).

Steps (section III): contacts (given, or derived from the SSRs) -> liaison graph ->
disassembly from the whole product by connected cuts with memoised nodes -> for
each cut, the local constraints: the local depart space of each possible active
half, a collision-free sweep along a depart direction chosen from it, the
stability of both halves -> costs -> exact best plan, k best plans, plan count.

Active and passive: the passive half stays (it holds the fixed part, if any); the
active half is carried by the robot. When neither half holds a fixed part both
roles are tried and the cheaper feasible one is kept (roles only change the cost
of that one hyperarc, so the choice does not disturb the exact search).

Frames: every vector is in the world frame of the assembled product; the depart
direction is the direction in which the active half leaves (disassembly).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from highlap_mde._fork import can_fork, in_child
from highlap_mde.errors import PlanningError
from highlap_mde.geometry.collision import SweepChecker
from highlap_mde.geometry.contacts import Contact, assembly_contacts, check_contacts
from highlap_mde.geometry.convex import convex_vertices
from highlap_mde.geometry.csg import component_centre
from highlap_mde.model.resource import location
from highlap_mde.planning import costs as cost_model
from highlap_mde.planning.cutsets import Enumeration, enumerate_nodes
from highlap_mde.planning.lds import DepartSpace, depart_space
from highlap_mde.planning.liaison import LiaisonGraph, bits, popcount
from highlap_mde.planning.search import TreePlan, best_plan, count_plans, k_best_plans
from highlap_mde.planning.stability import (
    DIRECTIONS,
    Body,
    ContactArrays,
    StabilityResult,
    classify,
    equilibrium,
)

__all__ = ["PlanOptions", "ArcResult", "NodeResult", "PlanResult", "Rejection", "run_planner", "FULL_MAX_PARTS"]

#: products with more parts than this get the best plan only, unless the full graph is asked
#: for (``PlanOptions.best_only=False``, ``highlap plan --full``): the full AND/OR graph of
#: n interchangeable parts has 2^n subassemblies and n! plans
FULL_MAX_PARTS = 12

_AXES = np.array([[0, 0, 1], [0, 0, -1], [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]], float)


@dataclass
class PlanOptions:
    """What the planner does.

    ``connectivity_only``: no geometry and no stability; every connected cut is a
    hyperarc (for counting). ``weights``: criterion weights overriding the model's.
    ``k_best``: how many best plans to keep. ``stable_only``: reject cuts with a half
    that is stable in no orientation (NONE) instead of costing them. ``check_contacts``:
    compare derived contacts with the meshes (warnings). ``progress``: a callable for
    progress lines (stderr), used for large assemblies. ``best_only``: find the best
    plan top-down with branch-and-bound (:mod:`highlap_mde.planning.topdown`) instead of
    the whole graph; ``None`` (the default) does so above :data:`FULL_MAX_PARTS` parts.
    The graph then holds the best plan's subassemblies and hyperarcs only, and the plans
    are not counted.
    """

    connectivity_only: bool = False
    best_only: bool | None = None
    #: the best-plan search stops after expanding this many subassemblies and keeps the
    #: first plan it then finds, with its proven optimality gap (None: no limit)
    search_limit: int | None = 200_000
    weights: Mapping[str, float] | None = None
    k_best: int = 1
    stable_only: bool = False
    check_contacts: bool = True
    progress: Callable[[str], None] | None = None
    #: the full graph's stability analyses in two processes where a child can be forked
    #: (:meth:`_Context.analyse`); the results are the same without
    parallel: bool = True


@dataclass
class ArcResult:
    """One feasible hyperarc (masks over the component indices)."""

    parent: int
    active: int
    passive: int
    lds: str
    depart: np.ndarray
    terms: dict[str, float]
    cost: float
    relations: list[Any]


@dataclass(frozen=True)
class Rejection:
    """Why one cut, with ``active`` as the moving half, became no hyperarc (masks over the
    component indices). Kept only to explain a model that has no feasible plan
    (:mod:`highlap_mde.planning.diagnosis`).

    ``reason``: ``hierarchy`` (a half splits a subassembly of H), ``fixed`` (both halves
    hold a fixed part), ``point`` (the contacts leave no translation), ``empty`` (the
    halves interpenetrate in the assembled pose), ``unstable`` (a half is stable in no
    orientation, with ``stable_only``), ``collision`` (the sweep along each of
    ``directions``, unit vectors in the world frame, hits the other half)."""

    parent: int
    active: int
    passive: int
    reason: str
    directions: tuple[tuple[float, float, float], ...] = ()


@dataclass
class NodeResult:
    mask: int
    stability: StabilityResult | None
    cost: float


@dataclass
class PlanResult:
    """Everything the planner found, before it becomes an ``andor`` model."""

    components: list[Any]
    graph: LiaisonGraph
    enumeration: Enumeration
    nodes: dict[int, NodeResult]
    arcs: list[ArcResult]
    plans: list[TreePlan]
    plan_count: int | None  # None: not counted (the best-plan search)
    weights: dict[str, float]
    warnings: list[Any] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=dict)
    contacts: list[Contact] = field(default_factory=list)
    #: when there is no plan: located diagnostics naming the cuts nearest the root that fail, and why
    infeasible: list[Any] = field(default_factory=list)
    #: what the run did, for the benchmarks: the mode, subassemblies, cuts, sweeps, programmes
    stats: dict[str, Any] = field(default_factory=dict)

    def names(self, mask: int) -> list[str]:
        return [self.components[i].name for i in bits(mask)]


class _Context:
    """Per-run caches: contacts by component pair, stability by node, LDS by half."""

    def __init__(self, assembly: Any, options: PlanOptions) -> None:
        self.assembly = assembly
        self.options = options
        self.components = list(assembly.components)
        self.index = {id(c): i for i, c in enumerate(self.components)}
        self.contacts: list[Contact] = assembly_contacts(assembly)
        n = len(self.components)
        self.pair_contacts: dict[tuple[int, int], list[Contact]] = {}
        self.pair_relations: dict[tuple[int, int], list[Any]] = {}
        for c in self.contacts:
            i, j = self.index[id(c.p)], self.index[id(c.q)]
            self.pair_contacts.setdefault((min(i, j), max(i, j)), []).append(c)
        for r in assembly.relations:
            if r.p is None or r.q is None:
                continue
            i, j = self.index[id(r.p)], self.index[id(r.q)]
            self.pair_relations.setdefault((min(i, j), max(i, j)), []).append(r)
        self.graph = LiaisonGraph(n, list(self.pair_contacts), [c.name for c in self.components])
        self.fixed = 0
        for i, c in enumerate(self.components):
            if c.fixed:
                self.fixed |= 1 << i
        gvec = list(assembly.gravity) if len(assembly.gravity) == 3 else [0.0, 0.0, -9.81]
        g = np.asarray(gvec, float)
        self.g = float(np.linalg.norm(g)) or 9.81
        self.down = g / np.linalg.norm(g) if np.linalg.norm(g) > 0 else np.array([0.0, 0.0, -1.0])
        self.weights = cost_model.weights_of(assembly, options.weights)
        self._stability: dict[int, StabilityResult] = {}
        self._eq: dict[tuple[int, tuple[float, ...]], bool] = {}
        self._lds: dict[tuple[int, int], DepartSpace] = {}
        self._lds_by_normals: dict[bytes, DepartSpace] = {}
        self._lds_by_crossing: dict[tuple[tuple[int, int], ...], bytes] = {}
        self._candidates_of: dict[tuple[int, bool], list[np.ndarray]] = {}
        self._pair_points: dict[tuple[int, int], tuple[np.ndarray, ...]] = {}
        self._bodies: list[Body] | None = None
        self.checker: Any = None
        #: the rejected cuts of each node (by parent mask), for the error of an infeasible model
        self.rejections: dict[int, list[Rejection]] = {}
        #: what was computed: stability analyses and their linear programmes (and how often an
        #: analysis was asked for again: cache hits), sweep tests, local depart spaces
        #: (computed, and found by the normals of another cut: cache hits)
        self.counters: dict[str, int] = {"stability_analyses": 0, "lp_solves": 0, "stability_reused": 0,
                                         "equilibria": 0, "sweep_tests": 0, "lds_computed": 0, "lds_shared": 0}
        self.timings: dict[str, float] = {"contacts": 0.0, "geometry": 0.0, "lds": 0.0, "sweeps": 0.0,
                                          "stability": 0.0, "enumeration": 0.0, "search": 0.0}
        #: the subassemblies of H (masks) and their names, in the same order
        self.hierarchy_names: list[str] = []
        self.hierarchy = self._hierarchy_groups()

    # ------------------------------------------------------------------ hierarchy
    def _hierarchy_groups(self) -> list[int]:
        groups: list[int] = []
        root = self.assembly.hierarchy

        def walk(sub: Any) -> int:
            mask = 0
            for c in sub.components:
                if id(c) in self.index:
                    mask |= 1 << self.index[id(c)]
            for child in sub.children:
                mask |= walk(child)
            if mask:
                groups.append(mask)
                self.hierarchy_names.append(str(sub.name or ""))
            return mask

        if root is not None:
            walk(root)
        return groups

    def allowed(self, mask: int) -> bool:
        """The global constraint: every hierarchy group is inside, outside or around the node."""
        return all(self.allowed_by(mask, g) for g in self.hierarchy)

    @staticmethod
    def allowed_by(mask: int, group: int) -> bool:
        """Whether the node ``mask`` is inside, outside or around the hierarchy group ``group``."""
        inter = mask & group
        return not (inter and inter != group and mask & ~group)

    # ------------------------------------------------------------------ geometry
    def geometry(self) -> None:
        t0 = time.perf_counter()
        self.checker = SweepChecker([convex_vertices(c) for c in self.components])
        bodies = []
        for c in self.components:
            com = component_centre(c)  # the solid's centre of mass, as its mesh gives it
            bodies.append(Body(c.name, float(c.mass), (float(com[0]), float(com[1]), float(com[2]))))
        self._bodies = bodies
        self.timings["geometry"] += time.perf_counter() - t0

    # ------------------------------------------------------------------ normals
    def normals(self, passive: int, active: int) -> np.ndarray:
        """Contact normals between the halves, from the passive half into the active one."""
        out = []
        for i in bits(passive):
            for j in bits(self.graph.adjacency[i] & active):
                for c in self.pair_contacts[(min(i, j), max(i, j))]:
                    p = self.index[id(c.p)]
                    out.append(c.normal if p == i else -c.normal)
        return np.array(out).reshape(-1, 3)

    def lds(self, passive: int, active: int) -> DepartSpace:
        key = (passive, active)
        ds = self._lds.get(key)
        if ds is None:
            t0 = time.perf_counter()
            # the normals are those of the component pairs across the cut, in this order:
            # the same crossing pairs give the same normals, whatever the rest of the halves
            adjacency = self.graph.adjacency
            crossing = tuple((i, adjacency[i] & active) for i in bits(passive) if adjacency[i] & active)
            shape_key = self._lds_by_crossing.get(crossing)
            if shape_key is None:
                N = self.normals(passive, active)
                shape_key = np.unique(np.round(N, 9), axis=0).tobytes() if len(N) else b""
                self._lds_by_crossing[crossing] = shape_key
            ds = self._lds_by_normals.get(shape_key)
            if ds is None:
                ds = self._lds_by_normals[shape_key] = depart_space(N)
                self.counters["lds_computed"] += 1
            else:
                self.counters["lds_shared"] += 1
            self._lds[key] = ds
            self.timings["lds"] += time.perf_counter() - t0
        return ds

    def relations_between(self, a: int, b: int) -> list[Any]:
        out = []
        for i in bits(a):
            for j in bits(self.graph.adjacency[i] & b):
                out.extend(self.pair_relations.get((min(i, j), max(i, j)), []))
        out.sort(key=lambda r: list(self.assembly.relations).index(r))
        return out

    # ------------------------------------------------------------------ stability
    def _pair_arrays(self, i: int, j: int) -> tuple[np.ndarray, ...]:
        """The contact points of one component pair (i < j) as arrays, built once:
        p-is-i flags, points, normals (p toward q), friction, attached."""
        key = (i, j)
        arr = self._pair_points.get(key)
        if arr is None:
            pis, pts, nrm, mus, att = [], [], [], [], []
            for c in self.pair_contacts[key]:
                p = self.index[id(c.p)]
                mu = 0.0 if c.frictionless else min(float(c.p.friction), float(c.q.friction))
                for v in _decimate(c.region):
                    pis.append(p == i)
                    pts.append(v)
                    nrm.append(c.normal)
                    mus.append(mu)
                    att.append(c.attachment != "no_attach")
            arr = self._pair_points[key] = (np.array(pis, bool), np.array(pts, float).reshape(-1, 3),
                                            np.array(nrm, float).reshape(-1, 3), np.array(mus, float),
                                            np.array(att, bool))
        return arr

    def _system(self, mask: int) -> tuple[list[Body], ContactArrays, int]:
        assert self._bodies is not None
        idx = list(bits(mask))
        local = {i: k for k, i in enumerate(idx)}
        bodies = [self._bodies[i] for i in idx]
        P, Q, X, N, M, T = [], [], [], [], [], []
        for i in idx:
            for j in bits(self.graph.adjacency[i] & mask):
                if j < i:
                    continue
                pis, pts, nrm, mus, att = self._pair_arrays(i, j)
                P.append(np.where(pis, local[i], local[j]))
                Q.append(np.where(pis, local[j], local[i]))
                X.append(pts)
                N.append(nrm)
                M.append(mus)
                T.append(att)
        arrays = ContactArrays(np.concatenate(P).astype(int) if P else np.zeros(0, int),
                               np.concatenate(Q).astype(int) if Q else np.zeros(0, int),
                               np.vstack(X) if X else np.zeros((0, 3)), np.vstack(N) if N else np.zeros((0, 3)),
                               np.concatenate(M) if M else np.zeros(0), np.concatenate(T) if T else np.zeros(0, bool))
        fixed = [local[i] for i in idx if self.fixed >> i & 1]
        held = fixed[0] if fixed else max(range(len(bodies)), key=lambda k: (bodies[k].mass, -k))
        return bodies, arrays, held

    def stability(self, mask: int) -> StabilityResult:
        res = self._stability.get(mask)
        if res is None:
            t0 = time.perf_counter()
            res = self._keep(mask, self._analysis(mask))
            self.timings["stability"] += time.perf_counter() - t0
        else:
            self.counters["stability_reused"] += 1
        return res

    def _analysis(self, mask: int) -> StabilityResult:
        bodies, points, held = self._system(mask)
        return classify(bodies, points, self.g, held, tuple(self.down))

    def _keep(self, mask: int, res: StabilityResult) -> StabilityResult:
        self._stability[mask] = res
        self.counters["stability_analyses"] += 1
        self.counters["lp_solves"] += res.solves
        return res

    def analyse(self, masks: Sequence[int]) -> None:
        """The stability of each subassembly in ``masks`` not analysed yet: every other one
        in a forked child process while this one does the rest, where a child can be forked
        (:func:`highlap_mde._fork.in_child`; the child runs HiGHS only), else all here. The
        results are the same either way: an analysis depends on its subassembly alone (one
        programme per subassembly, solved from its own first basis)."""
        t0 = time.perf_counter()
        todo = [m for m in dict.fromkeys(masks) if m not in self._stability]
        forked = self.options.parallel and len(todo) > 1 and can_fork(("highs",))
        theirs = todo[1::2] if forked else []
        pending = in_child(lambda: [self._analysis(m) for m in theirs], uses=("highs",)) if theirs else None
        for m in todo[0::2] if theirs else todo:
            self._keep(m, self._analysis(m))
        if pending is not None:
            for m, res in zip(theirs, pending(), strict=True):
                self._keep(m, res)
            self.counters["stability_in_child"] = self.counters.get("stability_in_child", 0) + len(theirs)
        self.timings["stability"] += time.perf_counter() - t0

    def stable_in(self, mask: int, down: np.ndarray) -> bool:
        """Whether the subassembly is stable with gravity along the unit vector ``down``."""
        if popcount(mask) == 1:
            return True
        key = (mask, tuple(np.round(down, 9).tolist()))
        ok = self._eq.get(key)
        if ok is None:
            res = self.stability(mask)
            for d, _ in res.stable:
                if float(d @ down) > 1 - 1e-9:
                    ok = True
                    break
            else:
                if any(float(d @ down) > 1 - 1e-9 for d in DIRECTIONS):
                    ok = False  # a searched direction that was not stable
                else:
                    t0 = time.perf_counter()
                    bodies, points, held = self._system(mask)
                    ok = equilibrium(bodies, points, tuple(self.g * down), held).stable
                    self.counters["equilibria"] += 1
                    self.timings["stability"] += time.perf_counter() - t0
            self._eq[key] = ok
        return ok

    def node_cost(self, mask: int) -> float:
        if popcount(mask) == 1 or self.options.connectivity_only:
            return 0.0
        if self.fixed & mask:
            # held in the fixture, the subassembly only ever sees the workcell's gravity
            return self.weights["stability"] * (0.0 if self.stable_in(mask, self.down) else 1.0)
        return self.weights["stability"] * (1.0 - self.stability(mask).fraction)

    # ------------------------------------------------------------------ one cut
    def reject(self, parent: int, active: int, passive: int, reason: str,
               directions: list[np.ndarray] | tuple[()] = ()) -> None:
        """Record why a cut is no hyperarc (see :class:`Rejection`)."""
        dirs = tuple((float(d[0]), float(d[1]), float(d[2])) for d in directions)
        self.rejections.setdefault(parent, []).append(Rejection(parent, active, passive, reason, dirs))

    def _roles(self, parent: int, a: int, b: int) -> list[tuple[int, int]]:
        """The (active, passive) roles a cut may take (none: the cut is rejected, and why)."""
        if self.hierarchy and not (self.allowed(a) and self.allowed(b)):
            self.reject(parent, a, b, "hierarchy")
            return []
        if self.fixed & a:
            if self.fixed & b:
                self.reject(parent, a, b, "fixed")
                return []  # both halves hold fixed parts: neither can move
            return [(b, a)]
        if self.fixed & b:
            return [(a, b)]
        return [(a, b), (b, a)]

    def evaluate(self, parent: int, a: int, b: int) -> ArcResult | None:
        return _cheapest([arc for active, passive in self._roles(parent, a, b)
                          if (arc := self.evaluate_role(parent, active, passive)) is not None])

    def evaluate_geometry(self, parent: int, a: int, b: int) -> list[ArcResult] | None:
        """:meth:`evaluate` without the costs: the feasible roles of the cut (their terms and
        cost not computed yet: see :meth:`choose`), or None. Needs no stability analysis
        (unless ``stable_only``, which :meth:`evaluate` is for)."""
        found = [arc for active, passive in self._roles(parent, a, b)
                 if (arc := self.evaluate_role(parent, active, passive, costed=False)) is not None]
        return found or None

    def choose(self, feasible: list[ArcResult]) -> ArcResult:
        """The cheapest of the feasible roles of :meth:`evaluate_geometry`, costed (the choice
        of :meth:`evaluate`: the first role unless the second is cheaper by more than 1e-12)."""
        for arc in feasible:
            arc.terms = self.terms(arc.parent, arc.active, arc.passive, arc.depart)
            arc.cost = cost_model.weighted(arc.terms, self.weights)
        best = _cheapest(feasible)
        assert best is not None
        return best

    def depart_kind(self, passive: int, active: int) -> str:
        """The kind of local depart space of the active half: ``empty`` when the halves
        interpenetrate in the assembled pose (the contacts contradict the geometry)."""
        assert self.checker is not None
        if self.checker.interpenetrates(list(bits(active)), list(bits(passive))):
            return "empty"
        return self.lds(passive, active).kind

    def evaluate_role(self, parent: int, active: int, passive: int, costed: bool = True) -> ArcResult | None:
        """The hyperarc of the cut with ``active`` moving, or None (the reason recorded);
        without ``costed`` its terms are empty and its cost nan (see :meth:`choose`)."""
        ds = self.lds(passive, active)
        rel = self.relations_between(active, passive)
        if self.options.connectivity_only:
            central = ds.central if np.linalg.norm(ds.central) > 0 else np.zeros(3)
            return ArcResult(parent, active, passive, ds.kind, central, {k: 0.0 for k in cost_model.CRITERIA}, 0.0,
                             rel)
        if ds.kind == "point":
            self.reject(parent, active, passive, "point")
            return None
        assert self.checker is not None
        t0 = time.perf_counter()
        moving, other = list(bits(active)), list(bits(passive))
        if self.checker.interpenetrates(moving, other):
            self.timings["sweeps"] += time.perf_counter() - t0
            self.reject(parent, active, passive, "empty")
            return None  # the local depart space is empty: the halves overlap in place
        if self.options.stable_only and (self.stability(active).kind == "NONE"
                                         or self.stability(passive).kind == "NONE"):
            self.reject(parent, active, passive, "unstable")
            return None
        candidates = self._candidates(ds, passive)
        depart: np.ndarray | None = None
        for d in candidates:
            self.counters["sweep_tests"] += 1
            if self.checker.sweep_free(moving, other, d):
                depart = d
                break
        self.timings["sweeps"] += time.perf_counter() - t0
        if depart is None:
            self.reject(parent, active, passive, "collision", candidates)
            return None
        if not costed:
            return ArcResult(parent, active, passive, ds.kind, depart, {}, math.nan, rel)
        terms = self.terms(parent, active, passive, depart)
        return ArcResult(parent, active, passive, ds.kind, depart, terms,
                         cost_model.weighted(terms, self.weights), rel)

    def _operation_down(self, passive: int, depart: np.ndarray) -> np.ndarray:
        """The gravity direction of the operation (see :mod:`costs`)."""
        if self.fixed & passive:
            return self.down
        ideal = -depart
        if self.stable_in(passive, ideal):
            return ideal
        stable = self.stability(passive).stable
        if not stable:
            return ideal
        return max((d for d, _ in stable), key=lambda d: float(d @ ideal))

    def preferred_down(self, mask: int) -> np.ndarray:
        if self.fixed & mask:
            return self.down
        res = self.stability(mask)
        if res.preferred is None:
            return self.down
        return res.stable[res.preferred][0]

    def _candidates(self, ds: DepartSpace, passive: int) -> list[np.ndarray]:
        """Depart directions to try, in order: the cone's central direction (and its
        opposite when the cone holds a line), then the workcell axes and the contact
        normals that lie in the cone; with a fixtured passive half, most upward first.
        The list is shared by every cut with the same depart space: not to be changed."""
        fixtured = bool(self.fixed & passive)
        key = (id(ds), fixtured)
        known = self._candidates_of.get(key)
        if known is not None:
            return known
        cands = []
        central = ds.central
        if np.linalg.norm(central) > 0:
            cands.append(central[None, :])
            if ds.lineality > 0:
                cands.append(-central[None, :])
        more = np.vstack([_AXES, ds.normals]) if len(ds.normals) else _AXES
        if len(ds.normals):
            more = more[np.all(more @ ds.normals.T >= -1e-9, axis=1)]
        cands.append(more)
        V = np.vstack(cands)
        V = V / np.linalg.norm(V, axis=1, keepdims=True)
        keep = np.ones(len(V), bool)
        dots = V @ V.T
        for i in range(1, len(V)):
            if np.any(dots[i, :i][keep[:i]] > 1 - 1e-9):
                keep[i] = False
        unique = [v for v in V[keep]]
        if fixtured:
            up = -self.down
            unique.sort(key=lambda v: -float(v @ up))  # stable sort: the central one first among equals
        self._candidates_of[key] = unique
        return unique

    def terms(self, parent: int, active: int, passive: int, depart: np.ndarray) -> dict[str, float]:
        down = self._operation_down(passive, depart)
        n_parent = popcount(parent)
        n_all = len(self.components)
        stab = 0.5 * (not self.stable_in(passive, down)) + 0.5 * (not self.stable_in(parent, down))
        sep = (popcount(active) - 1) / (n_parent - 1) if n_parent > 1 else 0.0
        sizes = sorted((popcount(active), popcount(passive)))
        sequential = sizes[0] == 1 and sizes[1] > 1
        par = (1.0 / (n_all - 1)) if (sequential and n_all > 1) else 0.0
        cos_dir = float(np.clip(-depart @ down, -1, 1))
        directionality = (1 - cos_dir) / 2
        if self.fixed & passive:
            reo = 0.0
        else:
            reo = (1 - float(np.clip(down @ self.preferred_down(passive), -1, 1))) / 2
        return {"stability": stab, "separability": sep, "parallelism": par,
                "directionality": round(directionality, 12), "reorientations": round(reo, 12)}


#: the most vertices of one contact region that the stability programme uses
MAX_REGION_VERTICES = 8


def _cheapest(arcs: list[ArcResult]) -> ArcResult | None:
    """The cheapest of a cut's roles in their order: a later one only if it is cheaper by
    more than 1e-12 (None for none)."""
    best: ArcResult | None = None
    for arc in arcs:
        if best is None or arc.cost < best.cost - 1e-12:
            best = arc
    return best


def _decimate(region: np.ndarray) -> np.ndarray:
    """At most :data:`MAX_REGION_VERTICES` vertices of a (convex, ordered) region, evenly
    spaced along it: an inscribed polygon, so the support it gives is never larger."""
    if len(region) <= MAX_REGION_VERTICES:
        return region
    idx = np.round(np.linspace(0, len(region), MAX_REGION_VERTICES, endpoint=False)).astype(int)
    return region[idx]


def _model_order(arc: ArcResult) -> int:
    """Tie-break between plans of equal cost: disassemble the component listed last in
    the model first, so equal-cost operations run in the order of the model."""
    return arc.active.bit_length()


def run_planner(assembly: Any, options: PlanOptions | None = None) -> PlanResult:
    """Plan ``assembly`` (a loaded ``assembly.Assembly``); see the module docstring."""
    options = options or PlanOptions()
    t_start = time.perf_counter()
    t0 = time.perf_counter()
    ctx = _Context(assembly, options)
    warnings = []
    if options.check_contacts and not options.connectivity_only:
        warnings = check_contacts(ctx.contacts)
    ctx.timings["contacts"] = time.perf_counter() - t0
    if not ctx.graph.connected(ctx.graph.full):
        groups = [ctx.graph.label(g) for g in ctx.graph.components(ctx.graph.full)]
        file, line, path = location(assembly)
        raise PlanningError(
            f"the physical contacts leave the components in {len(groups)} unconnected groups: "
            + "; ".join(f"{{{g}}}" for g in groups)
            + ": the planner joins connected halves only; add relations with SSRs (or contacts) that join them",
            file, line, path)
    if not options.connectivity_only:
        ctx.geometry()
    best_only = options.best_only
    if best_only is None:
        best_only = len(ctx.components) > FULL_MAX_PARTS and not options.connectivity_only
    if best_only:
        if options.connectivity_only:
            raise PlanningError("the best plan alone is not searched with connectivity only (every plan costs 0); "
                                "count with the full graph instead")
        if options.k_best > 1:
            raise PlanningError(f"the {options.k_best} best plans need the full AND/OR graph; ask for it "
                                f"(--full) or for the best plan only")
        return _best_only(ctx, warnings, t_start)
    progress = options.progress
    t0 = time.perf_counter()
    # the hierarchy is checked in ctx.evaluate, so that a cut it forbids is recorded as such.
    # Unless a cut's feasibility needs stability (stable_only), the graph is found first with
    # the geometry alone, then every node's stability is analysed (in two processes where
    # possible) and the cuts are costed: the same graph, costs and choices as costing each
    # cut as it is found
    staged = not options.connectivity_only and not options.stable_only
    enum = enumerate_nodes(ctx.graph, accept=ctx.evaluate_geometry if staged else ctx.evaluate,
                           progress=progress)
    if staged:
        ctx.analyse(enum.nodes)
        for cs in enum.cuts.values():
            for c in cs:
                c.payload = ctx.choose(c.payload)
    nodes = {m: NodeResult(m, None if options.connectivity_only else ctx.stability(m),
                           ctx.node_cost(m)) for m in enum.nodes}
    ctx.timings["enumeration"] = time.perf_counter() - t0 - ctx.timings["lds"] - ctx.timings["sweeps"] \
        - ctx.timings["stability"]
    t0 = time.perf_counter()
    arcs: list[ArcResult] = [c.payload for cs in enum.cuts.values() for c in cs]
    node_cost = {m: n.cost for m, n in nodes.items()}
    one = best_plan(node_cost, arcs, enum.root, tie_key=_model_order)
    plans = [one] if one is not None else []
    if options.k_best > 1 and one is not None:
        # the k best; rank 1 is the tie-broken best (an equal-cost tree), once
        chosen = {id(a) for a in one.arcs}
        others = [p for p in k_best_plans(node_cost, arcs, enum.root, options.k_best)
                  if {id(a) for a in p.arcs} != chosen]
        plans += others[: options.k_best - 1]
    count = count_plans(arcs, enum.root)
    ctx.timings["search"] = time.perf_counter() - t0
    ctx.timings["total"] = time.perf_counter() - t_start
    infeasible: list[Any] = []
    if not plans:
        from highlap_mde.planning.diagnosis import explain_infeasible

        infeasible = explain_infeasible(ctx, enum.root, nodes, arcs)
    stats = {"mode": "full", "subassemblies": len(enum.nodes), "cuts_examined": enum.examined,
             "hyperarcs": len(arcs), **ctx.counters}
    return PlanResult(ctx.components, ctx.graph, enum, nodes, arcs, plans, count, ctx.weights, warnings,
                      ctx.timings, ctx.contacts, infeasible, stats)


def _best_only(ctx: _Context, warnings: list[Any], t_start: float) -> PlanResult:
    """The best plan by the top-down search; the graph of its subassemblies and hyperarcs."""
    from highlap_mde.planning.cutsets import Cut
    from highlap_mde.planning.search import execution_order
    from highlap_mde.planning.topdown import TopDown

    if any(w < 0 for w in ctx.weights.values()):
        raise PlanningError("the best-plan search needs non-negative cost weights; plan the full graph instead")
    t0 = time.perf_counter()
    search = TopDown(ctx, _model_order, progress=ctx.options.progress, limit=ctx.options.search_limit)
    found = search.plan()
    root = ctx.graph.full
    enum = Enumeration(root=root, nodes=[root])
    plans: list[TreePlan] = []
    arcs: list[ArcResult] = []
    if found is not None:
        cost, chosen = found
        by_parent = {a.parent: a for a in chosen}
        queue = [root]
        head = 0
        while head < len(queue):  # the plan's nodes from the root, each cut's halves in cut order
            m = queue[head]
            head += 1
            arc = by_parent.get(m)
            if arc is None:
                enum.cuts[m] = []
                continue
            first, second = sorted((arc.active, arc.passive), key=lambda x: x & -x)
            enum.cuts[m] = [Cut(m, first, second, arc)]
            queue += [first, second]
        enum.nodes = queue
        arcs = [c.payload for m in queue for c in enum.cuts[m]]
        plans = [TreePlan(cost, execution_order(by_parent, root))]
    enum.examined = search.stats.cuts_listed
    nodes = {m: NodeResult(m, ctx.stability(m), ctx.node_cost(m)) for m in enum.nodes}
    ctx.timings["search"] = time.perf_counter() - t0 - ctx.timings["lds"] - ctx.timings["sweeps"] \
        - ctx.timings["stability"]
    ctx.timings["total"] = time.perf_counter() - t_start
    st = search.stats
    gap = None
    if plans:
        gap = 0.0 if st.exact else max(0.0, plans[0].cost - (st.lower_bound or 0.0))
    stats = {"mode": "best-only", "subassemblies": st.expanded, "cuts_examined": st.cuts_listed,
             "cuts_evaluated": st.cuts_evaluated, "cuts_pruned": st.cuts_pruned, "exact": st.exact,
             "lower_bound": st.lower_bound, "optimality_gap": gap, "plans_counted": False, **ctx.counters}
    infeasible: list[Any] = []
    if not plans:
        from highlap_mde.planning.diagnosis import explain_infeasible

        reached = {m: NodeResult(m, None, 0.0) for m in search.reached()}
        infeasible = explain_infeasible(ctx, root, reached, search.feasible_arcs())
    return PlanResult(ctx.components, ctx.graph, enum, nodes, arcs, plans, None, ctx.weights, warnings,
                      ctx.timings, ctx.contacts, infeasible, stats)
