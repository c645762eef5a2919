"""The robot interface a generated controller runs against.

A backend (the kinematic test robot here, the pybullet workcell in
``highlap_mde.sim``, a real controller) implements :class:`Robot`. Commands are
non-blocking: they set what the robot does; :meth:`Robot.step` advances one
control step of ``dt`` seconds; :meth:`Robot.read` returns the sensor readings
after it. Units: metres, radians, newtons, seconds; every pose is the TCP in the
world frame of the workcell.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, runtime_checkable

from highlap_mde.runtime.pose import Frame, Vec

if TYPE_CHECKING:
    from highlap_mde.runtime.program import TaskSpec

__all__ = ["Robot", "Readings"]


@dataclass(frozen=True)
class Readings:
    """One snapshot of every sensor.

    ``force`` and ``torque`` are the contact wrench that the environment exerts on
    the tool and the held part, at the TCP in the world frame (N, N m); ``part_tip`` the world position of the tip of the held (or just
    released) part, None when the backend does not know it (the executor then
    uses the TCP and the task's tip offset); ``part_pose`` the located part as the
    TCP pose that holds it (``S_Ep(object)``), None when not located; ``destroy`` the backend's own
    force-limit signal, None to let the executor compare ``|force|`` with
    ``force_limit``; ``fault`` the backend's refusal of the current command, empty
    when there is none (a text starting ``limit:`` when a target lies outside the
    arm's reach or joint limits; the primitive then stops with status ``limit``).
    """

    time: float
    tcp: Frame
    gripper_closed: bool
    force: Vec = (0.0, 0.0, 0.0)
    torque: Vec = (0.0, 0.0, 0.0)
    part_between_jaws: bool = False
    part_tip: Vec | None = None
    part_pose: Frame | None = None
    emergency: bool = False
    destroy: bool | None = None
    tool: str = ""
    fault: str = ""


@runtime_checkable
class Robot(Protocol):
    """What the runtime needs from a robot: read sensors, command actions, step."""

    @property
    def dt(self) -> float:
        """The control period (s)."""
        ...

    def begin_task(self, task: TaskSpec) -> None:
        """Called before a task runs (a backend may load the task's objects)."""
        ...

    def read(self) -> Readings:
        """The sensor readings now."""
        ...

    def move(self, target: Frame, speed: float) -> None:
        """Start a position-controlled motion of the TCP to ``target`` at ``speed`` (m/s)."""
        ...

    def hybrid_move(self, target: Frame, speed: float, centre_of_compliance: Frame,
                    compliance_frame: Frame, free_axes: tuple[str, ...], wrench: tuple[float, ...]) -> None:
        """Start a hybrid motion toward ``target``: the ``free_axes`` of
        ``compliance_frame`` (world) are force controlled to ``wrench`` about the
        centre of compliance (relative to the TCP), the others position controlled."""
        ...

    def operate_tool(self, on: bool) -> None:
        """Close (``on``) or open the gripper, or run/stop a screw driver."""
        ...

    def change_tool(self, tool: str) -> None:
        """Mount the tool named ``tool``."""
        ...

    def locate_object(self, name: str) -> Frame | None:
        """Measure the component ``name`` with the external position sensor: its world
        frame as measured, None when it is not seen. After it ``Readings.part_pose`` is
        the TCP pose (world) that holds the measured part with the task's grasp; before
        a grasp the runtime moves the grasp frames by its difference to ``grasp``."""
        ...

    def step(self) -> None:
        """Advance one control step."""
        ...
