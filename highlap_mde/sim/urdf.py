"""URDF text written by code: one per part, and the arm with the generated gripper.

Units: metres, kilograms, newtons. pybullet's ``createCollisionShapeArray`` keeps
at most 16 children (measured: the 17th is silently dropped), so a part with more
pieces is loaded from a URDF, whose loader builds an unbounded compound. Inertia
is written explicitly and loaded with ``URDF_USE_INERTIA_FROM_FILE``.

The arm is the Franka Panda of ``pybullet_data`` without its hand: the hand's
links and joints are removed and the generated jaw gripper is attached to the
flange (``panda_link8``) by the fixed joint ``ft_sensor`` (the wrist
force/torque sensor). Gripper frame: z out of the flange toward the part, y the
line on which the jaws close; the TCP link sits at the tool's TCP, at the
fingertips.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from highlap_mde.sim.shapes import MassProperties, Piece

__all__ = ["GripperSpec", "part_urdf", "arm_urdf", "rpy", "ARM_LINKS", "TCP_LINK", "SENSOR_JOINT",
           "FINGER_JOINTS", "PALM_LINK"]

SENSOR_JOINT = "ft_sensor"
PALM_LINK = "gripper_palm"
FINGER_JOINTS = ("finger_left_joint", "finger_right_joint")
TCP_LINK = "tcp"
ARM_LINKS = tuple(f"panda_link{i}" for i in range(9))
_HAND = {"panda_hand", "panda_leftfinger", "panda_rightfinger", "panda_grasptarget"}


@dataclass(frozen=True)
class GripperSpec:
    """The jaw gripper, from the model's ``Tool`` (m, kg, N).

    ``opening`` the largest distance between the pads; ``tcp`` the TCP's distance
    from the flange along z; jaws (fingers) ``jaw_length`` long (along z, their tips
    at the TCP), ``jaw_width`` wide (along x), ``jaw_thickness`` thick (along y);
    ``mass`` of the whole gripper (palm 70 %, each finger 15 %); ``grip_force`` the
    force limit of each finger's prismatic joint; ``pad_friction`` the pads'
    friction coefficient; ``mount_angle`` (rad) turns the gripper about the flange's
    z axis (the workcell's ``gripper.mount_angle``).
    """

    opening: float
    tcp: float
    jaw_length: float
    jaw_width: float
    jaw_thickness: float
    mass: float
    grip_force: float
    pad_friction: float
    mount_angle: float = 0.0

    @property
    def palm_height(self) -> float:
        return self.tcp - self.jaw_length


def _f(values: object) -> str:
    return " ".join(f"{float(x):.12g}" for x in values)  # type: ignore[attr-defined]


def rpy(R: np.ndarray) -> tuple[float, float, float]:
    """URDF roll-pitch-yaw of a rotation matrix (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    pitch = math.asin(max(-1.0, min(1.0, -float(R[2, 0]))))
    if abs(math.cos(pitch)) > 1e-9:
        return (math.atan2(R[2, 1], R[2, 2]), pitch, math.atan2(R[1, 0], R[0, 0]))
    return (math.atan2(-R[1, 2], R[1, 1]), pitch, 0.0)


def _inertial(mass: float, com: object, inertia: np.ndarray) -> str:
    t = inertia
    return (f'<inertial><origin xyz="{_f(com)}" rpy="0 0 0"/><mass value="{mass:.12g}"/>'
            f'<inertia ixx="{t[0, 0]:.12g}" ixy="{t[0, 1]:.12g}" ixz="{t[0, 2]:.12g}" '
            f'iyy="{t[1, 1]:.12g}" iyz="{t[1, 2]:.12g}" izz="{t[2, 2]:.12g}"/></inertial>')


def _box_inertia(mass: float, size: tuple[float, float, float]) -> np.ndarray:
    x, y, z = size
    return np.diag([mass * (y * y + z * z) / 12, mass * (x * x + z * z) / 12, mass * (x * x + y * y) / 12])


def part_urdf(name: str, pieces: list[Piece], mp: MassProperties, mesh_files: list[str], colour: tuple[float, ...],
              static: bool) -> str:
    """One link named ``name``: the pieces as collision (and visual) geometry, the
    exact solid's mass properties (mass 0 when ``static``: a fixtured part)."""
    inertia = mp.axes @ np.diag(mp.principal) @ mp.axes.T
    out = [f'<robot name="{name}"><material name="c"><color rgba="{_f(colour)}"/></material><link name="{name}">',
           _inertial(0.0 if static else mp.mass, mp.com, inertia)]
    meshes = iter(mesh_files)
    for pc in pieces:
        if pc.kind == "box":
            g = f'<box size="{_f(2 * np.asarray(pc.size))}"/>'
        elif pc.kind == "cylinder":
            g = f'<cylinder radius="{pc.size[0]:.12g}" length="{pc.size[1]:.12g}"/>'
        else:
            g = f'<mesh filename="{next(meshes)}"/>'
        origin = f'<origin xyz="{_f(pc.pose[:3, 3])}" rpy="{_f(rpy(pc.pose[:3, :3]))}"/>'
        out.append(f"<collision>{origin}<geometry>{g}</geometry></collision>")
        out.append(f'<visual>{origin}<geometry>{g}</geometry><material name="c"/></visual>')
    out.append("</link></robot>")
    return "\n".join(out)


def arm_urdf(panda: Path, gripper: GripperSpec) -> str:
    """The Panda URDF at ``panda`` without its hand, mesh paths made absolute, with
    the generated gripper on the flange."""
    tree = ET.parse(panda)
    root = tree.getroot()
    for el in list(root):
        if el.tag == "link" and el.get("name") in _HAND:
            root.remove(el)
        elif el.tag == "joint":
            child = el.find("child")
            if child is not None and child.get("link") in _HAND:
                root.remove(el)
    for mesh in root.iter("mesh"):
        fn = mesh.get("filename", "").removeprefix("package://")
        if fn and not fn.startswith("/"):
            mesh.set("filename", str((panda.parent / fn).resolve()))
    g = gripper
    palm_mass, finger_mass = 0.7 * g.mass, 0.15 * g.mass
    palm = (g.jaw_width + 0.02, g.opening + 2 * g.jaw_thickness, g.palm_height)
    finger = (g.jaw_width, g.jaw_thickness, g.jaw_length)
    half = g.opening / 2
    parts = [
        f'<joint name="{SENSOR_JOINT}" type="fixed"><parent link="panda_link8"/><child link="{PALM_LINK}"/>'
        f'<origin xyz="0 0 0" rpy="0 0 {g.mount_angle:.12g}"/></joint>',
        f'<link name="{PALM_LINK}">{_inertial(palm_mass, (0, 0, g.palm_height / 2), _box_inertia(palm_mass, palm))}'
        f'<collision><origin xyz="0 0 {g.palm_height / 2:.12g}"/><geometry><box size="{_f(palm)}"/></geometry></collision>'
        f'<visual><origin xyz="0 0 {g.palm_height / 2:.12g}"/><geometry><box size="{_f(palm)}"/></geometry></visual></link>',
    ]
    for joint, side in zip(FINGER_JOINTS, (1, -1), strict=True):
        link = joint.replace("_joint", "")
        centre = (0.0, side * g.jaw_thickness / 2, g.jaw_length / 2)
        parts.append(
            f'<joint name="{joint}" type="prismatic"><parent link="{PALM_LINK}"/><child link="{link}"/>'
            f'<origin xyz="0 0 {g.palm_height:.12g}"/><axis xyz="0 {side} 0"/>'
            f'<limit lower="0" upper="{half:.12g}" effort="{g.grip_force:.12g}" velocity="0.2"/></joint>'
            f'<link name="{link}">{_inertial(finger_mass, centre, _box_inertia(finger_mass, finger))}'
            f'<collision><origin xyz="{_f(centre)}"/><geometry><box size="{_f(finger)}"/></geometry></collision>'
            f'<visual><origin xyz="{_f(centre)}"/><geometry><box size="{_f(finger)}"/></geometry></visual></link>')
    parts.append(f'<joint name="tcp_joint" type="fixed"><parent link="{PALM_LINK}"/><child link="{TCP_LINK}"/>'
                 f'<origin xyz="0 0 {g.tcp:.12g}"/></joint>'
                 f'<link name="{TCP_LINK}">{_inertial(1e-4, (0, 0, 0), np.eye(3) * 1e-9)}</link>')
    for text in parts:
        for el in ET.fromstring(f"<r>{text}</r>"):
            root.append(el)
    return ET.tostring(root, encoding="unicode")
