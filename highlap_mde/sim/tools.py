"""The screw driver of the pybullet workcell and its tool station.

Units: metres, radians, kilograms, newtons; poses in the world frame of the workcell.

The driver is generated from the model's ``Tool`` of kind ``screw_driver``
(``metamodel/assembly.ecore``: ``mass``, ``torqueLimit``, ``spindleSpeed``,
``bitLength``): a multibody whose base is a grip collar (held by the jaw gripper)
above a motor body, and whose one joint, the spindle, turns the bit about the tool
axis (z, pointing from the collar to the bit's tip, the driver's TCP). The spindle
is a velocity motor whose force limit is the torque limit: running, it turns at
``spindleSpeed`` until the load torque reaches ``torqueLimit`` and then stalls;
stopped, it brakes with the same limit. The driver's reaction torque passes through
the collar and the gripper's fingers to the wrist force/torque sensor.

The driver stands in a tool station (``tool_station`` in ``sim/workcell.json``): a
fixed fork on the table on which its motor body rests, the bit hanging through the
slot. ``ChangeTool`` mounts it physically (:class:`ToolChange`): the arm moves the
open jaws around the collar, closes them (the grasp of ``Workcell``: a fixed
constraint once both pads press, force-limited by the pads' friction), lifts the
driver out of the fork and brings the new TCP (the bit's tip) to where the old one
was; changing back puts it into the fork and opens the jaws.

The bit holds a screw magnetically: once a light ray along the bit from its tip
meets a movable part within ``magnet_range`` (``Readings.part_between_jaws`` of the
mounted driver), a fixed constraint force-limited to ``magnet_force`` draws the part
onto the tip (its target is the part's pose of that instant moved along the bit by
the gap) and holds it there; it lets go when the part is pulled off by more than
``magnet_range`` (the driver leaving a screw that the thread holds). No pose is set
while a program runs.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pybullet

from highlap_mde.model.frames import quat_to_rot, rot_to_quat

__all__ = ["DriverSpec", "ScrewDriver", "ToolChange", "driver_urdf", "station_urdf", "SPINDLE_JOINT"]

SPINDLE_JOINT = "spindle"
#: the spindle's rotor and bit about the tool axis (kg m^2): a small driver motor's rotor;
#: the bit alone (3e-8) is too light beside the arm for the contact solver to load the motor
ROTOR_INERTIA = 1e-5
_LIGHT = '<inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/>'


@dataclass(frozen=True)
class DriverSpec:
    """The screw driver (m, kg, N m, rad/s): a grip collar ``collar_length`` long of
    ``collar_radius``, a motor body ``body_length`` long of ``body_radius``, a bit of
    ``bit_length`` and ``bit_radius``; ``mass`` of the whole driver (bit 2 %),
    ``torque_limit`` and ``spindle_speed`` of the spindle."""

    name: str
    mass: float
    torque_limit: float
    spindle_speed: float
    bit_length: float
    collar_length: float
    collar_radius: float = 0.012
    body_length: float = 0.05
    body_radius: float = 0.018
    bit_radius: float = 0.002

    @property
    def tip(self) -> float:
        """The bit's tip along z from the collar's top (m)."""
        return self.collar_length + self.body_length + self.bit_length

    @classmethod
    def from_tool(cls, tool: Any, jaw_length: float) -> DriverSpec:
        """The driver of the model's ``tool`` for a gripper whose jaws are ``jaw_length`` long."""
        return cls(name=str(tool.name), mass=float(getattr(tool, "mass", 0.8)),
                   torque_limit=float(getattr(tool, "torqueLimit", 0.6)),
                   spindle_speed=float(getattr(tool, "spindleSpeed", 6.0)),
                   bit_length=float(getattr(tool, "bitLength", 0.04)), collar_length=max(0.01, jaw_length - 0.004))


def _cyl(radius: float, length: float, z: float, colour: str) -> str:
    g = f'<origin xyz="0 0 {z:.9g}"/><geometry><cylinder radius="{radius:.9g}" length="{length:.9g}"/></geometry>'
    return f'<collision>{g}</collision><visual>{g}<material name="{colour}"/></visual>'


def _cyl_inertia(mass: float, radius: float, length: float, z: float, izz_min: float = 0.0) -> str:
    ixx = max(mass * (3 * radius * radius + length * length) / 12 + mass * z * z, izz_min)
    izz = max(mass * radius * radius / 2, izz_min)
    return (f'<inertial><origin xyz="0 0 {z:.9g}"/><mass value="{mass:.9g}"/><inertia ixx="{ixx:.9g}" ixy="0" '
            f'ixz="0" iyy="{ixx:.9g}" iyz="0" izz="{izz:.9g}"/></inertial>')


def driver_urdf(d: DriverSpec) -> str:
    """The driver: base link ``driver`` (collar and motor body, frame at the collar's
    top, z toward the bit) and the bit on the revolute joint ``spindle``."""
    body_mass = 0.98 * d.mass
    bit_mass = 0.02 * d.mass
    zc = d.collar_length + d.body_length / 2
    return (f'<robot name="{d.name}"><material name="steel"><color rgba="0.6 0.6 0.65 1"/></material>'
            '<material name="blue"><color rgba="0.2 0.3 0.7 1"/></material>'
            f'<link name="driver">{_cyl_inertia(body_mass, d.body_radius, d.collar_length + d.body_length, zc)}'
            f'{_cyl(d.collar_radius, d.collar_length, d.collar_length / 2, "steel")}'
            f'{_cyl(d.body_radius, d.body_length, zc, "blue")}</link>'
            f'<joint name="{SPINDLE_JOINT}" type="continuous"><parent link="driver"/><child link="bit"/>'
            f'<origin xyz="0 0 {d.collar_length + d.body_length:.9g}"/><axis xyz="0 0 1"/>'
            f'<limit effort="{d.torque_limit:.9g}" velocity="{2 * d.spindle_speed:.9g}"/></joint>'
            f'<link name="bit">{_cyl_inertia(bit_mass, d.bit_radius, d.bit_length, d.bit_length / 2, ROTOR_INERTIA)}'
            f'{_cyl(d.bit_radius, d.bit_length, d.bit_length / 2, "steel")}</link></robot>')


def station_urdf(d: DriverSpec, top: float) -> str:
    """The tool station: a fixed fork whose top lies at ``top`` above its origin, its
    slot (along x) wider than the bit and narrower than the motor body."""
    slot = 2.0 * d.bit_radius + 0.008
    width = d.body_radius + 0.01
    size = f"{2 * d.body_radius + 0.03:.9g} {width:.9g} 0.01"
    boxes = []
    for side in (1, -1):
        y = side * (slot / 2 + width / 2)
        g = f'<origin xyz="0 {y:.9g} {top - 0.005:.9g}"/><geometry><box size="{size}"/></geometry>'
        boxes.append(f'<collision>{g}</collision><visual>{g}<material name="grey"/></visual>')
        g = f'<origin xyz="0 {y:.9g} {(top - 0.01) / 2:.9g}"/><geometry><box size="0.01 {width:.9g} ' \
            f'{top - 0.01:.9g}"/></geometry>'
        boxes.append(f'<collision>{g}</collision><visual>{g}<material name="grey"/></visual>')
    return ('<robot name="tool_station"><material name="grey"><color rgba="0.4 0.4 0.4 1"/></material>'
            '<link name="station"><inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" '
            f'izz="0"/></inertial>{"".join(boxes)}</link></robot>')


def _pb(M: np.ndarray) -> tuple[list[float], list[float]]:
    qw, qx, qy, qz = rot_to_quat(M[:3, :3])
    return [float(v) for v in M[:3, 3]], [qx, qy, qz, qw]


def _mat(pos: Any, orn: Any) -> np.ndarray:
    M = np.eye(4)
    M[:3, :3] = quat_to_rot(orn[3], orn[0], orn[1], orn[2])
    M[:3, 3] = pos
    return M


class ScrewDriver:
    """The simulated driver in client ``p``: standing in its station until mounted.

    ``station`` the station block of the workcell description (``position`` on the
    table, m); ``down`` the 4x4 orientation (rotation part used) that the driver's z
    has standing in the station (pointing down); ``margin`` the collision margin (m)."""

    def __init__(self, p: Any, spec: DriverSpec, folder: Path, station: Mapping[str, Any], down: np.ndarray,
                 margin: float, table_top: float) -> None:
        self.p = p
        self.spec = spec
        self.magnet_range = float(station.get("magnet_range", 0.003))
        self.magnet_force = float(station.get("magnet_force", 5.0))
        top = spec.bit_length + 0.01
        base = np.asarray(station.get("position", [0.15, 0.3]), float)
        self.station_origin = np.array([base[0], base[1], table_top])
        (folder / "tool_station.urdf").write_text(station_urdf(spec, top), encoding="utf-8")
        self.station = p.loadURDF(str(folder / "tool_station.urdf"), self.station_origin.tolist(), [0, 0, 0, 1],
                                  useFixedBase=True)
        (folder / f"{spec.name}.urdf").write_text(driver_urdf(spec), encoding="utf-8")
        #: the driver's base frame (collar top) standing in the station
        D = np.eye(4)
        D[:3, :3] = down[:3, :3]
        D[:3, 3] = self.station_origin + [0.0, 0.0, top + 2e-5 + spec.collar_length + spec.body_length]
        self.dock = D
        pos, orn = _pb(D)
        self.body = p.loadURDF(str(folder / f"{spec.name}.urdf"), pos, orn, flags=pybullet.URDF_USE_INERTIA_FROM_FILE)
        for b, links in ((self.station, [-1]), (self.body, [-1, 0])):
            for j in links:
                p.changeDynamics(b, j, collisionMargin=margin)
        p.changeDynamics(self.body, -1, lateralFriction=math.sqrt(0.5))
        self.spindle = 0
        self.running = False
        self.mounted = False
        self.bit_hold: int | None = None
        self.held_body: int | None = None
        self._hold_rel: np.ndarray | None = None
        self.motor(False)

    def base_pose(self) -> np.ndarray:
        """The driver's base frame (collar top), world."""
        pos, orn = self.p.getBasePositionAndOrientation(self.body)
        local = self.p.getDynamicsInfo(self.body, -1)
        return _mat(pos, orn) @ np.linalg.inv(_mat(local[3], local[4]))

    def tip_pose(self) -> np.ndarray:
        """The bit's tip (the driver's TCP), world: the base frame moved along z."""
        T = np.eye(4)
        T[2, 3] = self.spec.tip
        return self.base_pose() @ T

    def motor(self, on: bool) -> None:
        """Run the spindle at its speed (on) or brake it, both under the torque limit."""
        self.running = on
        self.p.setJointMotorControl2(self.body, self.spindle, pybullet.VELOCITY_CONTROL,
                                     targetVelocity=self.spec.spindle_speed if on else 0.0,
                                     force=self.spec.torque_limit)

    def sensed(self, exclude: set[int]) -> tuple[int, float] | None:
        """The body a ray along the bit meets within ``magnet_range`` of its tip and how far
        beyond the tip (m); None: nothing."""
        T = self.tip_pose()
        back = 0.0005
        a = T[:3, 3] - T[:3, 2] * back
        b = T[:3, 3] + T[:3, 2] * self.magnet_range
        hit = self.p.rayTest(a.tolist(), b.tolist())[0]
        if hit[0] in (-1, self.body, *exclude):
            return None
        return int(hit[0]), max(0.0, float(hit[2]) * (back + self.magnet_range) - back)

    def update(self, movable: set[int], exclude: set[int]) -> None:
        """The magnet: hold a movable part the bit's ray meets; let go of one pulled off."""
        if self.bit_hold is None:
            seen = self.sensed(exclude) if self.mounted else None
            if seen is not None and seen[0] in movable:
                self._hold(*seen)
            return
        assert self.held_body is not None and self._hold_rel is not None
        ls = self.p.getLinkState(self.body, self.spindle)
        now = np.linalg.inv(_mat(ls[0], ls[1])) @ _mat(*self.p.getBasePositionAndOrientation(self.held_body))
        if float(np.linalg.norm(now[:3, 3] - self._hold_rel[:3, 3])) > self.magnet_range:
            self.p.removeConstraint(self.bit_hold)
            self.bit_hold = None
            self.held_body = None

    def _hold(self, body: int, gap: float) -> None:
        """Hold ``body``, ``gap`` beyond the bit's tip: the constraint's target is the part
        drawn onto the tip (the magnet pulls it there with at most ``magnet_force``)."""
        p = self.p
        ls = p.getLinkState(self.body, self.spindle)
        rel = np.linalg.inv(_mat(ls[0], ls[1])) @ _mat(*p.getBasePositionAndOrientation(body))
        rel[2, 3] -= gap  # the bit link's z is the tool axis, toward the tip
        pos, orn = _pb(rel)
        self.bit_hold = p.createConstraint(self.body, self.spindle, body, -1, pybullet.JOINT_FIXED, [0, 0, 0], pos,
                                           [0, 0, 0], orn, [0, 0, 0, 1])
        p.changeConstraint(self.bit_hold, maxForce=self.magnet_force)
        self.held_body = body
        self._hold_rel = rel


@dataclass
class _Step:
    kind: str  # move | open | close | release | offset | done
    target: np.ndarray | None = None
    speed: float = 0.1
    #: the target is a pose of the gripper's TCP (the finger tips), else of the TCP in use
    gripper: bool = True


class ToolChange:
    """The motion that mounts (``mount=True``) or puts back the driver: steps the
    workcell runs one control step at a time (moves, jaw actions), ending with the new
    tool named. ``gripper_now`` and ``tcp_now`` are the gripper's TCP and the TCP in
    use when the change begins (4x4, world): the change ends with the new tool's TCP
    where ``tcp_now`` was."""

    def __init__(self, tool: str, mount: bool, driver: ScrewDriver, gripper_now: np.ndarray, tcp_now: np.ndarray,
                 jaw_length: float, open_margin: float) -> None:
        self.tool = tool
        self.mount = mount
        s = driver.spec
        # the gripper's TCP (finger tips) around the collar, 2 mm above the motor body
        grasp = np.eye(4)
        grasp[:3, :3] = gripper_now[:3, :3]
        grasp[:3, 3] = driver.dock[:3, 3] + driver.dock[:3, 2] * (s.collar_length - 0.002)
        above = grasp.copy()
        above[2, 3] += jaw_length + s.collar_length + 0.03
        self.opening = 2.0 * (s.collar_radius + open_margin)
        if mount:
            self.steps = [_Step("open"), _Step("move", above), _Step("move", grasp, 0.05), _Step("close"),
                          _Step("offset"), _Step("move", above, 0.05), _Step("move", tcp_now, gripper=False),
                          _Step("done")]
        else:
            self.steps = [_Step("move", above), _Step("move", grasp, 0.05), _Step("release"),
                          _Step("move", above, 0.05), _Step("move", tcp_now, gripper=False), _Step("done")]
        self.index = 0

    @property
    def step(self) -> _Step:
        return self.steps[self.index]
