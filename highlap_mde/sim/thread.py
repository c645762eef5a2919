"""Threads in the pybullet workcell: the helical coupling of a screw and its threaded hole.

Units: metres, radians, newtons; poses in the world frame of the workcell.

A Screwing task's FITS pair is a thread (ISO metric, coarse pitch of the shaft's
nominal diameter, :func:`iso_pitch`). Its flanks are not meshed: the screw's shank
collides with the simulator's hole (a ring of box tiles at the hole's radius) through
a cylinder of the thread's minor radius ``d/2 − 0.6134 p``, and the flanks' effect is
a joint made once the screw has entered the hole. A *nut*, an invisible multibody
fixed at the hole's entry, carries a prismatic joint along the insertion axis ``a``
(s, m) and on it a revolute joint about ``a`` (φ, rad, right-handed about ``a``); a
pybullet gear constraint (``JOINT_GEAR``, a velocity constraint between the two
joints with position correction) holds

    s = p · φ / 2π            (a right-hand thread advances along a when turned about a)

and, once the shank's tip is ``engage_depth`` past the entry within the hole's
clearance of its axis, a fixed constraint joins the nut's last link to the screw at
the relative pose of that instant (nothing is moved). From then on the screw has one
degree of freedom, the helix: a torque τ about the axis drives it with the axial
force F = 2π τ / p (minus the losses the contact friction at the head takes), and an
axial force alone cannot advance it. No pose or velocity is ever set.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pybullet

from highlap_mde.model.frames import quat_to_rot, rot_to_quat, to_matrix
from highlap_mde.runtime.program import TaskSpec
from highlap_mde.sim.shapes import Piece

__all__ = ["Thread", "Nut", "iso_pitch", "minor_radius", "threads", "threaded_pieces", "nut_urdf"]

#: ISO 261 coarse pitches (m) by nominal diameter (m)
_ISO_COARSE = ((0.0016, 0.00035), (0.002, 0.0004), (0.0025, 0.00045), (0.003, 0.0005), (0.004, 0.0007),
               (0.005, 0.0008), (0.006, 0.001), (0.008, 0.00125), (0.010, 0.0015), (0.012, 0.00175),
               (0.016, 0.002), (0.020, 0.0025), (0.024, 0.003))


def iso_pitch(diameter: float) -> float:
    """The ISO metric coarse pitch (m) of the nominal ``diameter`` (m) nearest to it."""
    return min(_ISO_COARSE, key=lambda dp: abs(dp[0] - diameter))[1]


def minor_radius(radius: float, pitch: float) -> float:
    """The minor radius (m) of an ISO external thread of nominal ``radius`` and ``pitch``
    (d3 = d − 1.22687 p)."""
    return radius - 0.613435 * pitch


@dataclass(frozen=True)
class Thread:
    """A thread of a Screwing task: ``screw`` (active part) into ``hole`` (passive part).

    ``entry`` the point where the shank's tip meets the hole (world), ``axis`` the unit
    insertion direction (world), ``tip`` the shank's tip in the screw's base frame,
    ``radius`` the nominal radius, ``clearance`` the hole's radius minus the shank's
    minor radius (m), ``pitch`` (m)."""

    screw: str
    hole: str
    entry: np.ndarray
    axis: np.ndarray
    tip: np.ndarray
    radius: float
    pitch: float
    clearance: float


def _frame(f: Any) -> np.ndarray:
    """A runtime Frame as a 4x4 matrix."""
    M = np.eye(4)
    M[:3, :3] = quat_to_rot(f.qw, f.qx, f.qy, f.qz)
    M[:3, 3] = f.position
    return M


def _pb_matrix(pos: Sequence[float], orn: Sequence[float]) -> np.ndarray:
    """A pybullet position and (x, y, z, w) quaternion as a 4x4 matrix."""
    M = np.eye(4)
    M[:3, :3] = quat_to_rot(orn[3], orn[0], orn[1], orn[2])
    M[:3, 3] = pos
    return M


def threads(assembly: Any, tasks: Sequence[TaskSpec]) -> list[Thread]:
    """The threads of the Screwing tasks of ``tasks``: for each, the FITS pair between
    its active and passive parts (shaft on the screw, hole on the other)."""
    comps = {c.name: c for c in assembly.components}
    out: list[Thread] = []
    for task in tasks:
        if task.type != "Screwing" or len(task.active) != 1 or "hole" not in task.frames \
                or "assembly" not in task.frames:
            continue
        screw = task.active[0]
        pair = _fits(assembly, screw, set(task.passive))
        if pair is None or screw not in comps:
            continue
        shaft, hole = pair
        radius = float(shaft.radius)
        pitch = iso_pitch(2.0 * radius)
        d = np.asarray(task.depart_direction, float)
        axis = -d / float(np.linalg.norm(d))
        entry = (_frame(task.frames["hole"]) @ _frame(task.tip))[:3, 3]
        tip_world = (_frame(task.frames["assembly"]) @ _frame(task.tip))[:3, 3]
        tip = (np.linalg.inv(to_matrix(comps[screw].base)) @ np.r_[tip_world, 1.0])[:3]
        out.append(Thread(screw, hole.eContainer().name, entry, axis, tip, radius, pitch,
                          float(hole.radius) - minor_radius(radius, pitch)))
    return out


def _fits(assembly: Any, screw: str, passive: set[str]) -> tuple[Any, Any] | None:
    for rel in assembly.relations:
        for ssr in rel.ssrs:
            if str(ssr.type) != "fits":
                continue
            fp, fq = ssr.featureP, ssr.featureQ
            for a, b in ((fp, fq), (fq, fp)):
                if a.eContainer().name == screw and b.eContainer().name in passive and str(a.type) == "shaft":
                    return a, b
    return None


def threaded_pieces(component: Any, pieces: list[Piece], thread_list: Sequence[Thread]) -> list[Piece]:
    """``pieces`` of ``component`` with each cylinder of a threaded shank (coaxial with
    the screw's FITS shaft, of its nominal radius) at the thread's minor radius."""
    mine = [t for t in thread_list if t.screw == component.name]
    if not mine:
        return pieces
    shafts = [f for f in component.features if str(f.type) == "shaft"]
    out = []
    for pc in pieces:
        for t in mine:
            for f in shafts:
                F = to_matrix(f.frame)
                axis_ok = abs(abs(float(pc.pose[:3, 2] @ F[:3, 2])) - 1.0) < 1e-6
                off = pc.pose[:3, 3] - F[:3, 3]
                coaxial = float(np.linalg.norm(off - (off @ F[:3, 2]) * F[:3, 2])) < 1e-6
                if pc.kind == "cylinder" and axis_ok and coaxial and abs(pc.size[0] - float(f.radius)) < 1e-6:
                    pc = replace(pc, size=(minor_radius(t.radius, t.pitch), *pc.size[1:]))
        out.append(pc)
    return out


def nut_urdf() -> str:
    """The nut: a fixed base, a prismatic joint along its z (the advance), a continuous
    joint about its z (the turn); light links without collision shapes."""
    # light, but not so light beside the arm that the solver cannot load them (10 g, 1e-6 kg m^2)
    light = ('<inertial><mass value="0.01"/><inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/>'
             '</inertial>')
    return ('<robot name="nut"><link name="nut_base"><inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" '
            'iyy="0" iyz="0" izz="0"/></inertial></link>'
            '<joint name="advance" type="prismatic"><parent link="nut_base"/><child link="slider"/>'
            '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="0" velocity="10"/></joint>'
            f'<link name="slider">{light}</link>'
            '<joint name="turn" type="continuous"><parent link="slider"/><child link="follower"/>'
            '<axis xyz="0 0 1"/><limit effort="0" velocity="1000"/></joint>'
            f'<link name="follower">{light}</link></robot>')


class Nut:
    """The helical joint of one :class:`Thread` in client ``p``: built at set-up, joined
    to the screw by :meth:`engage` once the screw has entered the hole.

    ``screw_body`` the screw's body; ``hole_body`` the hole's part (a fixed-base body:
    the nut is fixed in the world; else the nut's base is held on it by a fixed
    constraint)."""

    def __init__(self, p: Any, thread: Thread, folder: Path, screw_body: int, hole_body: int, hole_static: bool,
                 engage_depth: float | None = None, max_force: float = 5000.0) -> None:
        self.p = p
        self.thread = thread
        self.screw_body = screw_body
        self.engaged = False
        self.engage_depth = 0.5 * thread.pitch if engage_depth is None else engage_depth
        self.max_force = max_force
        urdf = folder / f"nut_{thread.screw}.urdf"
        urdf.write_text(nut_urdf(), encoding="utf-8")
        z = thread.axis
        x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
        x /= np.linalg.norm(x)
        R = np.column_stack([x, np.cross(z, x), z])
        qw, qx, qy, qz = rot_to_quat(R)
        self.body = p.loadURDF(str(urdf), thread.entry.tolist(), [qx, qy, qz, qw], useFixedBase=hole_static)
        if not hole_static:
            pos, orn = p.getBasePositionAndOrientation(hole_body)
            inv_pos, inv_orn = p.invertTransform(pos, orn)
            rel_pos, rel_orn = p.multiplyTransforms(inv_pos, inv_orn, thread.entry.tolist(), [qx, qy, qz, qw])
            base = p.createConstraint(hole_body, -1, self.body, -1, pybullet.JOINT_FIXED, [0, 0, 0], rel_pos,
                                      [0, 0, 0], rel_orn)
            p.changeConstraint(base, maxForce=max_force)
        for j in range(2):  # locked until the screw engages (its light links would fall), then free
            p.setJointMotorControl2(self.body, j, pybullet.VELOCITY_CONTROL, targetVelocity=0.0, force=1.0)
            p.changeDynamics(self.body, j, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0)
        p.setCollisionFilterGroupMask(self.body, -1, 0, 0)
        for j in range(2):
            p.setCollisionFilterGroupMask(self.body, j, 0, 0)
        # advance s of joint 0 and turn phi of joint 1: the gear row keeps s + r phi = 0, so r = -p/2pi
        self.gear = p.createConstraint(self.body, 0, self.body, 1, pybullet.JOINT_GEAR, [0, 0, 1], [0, 0, 0],
                                       [0, 0, 0])
        p.changeConstraint(self.gear, gearRatio=-thread.pitch / (2.0 * math.pi), maxForce=max_force, erp=0.2)
        self.joint: int | None = None

    def tip_state(self) -> tuple[float, float]:
        """The screw tip's depth past the entry along the axis and its distance from the
        axis (m)."""
        pos, orn = self.p.getBasePositionAndOrientation(self.screw_body)
        local = self.p.getDynamicsInfo(self.screw_body, -1)
        M = _pb_matrix(pos, orn) @ np.linalg.inv(_pb_matrix(local[3], local[4]))
        tip = (M @ np.r_[self.thread.tip, 1.0])[:3]
        v = tip - self.thread.entry
        depth = float(v @ self.thread.axis)
        lateral = float(np.linalg.norm(v - depth * self.thread.axis))
        return depth, lateral

    def advance(self) -> tuple[float, float]:
        """The nut's joints now: advance s (m) and turn φ (rad)."""
        return (float(self.p.getJointState(self.body, 0)[0]), float(self.p.getJointState(self.body, 1)[0]))

    def engage(self) -> bool:
        """Join the screw to the nut once its tip is ``engage_depth`` past the entry and
        within the clearance of the axis (the thread's first turn has caught); True when
        engaged."""
        if self.engaged:
            return True
        depth, lateral = self.tip_state()
        if depth < self.engage_depth or lateral > self.thread.clearance + 1e-4:
            return False
        p = self.p
        ls = p.getLinkState(self.body, 1)
        fpos, forn = ls[0], ls[1]
        spos, sorn = p.getBasePositionAndOrientation(self.screw_body)
        inv_pos, inv_orn = p.invertTransform(fpos, forn)
        rel_pos, rel_orn = p.multiplyTransforms(inv_pos, inv_orn, spos, sorn)
        self.joint = p.createConstraint(self.body, 1, self.screw_body, -1, pybullet.JOINT_FIXED, [0, 0, 0],
                                        rel_pos, [0, 0, 0], rel_orn, [0, 0, 0, 1])
        p.changeConstraint(self.joint, maxForce=self.max_force)
        for j in range(2):
            p.setJointMotorControl2(self.body, j, pybullet.VELOCITY_CONTROL, force=0.0)
        self.engaged = True
        return True
