"""The pybullet workcell: a :class:`~highlap_mde.runtime.robot.Robot` with physics.

Units: metres, radians, kilograms, newtons, seconds. Every pose is in the world
frame of the workcell (the assembled product's frame, z up); a TCP pose has z out
of the flange toward the part and y along the line on which the jaws close.

The scene is built in code from the assembly model, the task specifications (the
supply poses of the parts follow from each task's ``grasp`` and ``assembly`` /
``place`` frames) and ``sim/workcell.json``; ``docs/simulation.md`` gives the
control law, the sensor model and the measured accuracy. Poses of parts are set
only while the start state is built (:class:`Workcell` constructor); once a task
has begun nothing but contact forces moves a part.
"""

from __future__ import annotations

import contextlib
import math
import os
import shutil
import sys
import tempfile
import time
import weakref
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pybullet
import pybullet_data
from pybullet_utils.bullet_client import BulletClient
from scipy.spatial import ConvexHull

from highlap_mde.geometry.csg import component_mesh
from highlap_mde.model.frames import quat_to_rot, rot_to_quat, to_matrix
from highlap_mde.runtime.geometry import TaskGeometry
from highlap_mde.runtime.pose import Frame
from highlap_mde.runtime.program import TaskSpec
from highlap_mde.runtime.robot import Readings
from highlap_mde.sim.config import load_config
from highlap_mde.sim.shapes import URDF_MESH_MARGIN, mass_properties, shrunk_hull, sim_pieces
from highlap_mde.sim.symmetry import axis_angle_matrix, free_axis, symmetric_axis, untwisted
from highlap_mde.sim.thread import Nut, threaded_pieces, threads
from highlap_mde.sim.tools import DriverSpec, ScrewDriver, ToolChange
from highlap_mde.sim.urdf import (
    FINGER_JOINTS,
    PALM_LINK,
    SENSOR_JOINT,
    TCP_LINK,
    GripperSpec,
    arm_urdf,
    part_urdf,
)

__all__ = ["Workcell", "PartState", "PartPose", "supply_poses", "frame_matrix", "matrix_frame"]

GRAVITY = 9.81
_RAY_PIECE = 0.004  # m: the light barrier is tested as rays of at most this length
_BEAM_RECESS = 0.002  # m: how far behind each pad's face the beam starts and ends (at most half the jaw)
_HOLDING = 1e-5  # m: a position-controlled axis this close to its target holds it (no force bound)


@contextlib.contextmanager
def _stdout_to_stderr() -> Iterator[None]:
    """pybullet's C code prints to the process's stdout when it connects; send that to
    stderr so that a ``--json`` document on stdout stays the only thing there."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        os.dup2(2, 1)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


def _connect(mode: int) -> BulletClient:
    with _stdout_to_stderr():
        return BulletClient(mode)


def frame_matrix(f: Frame) -> np.ndarray:
    """A runtime :class:`Frame` as a 4x4 matrix."""
    M = np.eye(4)
    M[:3, :3] = quat_to_rot(f.qw, f.qx, f.qy, f.qz)
    M[:3, 3] = f.position
    return M


def matrix_frame(M: np.ndarray) -> Frame:
    qw, qx, qy, qz = rot_to_quat(M[:3, :3])
    return Frame(float(M[0, 3]), float(M[1, 3]), float(M[2, 3]), qw, qx, qy, qz)


def _pq(M: np.ndarray) -> tuple[list[float], list[float]]:
    """Position and pybullet (x, y, z, w) quaternion of a matrix."""
    qw, qx, qy, qz = rot_to_quat(M[:3, :3])
    return [float(v) for v in M[:3, 3]], [qx, qy, qz, qw]


def _matrix(pos: Sequence[float], orn: Sequence[float]) -> np.ndarray:
    M = np.eye(4)
    M[:3, :3] = np.asarray(pybullet.getMatrixFromQuaternion(orn)).reshape(3, 3)
    M[:3, 3] = pos
    return M


def supply_poses(assembly: Any, tasks: Sequence[TaskSpec]) -> dict[str, np.ndarray]:
    """Where each task's grasped part is supplied: ``S = G_supply · G_assembled⁻¹ · B``
    with G the task's ``grasp`` frame and its ``assembly`` (or ``place``) frame, the TCP
    that holds the part in its assembled pose, and B the part's base frame."""
    comps = {c.name: c for c in assembly.components}
    out: dict[str, np.ndarray] = {}
    for task in tasks:
        grasp = task.frames.get("grasp")
        held = task.frames.get("assembly") or task.frames.get("place")
        if grasp is None or held is None or not task.active or len(task.active) != 1:
            continue
        name = task.active[0]
        if name in comps and name not in out:
            out[name] = frame_matrix(grasp) @ np.linalg.inv(frame_matrix(held)) @ to_matrix(comps[name].base)
    return out


def _stack_levels(assembly: Any) -> dict[str, int]:
    """How many parts each part rests on, counted along AGAINST relations whose
    face on the lower part points up (the start gap of DESIGN 7 scales with it)."""
    below: dict[str, set[str]] = {c.name: set() for c in assembly.components}
    for rel in assembly.relations:
        for ssr in rel.ssrs:
            if str(ssr.type) != "against":
                continue
            fp, fq = ssr.featureP, ssr.featureQ
            cp, cq = fp.eContainer(), fq.eContainer()
            normal_p = (to_matrix(cp.base) @ to_matrix(fp.frame))[:3, 2]
            if normal_p[2] > 0.5:
                below[cq.name].add(cp.name)
            elif normal_p[2] < -0.5:
                below[cp.name].add(cq.name)
    levels: dict[str, int] = {}

    def level(n: str, seen: frozenset[str] = frozenset()) -> int:
        if n not in levels:
            levels[n] = 1 + max((level(m, seen | {n}) for m in below[n] if m not in seen), default=-1)
        return levels[n]

    for n in below:
        level(n)
    return levels


@dataclass
class PartState:
    """A part in the simulation: its body, the inertial frame in its base frame, and
    the poses it is compared with (4x4, world)."""

    name: str
    body: int
    mass: float
    com_local: np.ndarray
    assembled: np.ndarray
    start: np.ndarray
    static: bool
    pieces: int
    #: where the tasks expect the part to start (``start`` differs by the feeder noise)
    nominal: np.ndarray = field(default_factory=lambda: np.eye(4))
    #: the body's inertial frame (the pose pybullet reports) in the base frame
    inertial: np.ndarray = field(default_factory=lambda: np.eye(4))
    inertial_inverse: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.inertial_inverse = np.linalg.inv(self.inertial)


@dataclass(frozen=True)
class PartPose:
    """A part's pose now, in the assembled product and at its supply (world, base frames)."""

    name: str
    pose: Frame
    assembled: Frame
    supply: Frame | None


@dataclass
class _Motion:
    kind: str = "idle"  # idle | move | hybrid
    target: Frame = field(default_factory=Frame)
    speed: float = 0.0
    coc: Frame = field(default_factory=Frame)
    cf: Frame = field(default_factory=Frame)
    free: tuple[str, ...] = ()
    wrench: tuple[float, ...] = ()


class Workcell:
    """The pybullet workcell that runs generated controllers (a ``Robot``).

    ``Workcell(assembly, tasks, config, start_after=k, seed=s)`` builds the table,
    the arm with the gripper of the tasks' tool, the fixed component on its fixture,
    the parts of the first ``k`` tasks at their assembled poses and the others at
    their supply poses, and a camera; then it lets the start state settle.
    ``client`` may be a ``BulletClient`` (or a wrapper of one) to build in;
    ``gui`` opens pybullet's window; ``clamped`` names parts that start in place and
    are clamped there like the fixed component (to test one fit in isolation).
    """

    def __init__(self, assembly: Any, tasks: Sequence[TaskSpec], config: Mapping[str, Any] | str | Path | None = None,
                 *, start_after: int = 0, seed: int = 0, client: Any = None, gui: bool = False,
                 clamped: Sequence[str] = ()) -> None:
        self.config = load_config(config)
        self.assembly = assembly
        self.tasks = tuple(tasks)
        self.rng = np.random.default_rng(seed)
        self.seed = seed
        phys = self.config["physics"]
        self.time_step = float(phys["time_step"])
        self.substeps = int(phys["control_substeps"])
        self.margin = float(phys["collision_margin"])
        self.p = client if client is not None else _connect(pybullet.GUI if gui else pybullet.DIRECT)
        self._dir = Path(tempfile.mkdtemp(prefix="highlap-sim-"))
        # the generated URDFs go when the workcell is closed, collected or the interpreter exits
        self._remove_dir = weakref.finalize(self, shutil.rmtree, str(self._dir), True)
        self.time = 0.0
        self.steps = 0
        #: physics steps taken (set-up included); the per-step caches below are keyed by it
        self._tick = 0
        self._tcp_cache: tuple[int, Frame] | None = None
        self._wrench_cache: tuple[int, np.ndarray, np.ndarray] | None = None
        self._readings: Readings | None = None
        self.wall = 0.0
        #: wall time (s) in stepSimulation alone, of the steps counted in ``wall``
        self.physics_wall = 0.0
        self.running = False
        self.fault = ""
        self.task: TaskSpec | None = None
        self.geometry: TaskGeometry | None = None
        self.force_limit = 100.0
        self.tool = ""
        self.motion = _Motion()
        self.deepest = 0.0
        self.contact_samples: list[int] = []
        p = self.p
        p.resetSimulation()
        p.setGravity(0.0, 0.0, -GRAVITY)
        p.setTimeStep(self.time_step)
        p.setPhysicsEngineParameter(numSolverIterations=int(phys["solver_iterations"]), erp=float(phys["erp"]),
                                    contactERP=float(phys["erp"]),
                                    contactBreakingThreshold=float(phys["contact_breaking_threshold"]),
                                    jointFeedbackMode=pybullet.JOINT_FEEDBACK_IN_WORLD_SPACE)
        self._build_table()
        self.states: dict[str, PartState] = {}
        self.clamped = set(clamped)
        self.threads = threads(assembly, self.tasks)
        self._symmetry: dict[str, tuple[np.ndarray, np.ndarray] | None] = {}
        self.tool_offset: np.ndarray | None = None  # the mounted tool's TCP in the gripper's TCP frame
        self._build_parts(start_after)
        self._build_arm()
        self._build_tools()
        self._filter = np.zeros(6)
        fc = float(phys["ft_cutoff_hz"])
        self._alpha = self.time_step / (self.time_step + 1.0 / (2.0 * math.pi * fc))
        #: parts fused to the fixed component (``physics.fuse_seated``): their fixed constraints by name
        self.fused: dict[str, int] = {}
        self._settle(float(phys["settle_time"]), bool(phys["sleeping"]))
        if phys.get("fuse_seated", False):
            self._fuse([n for task in self.tasks[:start_after] for n in task.active])

    # ------------------------------------------------------------------ build
    def _build_table(self) -> None:
        t = self.config["table"]
        (x0, x1), (y0, y1), top = t["x"], t["y"], float(t["top"])
        size = f"{x1 - x0:.9g} {y1 - y0:.9g} 0.04"
        # a fixed-base URDF like the fixture: its collider is static to the island manager, so parts
        # resting on it sleep (a massless createMultiBody stays 'active' and keeps their pairs in the narrowphase)
        urdf = self._dir / "table.urdf"
        box = f'<origin xyz="0 0 -0.02"/><geometry><box size="{size}"/></geometry>'
        urdf.write_text(f'<robot name="table"><link name="table"><inertial><mass value="0"/><inertia ixx="0" ixy="0" '
                        f'ixz="0" iyy="0" iyz="0" izz="0"/></inertial><collision>{box}</collision><visual>{box}'
                        f'<material name="wood"><color rgba="0.55 0.45 0.35 1"/></material></visual></link></robot>',
                        encoding="utf-8")
        self.table = self.p.loadURDF(str(urdf), [(x0 + x1) / 2, (y0 + y1) / 2, top], useFixedBase=True)
        # the table sleeps like the parts on it: Bullet skips the narrow phase of a pair only when
        # neither body is active, and an active fixed table kept every plate in supply in it
        # (0.25 ms per physics step for each 92-piece plate, measured)
        self.p.changeDynamics(self.table, -1, collisionMargin=self.margin,
                              lateralFriction=math.sqrt(float(t.get("friction", 0.5))),
                              activationState=pybullet.ACTIVATION_STATE_ENABLE_SLEEPING
                              if self.config["physics"]["sleeping"] else pybullet.ACTIVATION_STATE_DISABLE_SLEEPING)

    def _build_parts(self, start_after: int) -> None:
        phys = self.config["physics"]
        supply = supply_poses(self.assembly, self.tasks)
        done = {n for task in self.tasks[:start_after] for n in task.active}
        levels = _stack_levels(self.assembly)
        palette = [(0.7, 0.7, 0.75, 1), (0.8, 0.5, 0.2, 1), (0.3, 0.5, 0.8, 1), (0.4, 0.7, 0.4, 1)]
        for i, comp in enumerate(self.assembly.components):
            pieces = threaded_pieces(comp, sim_pieces(comp, int(phys["hole_tiles"]), float(phys.get("face_recess", 0.0))), self.threads)
            mp = mass_properties(comp)
            meshes = []
            for k, piece in enumerate(pieces):
                if piece.kind == "mesh" and piece.vertices is not None and piece.faces is not None:
                    fn = self._dir / f"{comp.name}_{k}.obj"
                    # in a compound (several pieces) the loader's own margin (URDF_MESH_MARGIN) stays on
                    # each hull, a lone hull takes the configured one: shrink it by what inflates it
                    verts = shrunk_hull(piece.vertices, URDF_MESH_MARGIN if len(pieces) > 1 else self.margin)
                    faces = ConvexHull(verts).simplices
                    lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in verts]
                    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in _outward(verts, faces)]
                    fn.write_text("\n".join(lines) + "\n", encoding="utf-8")
                    meshes.append(str(fn))
            urdf = self._dir / f"{comp.name}.urdf"
            fixed = bool(comp.fixed) or comp.name in self.clamped
            urdf.write_text(part_urdf(comp.name, pieces, mp, meshes, palette[i % len(palette)], fixed),
                            encoding="utf-8")
            assembled = to_matrix(comp.base)
            in_place = fixed or comp.name in done or comp.name not in supply
            start = assembled.copy() if in_place else supply[comp.name].copy()
            start[2, 3] += (levels.get(comp.name, 0) if in_place else 0) * float(phys["start_gap"])
            nominal = start.copy()
            if not in_place:
                start = self._fed(start)
            pos, orn = _pq(start)
            body = self.p.loadURDF(str(urdf), pos, orn, useFixedBase=fixed,
                                   flags=pybullet.URDF_USE_INERTIA_FROM_FILE)
            # the inertial frame in the base frame (principal axes at the centre of mass), whose pose
            # pybullet reports: constant, read once
            local = self.p.getDynamicsInfo(body, -1)
            inertial = _matrix(local[3], local[4])
            friction = float(comp.friction) if comp.friction else 0.3
            # Bullet multiplies the two bodies' coefficients: sqrt makes two equal parts meet with the model's value
            self.p.changeDynamics(body, -1, collisionMargin=self.margin, lateralFriction=math.sqrt(friction),
                                  activationState=pybullet.ACTIVATION_STATE_ENABLE_SLEEPING
                                  if phys["sleeping"] else pybullet.ACTIVATION_STATE_DISABLE_SLEEPING)
            self.states[comp.name] = PartState(comp.name, body, 0.0 if fixed else float(comp.mass), mp.com,
                                              assembled, start, fixed, len(pieces), nominal, inertial)
            self._symmetry[comp.name] = symmetric_axis(pieces) or free_axis(comp, self.assembly)
        self._by_body = {s.body: s for s in self.states.values()}

    def _fed(self, pose: np.ndarray) -> np.ndarray:
        """A supply pose as the feeder delivers it: moved in the supply plane by up to
        +-``feeder.position`` (m) along x and y and turned about the vertical through the
        part's base frame by up to +-``feeder.angle`` (rad), uniform and seeded (a part
        resting on the flat supply can only be displaced in the plane)."""
        feeder = self.config.get("feeder") or {}
        dx = float(feeder.get("position", 0.0))
        da = float(feeder.get("angle", 0.0))
        if dx <= 0.0 and da <= 0.0:
            return pose
        out = pose.copy()
        out[:2, 3] += self.rng.uniform(-dx, dx, 2)
        out[:3, :3] = axis_angle_matrix(np.array([0.0, 0.0, 1.0]), float(self.rng.uniform(-da, da))) @ out[:3, :3]
        return out

    def _tool_model(self) -> Any:
        """The jaw gripper on the flange: the tasks' gripper (a screw driver is a tool it mounts)."""
        names = {t.tool for t in self.tasks if t.tool} | {n for t in self.tasks for n in t.tool_kinds}
        tools = [t for t in self.assembly.tools if str(t.kind) != "screw_driver"] or list(self.assembly.tools)
        for tool in tools:
            if tool.name in names or not names:
                return tool
        return tools[0] if tools else None

    def _build_arm(self) -> None:
        robot = self.config["robot"]
        tool = self._tool_model()
        tcp = float(tool.tcp.z) if tool is not None and tool.tcp is not None else 0.15
        self.tool_spec = GripperSpec(
            opening=float(tool.maxOpening) if tool is not None else 0.08, tcp=tcp,
            jaw_length=float(getattr(tool, "jawLength", 0.05)), jaw_width=float(getattr(tool, "jawWidth", 0.02)),
            jaw_thickness=float(getattr(tool, "jawThickness", 0.008)), mass=float(getattr(tool, "mass", 0.8)),
            grip_force=float(getattr(tool, "gripForce", 40.0)), pad_friction=float(getattr(tool, "padFriction", 1.0)),
            mount_angle=float(self.config["gripper"].get("mount_angle", 0.0)))
        self.tool = tool.name if tool is not None else ""
        urdf = self._dir / "arm.urdf"
        urdf.write_text(arm_urdf(Path(pybullet_data.getDataPath()) / robot["urdf"], self.tool_spec), encoding="utf-8")
        p = self.p
        self.arm = p.loadURDF(str(urdf), robot["base"], [0, 0, 0, 1], useFixedBase=True,
                              flags=pybullet.URDF_USE_INERTIA_FROM_FILE)
        self.joints: list[int] = []
        self.lower: list[float] = []
        self.upper: list[float] = []
        self.effort: list[float] = []
        self.link: dict[str, int] = {}
        self.finger: list[int] = []
        for j in range(p.getNumJoints(self.arm)):
            info = p.getJointInfo(self.arm, j)
            name, link = info[1].decode(), info[12].decode()
            self.link[link] = j
            if info[2] == pybullet.JOINT_REVOLUTE:
                self.joints.append(j)
                self.lower.append(info[8])
                self.upper.append(info[9])
                self.effort.append(info[10])
            if name in FINGER_JOINTS:
                self.finger.append(j)
            if name == SENSOR_JOINT:
                self.sensor = j
        for j in [-1, *range(p.getNumJoints(self.arm))]:
            p.changeDynamics(self.arm, j, collisionMargin=self.margin,
                             activationState=pybullet.ACTIVATION_STATE_DISABLE_SLEEPING)
        for j in self.finger:
            p.changeDynamics(self.arm, j, lateralFriction=math.sqrt(self.tool_spec.pad_friction))
        self.tcp_link = self.link[TCP_LINK]
        self.palm_link = self.link[PALM_LINK]
        self.rest = [float(x) for x in robot["rest_pose"]]
        self.ranges = [u - lo for lo, u in zip(self.lower, self.upper, strict=True)]
        self._effort = np.asarray(self.effort, float)
        for j, q in zip(self.joints, self.rest, strict=True):
            p.resetJointState(self.arm, j, q)  # set-up: the arm starts in its rest pose
        self.opening = self.tool_spec.opening
        for j in self.finger:
            p.resetJointState(self.arm, j, self.opening / 2)
        p.enableJointForceTorqueSensor(self.arm, self.sensor, True)
        self.kin = _Kinematics(urdf, robot["base"], self.tcp_link, self.joints)
        self.q_target = list(self.rest)
        #: the arm's joints are torque controlled (a force-controlled HybridMove, docs/simulation.md)
        self._torque = False
        self._force_integral = np.zeros(3)  # N, world: the integral term of the force law
        self._sp_from = np.zeros(3)  # the CoC set-point at the start of this control step (world, m)
        self._command_joints()
        self._fingers(self.opening / 2)
        self.closing = False
        self.gripper_closed = False
        self.grasp_constraint: int | None = None
        self.held: PartState | None = None
        #: height (m) of the task's part's top above the TCP at its planned grasp (None before a task)
        self.barrier_depth: float | None = None
        self._beam = False  # the light barrier's state (it switches with a hysteresis)
        self.held_local: np.ndarray | None = None
        #: the held (or just released) part's tip in the TCP frame, from where the jaws closed (None before a grasp)
        self.tip_local: np.ndarray | None = None
        self.setpoint = self.tcp_frame()
        self.motion = _Motion("hold", self.setpoint)
        # the outboard load of the sensor: gripper links (mass, COM in the palm frame)
        self._outboard = [j for j in range(p.getNumJoints(self.arm)) if j >= self.sensor]
        self._outboard_mass = [float(p.getDynamicsInfo(self.arm, j)[0]) for j in self._outboard]
        self._outboard_mass_array = np.asarray(self._outboard_mass)
        self._outboard_total = float(self._outboard_mass_array.sum())
        self._velocity: np.ndarray | None = None
        self._accel = np.zeros(3)
        self.located: Frame | None = None

    def _build_tools(self) -> None:
        """The screw driver the tasks name (``highlap_mde/sim/tools.py``), standing in its
        tool station, and a nut for each thread of a Screwing task (``thread.py``)."""
        self.driver: ScrewDriver | None = None
        self.change: ToolChange | None = None
        self._change_started = False
        names = {n for t in self.tasks for n, k in t.tool_kinds.items() if k == "screw_driver"}
        for tool in self.assembly.tools:
            if str(tool.kind) == "screw_driver" and tool.name in names:
                spec = DriverSpec.from_tool(tool, self.tool_spec.jaw_length)
                down = np.diag([1.0, -1.0, -1.0, 1.0])  # z down, as the tasks' TCP frames
                self.driver = ScrewDriver(self.p, spec, self._dir, self.config.get("tool_station") or {}, down,
                                          self.margin, float(self.config["table"]["top"]))
                com = np.array([0.0, 0.0, spec.collar_length + spec.body_length / 2])
                local = self.p.getDynamicsInfo(self.driver.body, -1)
                inertial = _matrix(local[3], local[4])
                self._driver_state = PartState(spec.name, self.driver.body, spec.mass, com, self.driver.dock,
                                               self.driver.dock, False, 3, self.driver.dock, inertial)
                self._by_body[self.driver.body] = self._driver_state
                break
        self.nuts = [Nut(self.p, th, self._dir, self.states[th.screw].body, self.states[th.hole].body,
                         self.states[th.hole].static) for th in self.threads
                     if th.screw in self.states and th.hole in self.states]

    def _settle(self, seconds: float, sleeping: bool) -> None:
        for _ in range(int(round(seconds / self.time_step))):
            self.p.stepSimulation()
        self._tick += 1
        self._filter = self._raw_wrench()
        if sleeping:
            # the table and the fixed parts never move: asleep, their pairs with resting parts drop out
            self.p.changeDynamics(self.table, -1, activationState=pybullet.ACTIVATION_STATE_SLEEP)
            self._sleep_resting()

    def _sleep_resting(self) -> None:
        """Put every part at rest (below 1 mm/s and 0.01 rad/s; the fixed ones always) to sleep, as
        Bullet does after 2 s below its far looser threshold (0.22 m/s): a sleeping part costs nothing
        until a contact wakes it, and Bullet keeps it awake while anything awake touches its island.
        Done after the set-up settles and when a task begins (the last task's part released, the
        gripper gone): otherwise the product the last task touched stayed awake for 2 s more, at
        6-9 ms per physics step once it is nearly built (docs/simulation.md, Speed)."""
        for s in self.states.values():
            if s is self.held:
                continue
            lin, ang = self.p.getBaseVelocity(s.body)
            if s.static or (np.linalg.norm(lin) < 1e-3 and np.linalg.norm(ang) < 1e-2):
                self.p.changeDynamics(s.body, -1, activationState=pybullet.ACTIVATION_STATE_SLEEP)

    def _fuse(self, names: Sequence[str]) -> None:
        """Fuse parts seated in the product to it (``physics.fuse_seated``, an option: docs/simulation.md,
        Speed): each named part that is movable and not held gets a fixed constraint to the fixed
        component at the relative pose it has now (nothing is moved), limited to
        ``physics.fuse_max_force``, and no collision with the fixed parts and the parts fused before it,
        so their contacts leave the solver; its contacts with the arm and with parts not fused yet stay."""
        anchor = next((s for s in self.states.values() if s.static), None)
        if anchor is None:
            return
        limit = float(self.config["physics"].get("fuse_max_force", 1000.0))
        for name in names:
            s = self.states.get(name)
            if s is None or s.static or s is self.held or name in self.fused:
                continue
            a_pos, a_orn = self.p.getBasePositionAndOrientation(anchor.body)
            c_pos, c_orn = self.p.getBasePositionAndOrientation(s.body)
            # constraint frames are relative to the two bodies' centres of mass (their inertial frames)
            pos, orn = _pq(np.linalg.inv(_matrix(a_pos, a_orn)) @ _matrix(c_pos, c_orn))
            cid = self.p.createConstraint(anchor.body, -1, s.body, -1, pybullet.JOINT_FIXED, [0, 0, 0],
                                          pos, [0, 0, 0], orn, [0, 0, 0, 1])
            self.p.changeConstraint(cid, maxForce=limit)
            for other in self.states.values():
                if other is not s and (other.static or other.name in self.fused):
                    self.p.setCollisionFilterPair(s.body, other.body, -1, -1, 0)
            self.fused[name] = cid

    def close(self) -> None:
        """Disconnect and remove the generated URDF files."""
        self.kin.close()
        try:
            self.p.disconnect()
        except pybullet.error:
            pass
        self._remove_dir()

    def __enter__(self) -> Workcell:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ state
    def part_pose(self, name: str) -> np.ndarray:
        """The world pose (4x4) of the base frame of part ``name``, as simulated."""
        return self._body_pose(self.states[name])

    def _body_pose(self, s: PartState) -> np.ndarray:
        pos, orn = self.p.getBasePositionAndOrientation(s.body)
        # pybullet reports the inertial frame; the URDF's inertial frame has the base frame's axes
        return _matrix(pos, orn) @ s.inertial_inverse

    def part_error(self, name: str, reference: str = "assembled") -> tuple[float, float]:
        """Position (m) and angle (rad) of part ``name`` from its ``assembled`` (or
        ``start``) pose."""
        s = self.states[name]
        ref = s.assembled if reference == "assembled" else s.start
        M = self._compared_pose(name, ref)
        d = float(np.linalg.norm(M[:3, 3] - ref[:3, 3]))
        R = ref[:3, :3].T @ M[:3, :3]
        angle = math.acos(max(-1.0, min(1.0, (np.trace(R) - 1.0) / 2.0)))
        return d, angle

    def _compared_pose(self, name: str, reference: np.ndarray) -> np.ndarray:
        """The pose of part ``name`` as it is compared with ``reference``: a part symmetric
        about an axis (all its pieces cylinders on it, ``symmetry.py``) turned back about
        it, as its turn there is not seen (a screw driven home), and so is a part that the
        model's relations leave free to turn about an axis (a crank in its bore)."""
        M = self.part_pose(name)
        axis = self._symmetry.get(name)
        return M if axis is None else untwisted(M, reference, *axis)

    def parts(self) -> list[PartPose]:
        """Every part now, in model order: its pose (a symmetric part's turned back about its
        axis toward the assembled pose, :meth:`_compared_pose`), assembled pose and supply
        pose (None for a part that starts in place), base frames in the world frame."""
        supply = supply_poses(self.assembly, self.tasks)
        return [PartPose(n, matrix_frame(self._compared_pose(n, s.assembled)), matrix_frame(s.assembled),
                         matrix_frame(supply[n]) if n in supply and not s.static else None)
                for n, s in self.states.items()]

    def _gripper_tcp(self) -> np.ndarray:
        """The jaw gripper's TCP (the finger tips), world."""
        st = self.p.getLinkState(self.arm, self.tcp_link, computeForwardKinematics=True)
        return _matrix(st[4], st[5])

    def tcp_frame(self) -> Frame:
        """The TCP pose in use now (world; computed once per control step): the gripper's, or the
        mounted tool's (the gripper's times ``tool_offset``)."""
        cached = self._tcp_cache
        if cached is not None and cached[0] == self._tick:
            return cached[1]
        M = self._gripper_tcp()
        tcp = matrix_frame(M if self.tool_offset is None else M @ self.tool_offset)
        self._tcp_cache = (self._tick, tcp)
        return tcp

    def _gripper_target(self, target: Frame) -> Frame:
        """The gripper TCP pose that puts the TCP in use at ``target``."""
        if self.tool_offset is None:
            return target
        return matrix_frame(frame_matrix(target) @ np.linalg.inv(self.tool_offset))

    def contact_count(self) -> int:
        return len(self.p.getContactPoints())

    def statistics(self) -> dict[str, float]:
        """Simulated time (s), wall time in :meth:`step` (s) and in its ``stepSimulation``
        calls alone (s), the real-time factor, the mean and largest contact counts sampled
        (once a second), and the deepest contact (m, negative)."""
        samples = self.contact_samples or [self.contact_count()]
        return {"sim_time": self.time, "wall_time": self.wall, "physics_time": self.physics_wall,
                "real_time_factor": self.time / self.wall if self.wall > 0 else 0.0,
                "mean_contacts": float(np.mean(samples)), "max_contacts": float(max(samples)),
                "deepest_contact": self.deepest}

    def render(self, width: int | None = None, height: int | None = None) -> np.ndarray:
        """An RGB image (height x width x 3, uint8) from the workcell's camera (TinyRenderer, headless)."""
        cam = self.config["camera"]
        w, h = int(width or cam["width"]), int(height or cam["height"])
        view = self.p.computeViewMatrix(cam["eye"], cam["target"], cam["up"])
        proj = self.p.computeProjectionMatrixFOV(float(cam["fov"]), w / h, 0.05, 5.0)
        img = self.p.getCameraImage(w, h, view, proj, renderer=pybullet.ER_TINY_RENDERER)
        return np.asarray(img[2], dtype=np.uint8).reshape(h, w, 4)[:, :, :3]

    # ------------------------------------------------------------------ Robot
    @property
    def dt(self) -> float:
        return self.time_step * self.substeps

    def begin_task(self, task: TaskSpec) -> None:
        self._readings = None
        if self.running and self.task is not None and self.config["physics"].get("fuse_seated", False):
            self._fuse(self.task.active)  # the last task's part, seated and released
        if self.config["physics"]["sleeping"] and self.running:
            self._sleep_resting()
        self.running = True
        self.task = task
        self.geometry = TaskGeometry(task)
        self.force_limit = self.geometry.param("force_limit")
        self.located = None
        self.tip_local = None
        if self.held is None:
            self._beam = False
        if task.tool and (self.driver is None or task.tool != self.driver.spec.name):
            self.tool = task.tool  # a driver is on the flange only once ChangeTool has mounted it
        if self.held is None and task.active:
            self.opening = self._preshape(task)
            if not self.closing:
                self._fingers(self.opening / 2)

    def _preshape(self, task: TaskSpec) -> float:
        """The jaw opening for the task's part: its width across the jaws at the grasp, plus margins."""
        grasp = task.frames.get("grasp")
        comps = {c.name: c for c in self.assembly.components}
        name = task.active[0]
        if grasp is None or name not in comps or name not in self.states:
            return self.tool_spec.opening
        mesh = component_mesh(comps[name], world=False)
        G = frame_matrix(grasp)
        pts = (np.linalg.inv(G) @ self.states[name].start @ np.c_[mesh.vertices, np.ones(len(mesh.vertices))].T)[:3]
        width = 2.0 * float(np.max(np.abs(pts[1])))
        # the light barrier lies where the part's top is at the planned grasp (TCP z points into
        # the part), so that Table II's 'interrupt' ends the move to the grasp there, not when
        # the part first passes the finger tips
        self.barrier_depth = max(0.0, -float(np.min(pts[2])))
        return min(self.tool_spec.opening, width + 2.0 * float(self.config["gripper"]["open_margin"]))

    def read(self) -> Readings:
        """The readings of this control step (computed once; a command that changes what they
        report, such as a refusal, computes them anew)."""
        if self._readings is None:
            self._readings = self._read()
        return self._readings

    def _read(self) -> Readings:
        force, torque = self.contact_wrench()
        destroy = bool(np.linalg.norm(force) > self.force_limit)
        tcp = self.tcp_frame()
        tip = None
        if self.tip_local is not None:
            t = frame_matrix(tcp) @ self.tip_local
            tip = (float(t[0, 3]), float(t[1, 3]), float(t[2, 3]))
        closed = self.gripper_closed
        if self.driver is not None and self.driver.mounted:
            # the mounted driver: Ig is its spindle running, Ep a part on (or at) its bit
            closed = self.driver.running
            between = self.driver.bit_hold is not None or self.driver.sensed({self.arm}) is not None
        else:
            between = self.part_between_jaws()
        return Readings(time=round(self.time, 9), tcp=tcp, gripper_closed=closed,
                        force=(float(force[0]), float(force[1]), float(force[2])),
                        torque=(float(torque[0]), float(torque[1]), float(torque[2])),
                        part_between_jaws=between, part_tip=tip, part_pose=self.located,
                        emergency=False, destroy=destroy, tool=self.tool, fault=self.fault)

    def move(self, target: Frame, speed: float) -> None:
        self._readings = None
        self._start_motion(_Motion("move", target, speed))

    def hybrid_move(self, target: Frame, speed: float, centre_of_compliance: Frame,
                    compliance_frame: Frame, free_axes: tuple[str, ...], wrench: tuple[float, ...]) -> None:
        self._readings = None
        self._start_motion(_Motion("hybrid", target, speed, centre_of_compliance, compliance_frame,
                                   tuple(free_axes), tuple(wrench)))

    def _start_motion(self, motion: _Motion) -> None:
        self.fault = ""
        reached = self._reachable(motion.target)
        if reached is not None:
            self.fault = reached
            self.motion = _Motion("hold", self.setpoint)
            return
        self.setpoint = self._start_setpoint()
        self.motion = motion

    def _start_setpoint(self) -> Frame:
        """Where a motion (or a hold) starts: bumpless transfer. In free space from the
        last set-point (the servo's small tracking error is kept, nothing jumps); in contact
        (|F| above ``control.contact_threshold``) from the measured TCP, so that the preload the
        last motion pressed into the contact (its set-point ran on past the contact while the
        stop condition was detected) is released instead of being pushed on by the next one
        (the Alignment's guarded moves need it for Moves too; the clearance sweep of
        bench/sim_truth.py lets more offsets in with it, docs/simulation.md)."""
        if self.motion.kind == "idle":
            return self.tcp_frame()
        force, _ = self.contact_wrench()
        if float(np.linalg.norm(force)) > float(self.config["control"].get("contact_threshold", math.inf)):
            here = self.tcp_frame()
            self.q_target = self._q()
            self._command_joints()
            return here
        return self.setpoint

    def operate_tool(self, on: bool) -> None:
        self._readings = None
        self.setpoint = self._start_setpoint()
        self.motion = _Motion("hold", self.setpoint)
        if self.driver is not None and self.driver.mounted:
            self.driver.motor(on)
            return
        if on:
            self.closing = True
            self._fingers(0.0)
        else:
            self.closing = False
            stroke = self._release_opening()
            self._release()
            self.opening = stroke
            self._fingers(self.opening / 2)

    def _release_opening(self) -> float:
        """The jaw opening of a release: where the pads hold a task's part, plus
        ``gripper.release_margin`` on each side (never beyond the opening now). Opening to the
        preshape instead swings the fingers out by up to ``maxOpening`` beside the part just
        placed, into its assembled neighbours (Cranfield: a finger releasing the Pendulum shoved
        the SpacingPiece and the plate under it 1-2 mm)."""
        margin = self.config["gripper"].get("release_margin")
        held = self.held
        if margin is None or held is None or self.states.get(held.name) is not held:
            return self.opening
        q = [self.p.getJointState(self.arm, j)[0] for j in self.finger]
        return min(self.opening, 2.0 * (max(q) + float(margin)))

    def change_tool(self, tool: str) -> None:
        self._readings = None
        known = {t.name for t in self.assembly.tools}
        if tool not in known:
            self.fault = f"no tool {tool!r} in the workcell"
            return
        d = self.driver
        if d is not None and (tool == d.spec.name) != d.mounted:
            # mount the driver from its station, or put it back
            # back to the commanded TCP pose (not the measured one, which lags it): the next
            # primitive starts where the program left the TCP
            sp = frame_matrix(self.setpoint)
            self.change = ToolChange(tool, not d.mounted, d, frame_matrix(self._gripper_target(self.setpoint)), sp,
                                     self.tool_spec.jaw_length, float(self.config["gripper"]["open_margin"]))
            self._change_started = False
            return
        self.tool = tool

    def _tool_change(self) -> None:
        """One control step of the tool change under way (``tools.ToolChange``)."""
        c = self.change
        d = self.driver
        assert c is not None and d is not None
        s = c.step
        done = False
        q = [self.p.getJointState(self.arm, j)[0] for j in self.finger]
        if s.kind == "move":
            if not self._change_started:
                assert s.target is not None
                target = s.target @ self.tool_offset if s.gripper and self.tool_offset is not None else s.target
                self._start_motion(_Motion("move", matrix_frame(target), s.speed))
                if self.fault:
                    self.change = None
                    return
            else:
                m = self.motion
                done = self.setpoint.distance(m.target) < 1e-9 and self.tcp_frame().distance(m.target) < 5e-4
        elif s.kind == "open":
            if not self._change_started:
                self.opening = c.opening
                self.closing = False
                self._fingers(c.opening / 2)
            done = min(q) >= c.opening / 2 - 1e-4
        elif s.kind == "close":
            if not self._change_started:
                self.motion = _Motion("hold", self.setpoint)
                self.closing = True
                self.gripper_closed = False
                self._fingers(0.0)
            done = self.held is self._driver_state
            if not done and self.gripper_closed:
                self.fault = f"tool change: {d.spec.name} is not between the jaws"
                self.change = None
                return
        elif s.kind == "offset":
            G = self._gripper_tcp()
            offset = np.eye(4)  # the driver is round: its TCP keeps the gripper's axes, at the bit's tip
            offset[:3, 3] = G[:3, :3].T @ (d.tip_pose()[:3, 3] - G[:3, 3])
            self.tool_offset = offset
            self._tcp_cache = None  # the TCP in use changed within this control step
            self.setpoint = self.tcp_frame()
            d.mounted = True
            done = True
        elif s.kind == "release":
            if not self._change_started:
                self.motion = _Motion("hold", self.setpoint)
                self.closing = False
                self._release()
                d.mounted = False
                self.tool_offset = None
                self._tcp_cache = None
                self.setpoint = self.tcp_frame()
                self.motion = _Motion("hold", self.setpoint)
                self._fingers(c.opening / 2)
            done = min(q) >= c.opening / 2 - 1e-4
        else:  # done
            self.tool = c.tool
            self.change = None
            self.motion = _Motion("hold", self.setpoint)
            return
        self._change_started = not done
        if done:
            c.index += 1

    def locate_object(self, name: str) -> Frame | None:
        """The camera's measurement of part ``name``'s base frame (world), with the
        configured Gaussian noise; None when it is outside the image or occluded.

        A part lying on a support (not held) is measured as a camera calibrated to the
        supply plane measures it: its position in the horizontal plane and its turn about
        the vertical, with the noise in that plane and about the vertical; its height and
        tilt are those of the plane it rests on (a part at rest there can only have moved
        in the plane). A held part is measured in 3-D (noise along every axis)."""
        self._readings = None
        self.motion = _Motion("hold", self.setpoint)
        if name not in self.states:
            return None
        cam = self.config["camera"]
        M = self.part_pose(name)
        s = self.states[name]
        centre = M @ np.r_[s.com_local, 1.0]
        if not self._in_view(centre[:3]):
            return None
        if not self._visible(s, centre[:3]):
            return None
        noisy = M.copy()
        planar = self.held is not s  # at rest on a support: measured in the horizontal plane
        axes = 2 if planar else 3
        noisy[:axes, 3] += self.rng.normal(0.0, float(cam["noise_position"]), axes)
        axis = np.array([0.0, 0.0, 1.0]) if planar else self.rng.normal(0.0, 1.0, 3)
        angle = self.rng.normal(0.0, float(cam["noise_angle"]))
        if np.linalg.norm(axis) > 0 and angle != 0.0:
            noisy[:3, :3] = axis_angle_matrix(axis / np.linalg.norm(axis), angle) @ noisy[:3, :3]
        measured = matrix_frame(noisy)
        self.located = self._holding_tcp(name, noisy)
        return measured

    def _visible(self, s: PartState, centre: np.ndarray) -> bool:
        """Whether the camera sees part ``s``: the ray from the
        camera to its centre of mass, or to one of the corners of its bounding box pulled
        a quarter of the way toward that centre, first hits the part (a held part is seen
        past the jaws that hide its centre)."""
        eye = list(self.config["camera"]["eye"])
        hit = self.p.rayTest(eye, centre.tolist())[0]
        if hit[0] in (-1, s.body):
            return True
        lo, hi = self.p.getAABB(s.body)
        corners = [np.array([x, y, z]) for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
        targets = [(0.75 * c + 0.25 * centre).tolist() for c in corners]
        return any(h[0] == s.body for h in self.p.rayTestBatch([eye] * len(targets), targets))

    def _holding_tcp(self, name: str, pose: np.ndarray) -> Frame | None:
        """The TCP pose that holds part ``name`` at ``pose`` with the current task's grasp."""
        if self.task is None or "grasp" not in self.task.frames or name not in self.task.active:
            return matrix_frame(pose)
        rel = np.linalg.inv(self.states[name].nominal) @ frame_matrix(self.task.frames["grasp"])
        return matrix_frame(pose @ rel)

    def _in_view(self, point: np.ndarray) -> bool:
        cam = self.config["camera"]
        eye, target, up = (np.asarray(cam[k], float) for k in ("eye", "target", "up"))
        fwd = target - eye
        fwd /= np.linalg.norm(fwd)
        right = np.cross(fwd, up)
        right /= np.linalg.norm(right)
        true_up = np.cross(right, fwd)
        d = point - eye
        z = float(d @ fwd)
        if z <= 0.0:
            return False
        t = math.tan(math.radians(float(cam["fov"])) / 2.0)
        aspect = float(cam["width"]) / float(cam["height"])
        return abs(float(d @ true_up)) <= z * t and abs(float(d @ right)) <= z * t * aspect

    def step(self) -> None:
        started = time.perf_counter()
        if self.change is not None:
            self._tool_change()
        self._servo_mode()
        sp_from = self._coc_setpoint() if self._torque else None
        self._control()
        physics = 0.0
        for k in range(self.substeps):
            if self._torque and sp_from is not None:
                self._impedance(sp_from, (k + 1) / self.substeps)
            t0 = time.perf_counter()
            self.p.stepSimulation()
            physics += time.perf_counter() - t0
            self._sense()
        self.physics_wall += physics
        self._tick += 1
        self._readings = None
        self.time += self.dt
        self.steps += 1
        self._grasp_check()
        if self.driver is not None:
            self.driver.update({s.body for s in self.states.values() if not s.static}, {self.arm})
        for nut in self.nuts:
            nut.engage()
        self.wall += time.perf_counter() - started
        if self.steps % 5 == 0:  # every 20 ms: the deepest contact
            self._deepest_contact()
        if self.steps % 250 == 1:  # every second: the contact count (all of them: 4-6 ms for 1,500)
            self.contact_samples.append(self.contact_count())

    def _deepest_contact(self) -> None:
        """The deepest contact of every moving body (the arm and any part with a velocity):
        two bodies at rest (asleep, or fixed) cannot deepen their contact, and a moving body
        reports its contacts with them; one getContactPoints over all ~1,500 resting points
        cost 4-6 ms, more than the physics step."""
        bodies = [self.arm]
        for s in self.states.values():
            lin, ang = self.p.getBaseVelocity(s.body)
            if any(lin) or any(ang):
                bodies.append(s.body)
        for body in bodies:
            points = self.p.getContactPoints(bodyA=body)
            if points:
                self.deepest = min(self.deepest, min(c[8] for c in points))

    # ------------------------------------------------------------------ sensing
    def _raw_wrench(self) -> np.ndarray:
        return np.asarray(self.p.getJointState(self.arm, self.sensor)[2], float)

    def _sense(self) -> None:
        raw = self._raw_wrench()
        self._filter = self._filter + self._alpha * (raw - self._filter)
        st = self.p.getLinkState(self.arm, self.palm_link, computeLinkVelocity=True)
        v = np.asarray(st[6], float)
        if self._velocity is not None:
            a = (v - self._velocity) / self.time_step
            self._accel = self._accel + self._alpha * (a - self._accel)
        self._velocity = v

    def _load(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The gravity and inertial load (force, moment about the sensor joint) that the
        gripper links and the held part put on the sensor, from their masses, centres of
        mass and the measured acceleration (world), and where the sensor joint is."""
        states = self.p.getLinkStates(self.arm, self._outboard)
        sensor_pos = np.asarray(states[0][4], float)  # the palm's link frame is the sensor joint's frame
        g = np.array([0.0, 0.0, -GRAVITY]) - self._accel
        # every load is its mass times g at its centre of mass: one resultant at their common centre
        mass = self._outboard_total
        first = np.asarray([st[0] for st in states], float).T @ self._outboard_mass_array
        if self.held is not None and self.held_local is not None:
            tcp = self._gripper_tcp()
            com = (tcp @ self.held_local @ np.r_[self.held.com_local, 1.0])[:3]
            first = first + self.held.mass * com
            mass += self.held.mass
        force = mass * g
        return force, _cross(first - mass * sensor_pos, g), sensor_pos

    def contact_wrench(self) -> tuple[np.ndarray, np.ndarray]:
        """The filtered contact wrench on the gripper and the held part (world, N and
        N m about the TCP): the sensor reading less the modelled load (once per control step)."""
        cached = self._wrench_cache
        if cached is not None and cached[0] == self._tick:
            return cached[1], cached[2]
        load_f, load_m, sensor_pos = self._load()
        # the joint reports what the flange exerts on the gripper: contact + load + that = 0 at rest
        f = -self._filter[:3] - load_f
        m_sensor = -self._filter[3:] - load_m
        tcp = np.asarray(self.tcp_frame().position)
        m_tcp = m_sensor + _cross(sensor_pos - tcp, f)
        self._wrench_cache = (self._tick, f, m_tcp)
        return f, m_tcp

    def part_between_jaws(self) -> bool:
        """The light barrier: a ray between the pads, ``light_barrier_height`` below the top of
        the task's part at its planned grasp (just above the finger tips before a task names
        a part), is interrupted by a part. Like a real through-beam sensor it switches with a
        hysteresis: once interrupted it reads clear only when the ray
        ``light_barrier_hysteresis`` nearer the finger tips is clear as well (a part resting
        with its top right at the beam, where the move to the grasp stopped it, does not
        flicker)."""
        ls = self.p.getLinkStates(self.arm, self.finger)
        grip = self.config["gripper"]
        up = float(grip["light_barrier_height"])
        tcp = self._gripper_tcp()
        z = tcp[:3, 2]
        a = np.asarray(ls[0][4], float)
        b = np.asarray(ls[1][4], float)
        # finger link frames sit on the pads' inner faces at the palm; tips are jaw_length along z
        if self.barrier_depth is None:
            level = a + z * (self.tool_spec.jaw_length - up)
        else:
            level = tcp[:3, 3] - z * max(0.0, self.barrier_depth - up)
        a = a + z * float((level - a) @ z)
        b = b + z * float((level - b) @ z)
        # the beam is cast twice: between the pads' faces, and from 2 mm behind them inside the
        # fingers. Bullet's ray test reports no hit for a ray that starts inside a shape or ends
        # on its surface, so the first alone read clear at random once the jaws had pressed the
        # pads onto the part (a piece of it lay wholly inside the part); the second alone missed
        # a part in the open jaws of the Alignment's gripper (its first hit is the finger)
        across = b - a
        gap = float(np.linalg.norm(across))
        u = across / gap if gap > 1e-6 else tcp[:3, 1]
        recess = _BEAM_RECESS * min(1.0, 0.5 * self.tool_spec.jaw_thickness / _BEAM_RECESS)
        beams = [(a, b), (a - u * recess, b + u * recess)]
        levels = [np.zeros(3)]
        if self._beam:
            levels.append(z * float(grip.get("light_barrier_hysteresis", 0.0)))
        # each beam as a chain of short rays: Bullet's ray test misses a convex hull now and then
        # when a ray of a few centimetres crosses it (measured with the jaws open)
        # The rays are cast group by group (a beam at a level), ending at the first group with a hit,
        # and not at all when nothing but the arm has its bounding box in the box of every ray: a ray
        # only meets a shape whose box it crosses (Bullet's broadphase, which getOverlappingObjects
        # asks), so the reading is the one the whole batch gives (80-160 rays with open jaws, 0.4 ms)
        corners = np.array([p + h for a, b in beams for p in (a, b) for h in levels])
        overlapping = self.p.getOverlappingObjects(corners.min(axis=0).tolist(), corners.max(axis=0).tolist())
        self._beam = False
        if not any(body != self.arm for body, _ in overlapping or ()):
            return self._beam
        for a, b in beams:
            n = max(1, int(math.ceil(float(np.linalg.norm(b - a)) / _RAY_PIECE)))
            cuts = a + np.outer(np.arange(n + 1) / n, b - a)
            for h in levels:
                hits = self.p.rayTestBatch((cuts[:-1] + h).tolist(), (cuts[1:] + h).tolist())
                if any(hit[0] not in (-1, self.arm) for hit in hits):
                    self._beam = True
                    return self._beam
        return self._beam

    # ------------------------------------------------------------------ gripper
    def _fingers(self, position: float) -> None:
        speed = float(self.config["gripper"]["close_speed"])
        for j in self.finger:
            self.p.setJointMotorControl2(self.arm, j, pybullet.POSITION_CONTROL, targetPosition=position,
                                         force=self.tool_spec.grip_force, maxVelocity=speed)

    def _pad_contacts(self) -> dict[int, list[float]]:
        """Normal force (N) of each finger's contacts per touched body."""
        out: dict[int, list[float]] = {}
        for k, j in enumerate(self.finger):
            for c in self.p.getContactPoints(bodyA=self.arm, linkIndexA=j):
                if c[2] != self.arm:
                    out.setdefault(c[2], [0.0, 0.0])[k] += c[9]
        return out

    def _grasp_check(self) -> None:
        if self.closing and not self.gripper_closed:
            pads = self._pad_contacts()
            for body, (left, right) in pads.items():
                part = self._by_body.get(body)
                if part is not None and not part.static and min(left, right) >= 0.5 * self.tool_spec.grip_force:
                    self._hold(part)
                    self.gripper_closed = True
                    return
            q = [self.p.getJointState(self.arm, j)[0] for j in self.finger]
            if max(q) <= 1e-4:  # closed on nothing
                self.gripper_closed = True
        elif not self.closing and self.gripper_closed:
            q = [self.p.getJointState(self.arm, j)[0] for j in self.finger]
            if min(q) >= self.opening / 2 - 1e-4:
                self.gripper_closed = False

    def _hold(self, part: PartState) -> None:
        """Both pads press on ``part``: hold it (a fixed constraint at the pose it has
        now, its force limited to what the pads' friction holds, or friction alone)."""
        self.held = part
        tcp = self._gripper_tcp()
        self.held_local = np.linalg.inv(tcp) @ self._body_pose(part)
        # the tip of a part the task grasps (not of a tool the gripper mounts)
        self.tip_local = None if self.states.get(part.name) is not part else self._measured_tip(tcp)
        if self.config["gripper"]["grasp"] != "constraint":
            return
        # constraint frames are relative to the centres of mass of the palm and of the part
        palm = self.p.getLinkState(self.arm, self.palm_link)
        com_pos, com_orn = self.p.getBasePositionAndOrientation(part.body)
        pos, orn = _pq(np.linalg.inv(_matrix(palm[0], palm[1])) @ _matrix(com_pos, com_orn))
        cid = self.p.createConstraint(self.arm, self.palm_link, part.body, -1, pybullet.JOINT_FIXED, [0, 0, 0],
                                      pos, [0, 0, 0], orn, [0, 0, 0, 1])
        friction = math.sqrt(self.tool_spec.pad_friction) * math.sqrt(self._friction(part))
        self.p.changeConstraint(cid, maxForce=2.0 * friction * self.tool_spec.grip_force)
        self.grasp_constraint = cid

    def _measured_tip(self, tcp: np.ndarray) -> np.ndarray | None:
        """The tip of the part just grasped in the TCP frame, as the controller knows it: the
        part lies where the task (or LocateObject) expects it, so its tip is at
        ``G · tip`` with G the TCP pose planned to hold it; the jaws closed at ``tcp``
        (joint encoders), which may differ from G along the approach (the light barrier
        ends the move to the grasp early or late). Without it the executor would take the
        tip at its planned offset from the TCP and push a part that is already seated."""
        task = self.task
        if task is None:
            return None
        expected = self.located if self.located is not None else task.frames.get("grasp")
        if expected is None:
            return None
        return np.linalg.inv(tcp) @ frame_matrix(expected) @ frame_matrix(task.tip)

    def _friction(self, part: PartState) -> float:
        comp = next((c for c in self.assembly.components if c.name == part.name), None)
        if comp is None:  # a tool the gripper mounts (its collar: steel, 0.5)
            return 0.5
        return float(comp.friction) if comp.friction else 0.3

    def _release(self) -> None:
        if self.grasp_constraint is not None:
            self.p.removeConstraint(self.grasp_constraint)
            self.grasp_constraint = None
        self.held = None
        self.held_local = None

    # ------------------------------------------------------------------ control
    def _reachable(self, target: Frame) -> str | None:
        """None when the arm reaches ``target`` within its joint limits, else why not."""
        tol = float(self.config["control"]["reach_tolerance"])
        err = math.inf
        gripper = self._gripper_target(target)
        for seed in (self._q(), self.rest):  # from where the arm is, else from its rest pose
            q = self.kin.ik(gripper, seed, self.lower, self.upper, self.ranges, self.rest, self.opening / 2)
            err = min(err, self._ik_error(target, q))
            if err <= tol:
                break
        if err > tol:
            return (f"limit: the TCP target ({target.x:.3f}, {target.y:.3f}, {target.z:.3f}) m is out of the arm's "
                    f"reach within its joint limits (IK misses it by {err * 1000:.1f} mm)")
        return None

    def _q(self) -> list[float]:
        return [float(st[0]) for st in self.p.getJointStates(self.arm, self.joints)]

    def _ik(self, target: Frame, seed: list[float] | None = None, rounds: int = 8, iterations: int = 100) -> list[float]:
        return self.kin.ik(self._gripper_target(target), seed if seed is not None else self._q(), self.lower, self.upper, self.ranges,
                           self.rest, self.opening / 2, rounds=rounds, nullspace=seed is None, iterations=iterations)

    def _ik_error(self, target: Frame, q: list[float]) -> float:
        """TCP position error (m) of joint angles ``q`` against ``target``."""
        M = self.kin.tcp(q)
        if self.tool_offset is not None:
            M = M @ self.tool_offset
        R = frame_matrix(target)[:3, :3].T @ M[:3, :3]
        angle = math.acos(max(-1.0, min(1.0, (float(np.trace(R)) - 1.0) / 2.0)))
        # an orientation error counts as the displacement it causes 0.1 m from the TCP
        return float(np.linalg.norm(M[:3, 3] - np.asarray(target.position))) + 0.1 * angle

    def _command_joints(self) -> None:
        if self._torque:
            return  # the joints follow the impedance law's torques (_impedance)
        self.p.setJointMotorControlArray(self.arm, self.joints, pybullet.POSITION_CONTROL,
                                         targetPositions=self.q_target, forces=self.effort)

    def _control(self) -> None:
        m = self.motion
        if m.kind in ("idle", "hold") or self.fault:
            return
        ctl = self.config["control"]
        sp = self.setpoint
        step = max(m.speed, 1e-9) * self.dt
        if m.kind == "move":
            remaining = sp.distance(m.target)
            ang = sp.angle(m.target)
            frac = 1.0
            if remaining > 0.0:
                frac = min(frac, step / remaining)
            if ang > 0.0:
                frac = min(frac, float(ctl["angular_speed"]) * self.dt / ang)
            sp = sp.interpolate(m.target, frac)
        else:
            sp = self._hybrid(sp, m, step)
            if self._torque:
                sp = self._track_free_axes(sp, m)
        # one control step away from the last solution: damped least squares converges in a few iterations
        q = self._ik(sp, seed=self.q_target, rounds=2, iterations=100)
        if self.steps % 5 == 0 and self._ik_error(sp, q) > float(ctl["reach_tolerance"]):
            self.fault = f"limit: the TCP path left the arm's reach at ({sp.x:.3f}, {sp.y:.3f}, {sp.z:.3f}) m"
            self.motion = _Motion("hold", self.setpoint)
            return
        self.setpoint = sp
        self.q_target = q
        self._command_joints()

    def _hybrid(self, sp: Frame, m: _Motion, step: float) -> Frame:
        """One control step of the hybrid law (docs/simulation.md): in the compliance
        frame, free translational axes move by force_gain x (wrench - applied force),
        the others toward the target at the commanded speed; free rotational axes turn
        about the centre of compliance by torque_gain x (torque - applied torque)."""
        ctl = self.config["control"]
        R = frame_matrix(m.cf)[:3, :3]
        force, torque = self.contact_wrench()
        coc_world = (frame_matrix(sp) @ frame_matrix(m.coc))[:3, 3]
        torque = torque + _cross(np.asarray(sp.position) - coc_world, force)  # about the CoC
        applied_f = R.T @ -force
        applied_t = R.T @ -torque
        wrench = list(m.wrench) + [0.0] * (6 - len(m.wrench))
        err = R.T @ (np.asarray(m.target.position) - np.asarray(sp.position))
        v = np.zeros(3)
        pos_axes = []
        for i, axis in enumerate(("tx", "ty", "tz")):
            if axis in m.free:
                limit = float(ctl["max_force_speed"])
                if wrench[i] != 0.0 and applied_f[i] * np.sign(wrench[i]) < 0.5 * abs(wrench[i]):
                    # not yet in contact along the axis: approach at the speed limit (a guarded approach)
                    v[i] = float(np.sign(wrench[i])) * limit
                else:
                    v[i] = float(ctl["force_gain"]) * (wrench[i] - applied_f[i])
                v[i] = max(-limit, min(limit, v[i])) * self.dt
            else:
                pos_axes.append(i)
        if pos_axes:
            e = np.zeros(3)
            e[pos_axes] = err[pos_axes]
            n = float(np.linalg.norm(e))
            if float(np.linalg.norm(force)) > float(ctl.get("contact_threshold", math.inf)):
                # in contact the position-controlled axes advance no faster than a guarded approach
                step = min(step, float(ctl["max_force_speed"]) * self.dt)
            d = e if n <= step else e * (step / n)
            # a position-controlled axis on its way to the target pushes with at most position_force_fraction
            # of the task's force limit: beyond it the set-point backs off by the force law (a peg jammed on
            # the rim is not pressed by the arm's stiffness until the grip slips or Sf fires)
            bound = float(ctl.get("position_force_fraction", math.inf)) * self.force_limit
            for i in pos_axes:
                if abs(float(err[i])) <= _HOLDING:
                    continue  # an axis that holds its position stays stiff (the clearance test holds the peg so)
                sign = 1.0 if d[i] > 0.0 else -1.0
                excess = applied_f[i] * sign - bound
                if excess > 0.0:
                    d[i] = -sign * min(float(ctl["max_force_speed"]), float(ctl["force_gain"]) * excess) * self.dt
            v += d
        new = sp.translated(tuple(R @ v))
        rot_free = [i for i, a in enumerate(("rx", "ry", "rz")) if a in m.free]
        if rot_free:
            w = np.zeros(3)
            for i in rot_free:
                w[i] = float(ctl["torque_gain"]) * (wrench[3 + i] - applied_t[i]) * self.dt
            w_world = R @ w
            angle = float(np.linalg.norm(w_world))
            if angle > 0.0:
                D = np.eye(4)
                D[:3, :3] = axis_angle_matrix(w_world / angle, min(angle, float(ctl["angular_speed"]) * self.dt))
                C = np.eye(4)
                C[:3, 3] = (frame_matrix(new) @ frame_matrix(m.coc))[:3, 3]
                new = matrix_frame(C @ D @ np.linalg.inv(C) @ frame_matrix(new))
        else:
            ang = new.angle(m.target)
            if ang > 0.0:
                new = new.with_position(new.position).interpolate(
                    m.target.with_position(new.position), min(1.0, float(ctl["angular_speed"]) * self.dt / ang))
        return new

    # ------------------------------------------------------------------ force control (joint torques)
    def _force_axes(self, m: _Motion) -> list[int]:
        """The free translational axes of ``m`` with a commanded force (indices into x, y, z of its
        compliance frame); none when ``m`` also frees a rotation (its rotational compliance is the
        admittance law's, tuned on the position servo: the Alignment's slides and the Screwing)."""
        if m.kind != "hybrid" or any(a in m.free for a in ("rx", "ry", "rz")):
            return []
        return [i for i, a in enumerate(("tx", "ty", "tz")) if a in m.free and i < len(m.wrench) and m.wrench[i] != 0.0]

    def _servo_mode(self) -> None:
        """Switch the arm's joints between the position servo and torque control: a HybridMove that
        commands a force along a free translational axis runs under the impedance law (``_impedance``)
        when ``control.force_law`` is ``impedance``; everything else on the position servo. Both
        switches are bumpless: into torque control the gravity compensation takes over the load the
        motors held; out of it the position servo starts where the arm is."""
        want = str(self.config["control"].get("force_law", "admittance")) == "impedance" \
            and bool(self._force_axes(self.motion)) and not self.fault
        if want == self._torque:
            return
        if want:
            # pybullet's joint motors must be switched off (zero force) before torques act alone
            self.p.setJointMotorControlArray(self.arm, self.joints, pybullet.VELOCITY_CONTROL,
                                             forces=[0.0] * len(self.joints))
            self._torque = True
            return
        self._torque = False
        self._force_integral = np.zeros(3)
        self.q_target = self._q()
        self._command_joints()
        self._tcp_cache = None
        here = self.tcp_frame()
        self.setpoint = here
        if self.motion.kind == "hold":
            self.motion = _Motion("hold", here)

    def _coc_setpoint(self) -> np.ndarray:
        """The set-point of the centre of compliance now (world, m)."""
        return (frame_matrix(self.setpoint) @ frame_matrix(self.motion.coc))[:3, 3]

    def _track_free_axes(self, sp: Frame, m: _Motion) -> Frame:
        """Under torque control the force-controlled axes (free, with a commanded force) have no
        position set-point: the set-point's centre of compliance follows the measured one along
        them (so that it is where the arm is when the position servo takes over again). A free
        axis without a force keeps the admittance law's set-point (``_hybrid``), held by the spring."""
        R = frame_matrix(m.cf)[:3, :3]
        free = np.zeros(3)
        free[self._force_axes(m)] = 1.0
        tcp = frame_matrix(self.tcp_frame())
        coc = frame_matrix(m.coc)
        c_meas = (tcp @ coc)[:3, 3]
        c_sp = (frame_matrix(sp) @ coc)[:3, 3]
        d = R @ (free * (R.T @ (c_meas - c_sp)))
        return sp.translated((float(d[0]), float(d[1]), float(d[2])))

    def _impedance(self, sp_from: np.ndarray, frac: float) -> None:
        """One physics step of the force-control law (docs/simulation.md): joint torques
        ``tau = g(q, q') + J_c^T F + J_r^T M - D_n q'`` with g the arm's gravity and Coriolis torques
        (``calculateInverseDynamics``), J_c the Jacobian of the centre of compliance c, and in
        the compliance frame R: along a force-controlled axis (free, with a commanded force w_i)
        ``F_i = w_i + I_i - D_f v_i``
        (``I_i`` the integral of ``force_integral_gain`` x the filtered force error) once the tool
        presses with at least half of ``w_i``, before that ``F_i = -D_a (v_i - v_approach)``
        (a guarded approach at ``max_force_speed``); along the other axes (a free one without a
        force among them: its set-point moves by the admittance law) a Cartesian spring and
        damper toward the set-point (interpolated across the control step), and about c
        a rotational one toward the set-point's orientation (which free rotational axes turn by
        the admittance law of ``_hybrid``)."""
        p = self.p
        ctl = self.config["control"]
        m = self.motion
        movable = self.joints + self.finger
        states = p.getJointStates(self.arm, movable)
        q = [float(st[0]) for st in states]
        qd = [float(st[1]) for st in states]
        zero = [0.0] * len(movable)
        n = len(self.joints)
        gravity = np.asarray(p.calculateInverseDynamics(self.arm, q, qd, zero))[:n]
        ls = p.getLinkState(self.arm, self.tcp_link, computeLinkVelocity=True, computeForwardKinematics=True)
        T = _matrix(ls[4], ls[5])
        v_tcp, w = np.asarray(ls[6], float), np.asarray(ls[7], float)
        jt, jr = p.calculateJacobian(self.arm, self.tcp_link, [0.0, 0.0, 0.0], q, zero, zero)
        Jt, Jr = np.asarray(jt)[:, :n], np.asarray(jr)[:, :n]
        if self.tool_offset is not None:
            T = T @ self.tool_offset
        C = T @ frame_matrix(m.coc)
        r = C[:3, 3] - np.asarray(ls[4], float)
        Jc = Jt - _skew(r) @ Jr  # the velocity of c: v + w x r
        v = v_tcp + _cross(w, r)
        R = frame_matrix(m.cf)[:3, :3]
        target = frame_matrix(self.setpoint) @ frame_matrix(m.coc)
        c_sp = sp_from + frac * (target[:3, 3] - sp_from)
        v_sp = (target[:3, 3] - sp_from) / self.dt
        # the contact force now (filtered, the sensor less its load), as the tool applies it, in R
        load_f, _, _ = self._load()
        applied = R.T @ (self._filter[:3] + load_f)
        wrench = list(m.wrench) + [0.0] * (6 - len(m.wrench))
        e = R.T @ (c_sp - C[:3, 3])
        vel = R.T @ v
        vel_sp = R.T @ v_sp
        k, d = float(ctl["impedance_stiffness"]), float(ctl["impedance_damping"])
        F = np.zeros(3)
        integral = R.T @ self._force_integral
        limit = float(ctl["max_force_speed"])
        forced = self._force_axes(m)
        for i in range(3):
            if i not in forced:
                F[i] = k * e[i] + d * (vel_sp[i] - vel[i])
                integral[i] = 0.0
            elif applied[i] * np.sign(wrench[i]) < 0.5 * abs(wrench[i]):
                F[i] = -float(ctl["approach_damping"]) * (vel[i] - float(np.sign(wrench[i])) * limit)
            else:
                integral[i] += float(ctl["force_integral_gain"]) * (wrench[i] - applied[i]) * self.time_step
                F[i] = wrench[i] + integral[i] - float(ctl["force_damping"]) * vel[i]
        self._force_integral = R @ integral
        F_world = R @ F
        if self.held is not None:
            F_world[2] += self.held.mass * GRAVITY  # the held part's weight (not in the arm's model)
        Rerr = target[:3, :3] @ C[:3, :3].T
        er = R.T @ _rotation_vector(Rerr)
        wl = R.T @ w
        kr, dr = float(ctl["impedance_rot_stiffness"]), float(ctl["impedance_rot_damping"])
        # the orientation is the set-point's: free rotational axes turn it by the admittance law (_hybrid)
        M = kr * er - dr * wl
        tau = gravity + Jc.T @ F_world + Jr.T @ (R @ M) - float(ctl["null_damping"]) * np.asarray(qd[:n])
        tau = np.clip(tau, -self._effort, self._effort)
        p.setJointMotorControlArray(self.arm, self.joints, pybullet.TORQUE_CONTROL, forces=tau.tolist())


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b of two 3-vectors (numpy's cross costs ten times as much for one pair)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _skew(a: np.ndarray) -> np.ndarray:
    """The matrix of a x (.)."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _rotation_vector(R: np.ndarray) -> np.ndarray:
    """The rotation vector (axis x angle, rad) of a rotation matrix."""
    angle = math.acos(max(-1.0, min(1.0, (float(np.trace(R)) - 1.0) / 2.0)))
    if angle < 1e-12:
        return np.zeros(3)
    axis = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    s = math.sin(angle)
    if s < 1e-9:  # a half turn: the axis from the symmetric part
        axis = np.sqrt(np.maximum(np.diag(R) + 1.0, 0.0) / 2.0)
        return axis * angle
    return axis / (2.0 * s) * angle


def _outward(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """``faces`` of a convex hull wound counter-clockwise seen from outside."""
    centre = vertices.mean(axis=0)
    out = faces.copy()
    for i, (a, b, c) in enumerate(faces):
        n = np.cross(vertices[b] - vertices[a], vertices[c] - vertices[a])
        if float(n @ (vertices[a] - centre)) < 0.0:
            out[i] = (a, c, b)
    return out


class _Kinematics:
    """The arm's kinematic model in a private pybullet client (inverse and forward
    kinematics): checking or seeding an IK solution sets joints there, never in the
    simulation."""

    def __init__(self, urdf: Path, base: Sequence[float], tcp_link: int, joints: list[int]) -> None:
        self.p = _connect(pybullet.DIRECT)
        self.arm = self.p.loadURDF(str(urdf), list(base), [0, 0, 0, 1], useFixedBase=True)
        self.tcp_link = tcp_link
        self.joints = joints

    def set(self, q: Sequence[float]) -> None:
        self.p.resetJointStatesMultiDof(self.arm, self.joints, [[float(v)] for v in q])

    def ik(self, target: Frame, seed: Sequence[float], lower: list[float], upper: list[float], ranges: list[float],
           rest: list[float], fingers: float, rounds: int = 8, nullspace: bool = True,
           iterations: int = 100) -> list[float]:
        q = list(seed)
        goal = np.asarray(target.position)
        for k in range(rounds):
            # pybullet's damped least squares converges slowly from a far seed: restart from its answer
            self.set(q)
            orn = [target.qx, target.qy, target.qz, target.qw]
            if k == 0 and nullspace:
                # the null-space form keeps the arm near its rest pose and inside its limits (DESIGN 7) ...
                sol = self.p.calculateInverseKinematics(
                    self.arm, self.tcp_link, list(target.position), orn,
                    lowerLimits=lower + [0.0, 0.0], upperLimits=upper + [fingers] * 2,
                    jointRanges=ranges + [fingers] * 2, restPoses=rest + [0.0, 0.0],
                    maxNumIterations=100, residualThreshold=1e-8)
            else:
                # ... but does not converge onto the target; plain damped least squares from there does
                sol = self.p.calculateInverseKinematics(self.arm, self.tcp_link, list(target.position), orn,
                                                        maxNumIterations=iterations, residualThreshold=1e-8)
            q = [min(max(v, lo), hi) for v, lo, hi in zip(sol[:len(self.joints)], lower, upper, strict=True)]
            if k + 1 < rounds and np.linalg.norm(self.tcp(q)[:3, 3] - goal) < 1e-5:
                break
        return q

    def tcp(self, q: Sequence[float]) -> np.ndarray:
        self.set(q)
        st = self.p.getLinkState(self.arm, self.tcp_link, computeForwardKinematics=True)
        return _matrix(st[4], st[5])

    def close(self) -> None:
        try:
            self.p.disconnect()
        except pybullet.error:
            pass
