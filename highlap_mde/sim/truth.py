"""Measurements that show the workcell's physics can be trusted (``bench/sim_truth.py``
prints them; ``tests/test_sim_physics.py`` asserts on them).

Each function drives a :class:`~highlap_mde.sim.workcell.Workcell` through the
``Robot`` interface only (the way a generated controller does) and measures with
pybullet's own data: contact points, body poses. Units: metres, newtons, seconds;
results in mm or N as their names say.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from highlap_mde.runtime.conditions import Ef, param
from highlap_mde.runtime.executor import execute_primitive
from highlap_mde.runtime.geometry import TaskGeometry
from highlap_mde.runtime.pose import Frame
from highlap_mde.runtime.program import Move, Primitive, TaskSpec
from highlap_mde.sim.workcell import Workcell, frame_matrix

__all__ = ["run_until", "pick", "grasp_slip", "close_on_nothing", "press_and_slide", "guarded_stop",
           "clearance_trial", "rest_drift", "free_motion_force", "contact_force_on_tool"]


def run_until(cell: Workcell, seconds: float, done: Any = None) -> float:
    """Step ``cell`` for at most ``seconds`` (or until ``done()``); the time stepped (s)."""
    t0 = cell.time
    while cell.time - t0 < seconds - 1e-9:
        cell.step()
        if done is not None and done():
            break
    return cell.time - t0


def _go(cell: Workcell, target: Frame, speed: float = 0.1, timeout: float = 10.0) -> None:
    cell.move(target, speed)
    run_until(cell, timeout, lambda: cell.tcp_frame().distance(target) < 2e-4 or bool(cell.fault))
    if cell.fault:
        raise RuntimeError(cell.fault)


def pick(cell: Workcell, task: TaskSpec) -> None:
    """Grasp the task's part where it is supplied and lift it to ``depart_grasp``."""
    cell.begin_task(task)
    f = task.frames
    _go(cell, f["init"], 0.25)
    _go(cell, f["approach_grasp"])
    _go(cell, f["grasp"], 0.05)
    cell.operate_tool(True)
    run_until(cell, 2.0, lambda: cell.gripper_closed)
    _go(cell, f["depart_grasp"], 0.05)


def _relative(cell: Workcell, name: str) -> np.ndarray:
    return np.linalg.inv(frame_matrix(cell.tcp_frame())) @ cell.part_pose(name)


def grasp_slip(cell: Workcell, task: TaskSpec, lift: float = 0.1, hold: float = 2.0) -> dict[str, Any]:
    """Pick the task's part, lift it ``lift`` m and hold it ``hold`` s: how far (mm) the
    part moved relative to the TCP from the instant the jaws closed."""
    cell.begin_task(task)
    f = task.frames
    name = task.active[0]
    _go(cell, f["init"], 0.25)
    _go(cell, f["approach_grasp"])
    _go(cell, f["grasp"], 0.05)
    cell.operate_tool(True)
    run_until(cell, 2.0, lambda: cell.gripper_closed)
    held = cell.held is not None and cell.held.name == name
    at_grasp = _relative(cell, name)
    _go(cell, f["grasp"].translated((0.0, 0.0, lift)), 0.05)
    run_until(cell, hold)
    slip = float(np.linalg.norm(_relative(cell, name)[:3, 3] - at_grasp[:3, 3]))
    lifted = float(cell.part_pose(name)[2, 3] - cell.states[name].start[2, 3])
    return {"part": name, "held": held, "slip_mm": slip * 1000.0, "lifted_mm": lifted * 1000.0,
            "between_jaws": cell.read().part_between_jaws}


def close_on_nothing(cell: Workcell) -> dict[str, Any]:
    """Close the jaws in free space: the light barrier must stay clear."""
    cell.operate_tool(True)
    run_until(cell, 3.0, lambda: cell.gripper_closed)
    r = cell.read()
    return {"gripper_closed": r.gripper_closed, "part_between_jaws": r.part_between_jaws, "held": cell.held is not None}


def contact_force_on_tool(cell: Workcell) -> np.ndarray:
    """The summed contact force (normal and friction, world, N) that every other body
    exerts on the gripper links and the held part, from pybullet's contact points."""
    total = np.zeros(3)
    mine = {(cell.arm, j) for j in cell._outboard}
    held = cell.held.body if cell.held is not None else None
    for c in cell.p.getContactPoints():
        a, b = (c[1], c[3]), (c[2], c[4])
        a_mine = a in mine or a[0] == held
        b_mine = b in mine or b[0] == held
        if a_mine == b_mine:
            continue
        # pybullet: the normal c[7] points from B to A; c[9] normal force, c[10]/c[12] friction along c[11]/c[13]
        n = np.asarray(c[7]) * c[9] + np.asarray(c[11]) * c[10] + np.asarray(c[13]) * c[12]
        total += n if a_mine else -n
    return total


def free_motion_force(cell: Workcell, task: TaskSpec, distance: float = 0.1, speed: float = 0.1) -> float:
    """Largest |Readings.force| (N) while the held part moves ``distance`` m sideways in free space."""
    pick(cell, task)
    start = cell.tcp_frame().translated((0.0, 0.0, 0.05))
    _go(cell, start, 0.05)
    run_until(cell, 0.3)
    cell.move(start.translated((0.0, distance, 0.0)), speed)
    worst = 0.0
    t0 = cell.time
    while cell.time - t0 < distance / speed + 0.5:
        cell.step()
        worst = max(worst, float(np.linalg.norm(cell.read().force)))
    return worst


def press_and_slide(cell: Workcell, task: TaskSpec, force: float = 10.0, slide_speed: float = 0.01,
                    seconds: float = 1.0) -> dict[str, Any]:
    """The held part pressed on the table by a HybridMove (z force controlled to
    ``force``): the sensor against pybullet's summed contact forces at rest, then the
    force held while the target moves sideways at ``slide_speed``.

    The samples that count (``hybrid_*``) are ``Readings.force`` z of every control step of
    ``seconds`` s that start 0.3 s after the sideways HybridMove began: after the contact has
    been established and the force has settled (it first came within 0.5 N of ``force``, then
    0.6 s more passed) and after the break-away of the held part from static friction
    (docs/simulation.md gives the transient before the window)."""
    pick(cell, task)
    here = cell.tcp_frame()
    down = (0.0, 0.0, -force)
    world = Frame()
    cell.hybrid_move(here, 0.05, Frame(), world, ("tz",), (*down, 0.0, 0.0, 0.0))
    run_until(cell, 8.0, lambda: abs(cell.read().force[2] - force) < 0.5)
    run_until(cell, 0.5)
    # the sensor is low-pass filtered, the contact forces are one step's: compare over 0.1 s
    readings, contacts = [], []
    for _ in range(int(round(0.1 / cell.dt))):
        cell.step()
        readings.append(np.asarray(cell.read().force))
        contacts.append(contact_force_on_tool(cell))
    truth = np.mean(contacts, axis=0)
    ft_error = float(np.linalg.norm(np.mean(readings, axis=0) - truth))
    target = cell.tcp_frame().translated((0.0, slide_speed * seconds * 3, 0.0))
    cell.hybrid_move(target, slide_speed, Frame(), world, ("tz",), (*down, 0.0, 0.0, 0.0))
    run_until(cell, 0.3)
    forces = []
    y0 = cell.tcp_frame().y
    for _ in range(int(round(seconds / cell.dt))):
        cell.step()
        forces.append(cell.read().force[2])
    moved = cell.tcp_frame().y - y0
    fz = np.asarray(forces)
    return {"ft_error_n": ft_error, "contact_force_n": float(np.linalg.norm(truth)),
            "hybrid_force_mean_n": float(fz.mean()), "hybrid_force_min_n": float(fz.min()),
            "hybrid_force_max_n": float(fz.max()),
            "hybrid_force_error_pct": float(np.max(np.abs(fz - force)) / force * 100.0),
            "hybrid_within_1n_pct": float(np.mean(np.abs(fz - force) <= 1.0) * 100.0),
            "hybrid_samples": len(forces), "hybrid_window_s": float(len(forces) * cell.dt),
            "slide_speed_mm_s": float(moved / seconds * 1000.0),
            "hybrid_force_trace_n": [round(float(x), 2) for x in fz[::10]]}


def guarded_stop(cell: Workcell, task: TaskSpec, speed: float = 0.1) -> dict[str, Any]:
    """A guarded Move of the open gripper toward the table (goal ``Ef >= epsilon``): the
    control steps from the first contact to the goal firing."""
    cell.begin_task(task)
    above = task.frames["approach_grasp"].translated((0.05, 0.05, 0.0))
    _go(cell, above, 0.2)
    below = above.translated((0.0, 0.0, -above.z - 0.01))
    first: list[int] = []
    inner_step = cell.step

    def step() -> None:
        inner_step()
        touching = any(c[2] != cell.arm for c in cell.p.getContactPoints(bodyA=cell.arm))
        if touching and not first:
            first.append(cell.steps)

    cell.step = step  # type: ignore[method-assign]
    try:
        p = Primitive("guarded", Move("below", below, speed=speed), goal=Ef("gripper") >= param("epsilon"))
        out = execute_primitive(cell, TaskGeometry(task), p)
    finally:
        del cell.step
    stop = cell.steps
    return {"status": str(out.status), "fired": out.fired, "first_contact_step": first[0] if first else None,
            "guarded_stop_steps": (stop - first[0] + 1) if first else None, "peak_force_n": out.peak_force}


def clearance_trial(cell: Workcell, task: TaskSpec, error: float, plate: str, force: float = 5.0,
                    seconds: float = 1.5) -> dict[str, Any]:
    """The task's peg (already held) over its hole with its axis ``error`` m off the hole's
    along world x (toward a face of the hole's tile ring), measured at the part's tip (its
    offset in the jaws corrected, the error reached reported as ``actual_error_mm``), pushed down
    by a HybridMove at ``force`` N, orientation held: did it go in (3 mm below the entry)?"""
    f = task.frames
    name = task.active[0]
    hole = f["hole"]
    # the hole's axis where the plate is now (a push on the rim may shift it on its supports)
    hole_in_plate = np.linalg.inv(cell.states[plate].assembled) @ cell.states[name].assembled[:, 3]

    def axis() -> np.ndarray:
        return np.asarray((cell.part_pose(plate) @ hole_in_plate)[:2])

    want = np.array([error, 0.0])
    # the part's tip (its leading end, on its axis) in the part's frame, from the model: where the task's
    # tip lies when the TCP holds the part assembled. (Taken from the TCP as the part is held, it was a
    # point off the shaft's axis by the part's offset in the jaws, up to 0.17 mm: the "error" of that point
    # was not the shaft's, and shafts 0.37 mm "off" went in without touching the rim.)
    tip = np.linalg.inv(cell.states[name].assembled) @ frame_matrix(f["assembly"] @ task.tip)[:, 3]

    def lateral() -> np.ndarray:
        return np.asarray((cell.part_pose(name) @ tip)[:2]) - axis()

    start = hole.translated((error, 0.0, 0.001))
    _go(cell, start.translated((0.0, 0.0, 0.01)), 0.05)
    # the part sits in the jaws a little off the TCP and the arm settles within a few hundredths
    # of a millimetre: aim the part, not the TCP (measured where the push starts, corrected)
    _go(cell, start, 0.01)
    for _ in range(5):
        run_until(cell, 0.3)
        off = lateral() - want
        if float(np.linalg.norm(off)) < 5e-6:
            break
        start = start.translated((-float(off[0]), -float(off[1]), 0.0))
        _go(cell, start, 0.005)
    pose = cell.part_pose(name)
    z0 = pose[2, 3]
    actual = float(np.linalg.norm(lateral()))
    cell.hybrid_move(start, 0.01, Frame(), Frame(), ("tz",), (0.0, 0.0, -force, 0.0, 0.0, 0.0))
    run_until(cell, seconds)
    depth = z0 - cell.part_pose(name)[2, 3]
    inside = bool(depth > 0.003)
    _go(cell, start.translated((0.0, 0.0, 0.01)), 0.02)
    moved = float(np.linalg.norm(cell.part_pose(plate)[:3, 3] - cell.states[plate].start[:3, 3]))
    return {"error_mm": error * 1000.0, "actual_error_mm": actual * 1000.0, "inserted": inside,
            "plate_moved_mm": moved * 1000.0,
            "depth_mm": float(depth) * 1000.0}


def rest_drift(cell: Workcell, seconds: float = 5.0) -> dict[str, Any]:
    """The assembled product at rest for ``seconds`` while the arm moves above it: the
    largest distance (mm) of any part from its start pose and from its assembled pose,
    the contact count and the real-time factor."""
    start = {n: cell.part_pose(n) for n in cell.states}
    here = cell.tcp_frame()
    a, b = here.translated((0.1, 0.0, 0.0)), here.translated((-0.1, 0.0, 0.0))
    wall = time.perf_counter()
    t0 = cell.time
    k = 0
    contacts = []
    while cell.time - t0 < seconds:
        cell.move(a if k % 2 == 0 else b, 0.2)
        run_until(cell, 1.0)
        contacts.append(cell.contact_count())
        k += 1
    wall = time.perf_counter() - wall
    drift = max(float(np.linalg.norm(cell.part_pose(n)[:3, 3] - start[n][:3, 3])) for n in cell.states)
    assembled = max(float(np.linalg.norm(cell.part_pose(n)[:3, 3] - s.assembled[:3, 3])) for n, s in cell.states.items())
    return {"rest_drift_mm": drift * 1000.0, "assembled_error_mm": assembled * 1000.0,
            "real_time_factor": (cell.time - t0) / wall, "contacts": int(np.mean(contacts)),
            "pieces": {n: s.pieces for n, s in cell.states.items()}}


def supply_tasks(tasks: Sequence[TaskSpec]) -> list[TaskSpec]:
    """One task per grasped part (the first that grasps it)."""
    seen: set[str] = set()
    out = []
    for t in tasks:
        if t.active and t.active[0] not in seen and "grasp" in t.frames:
            seen.add(t.active[0])
            out.append(t)
    return out
