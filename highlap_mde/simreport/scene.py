"""What the report needs from a simulated workcell besides the :class:`~highlap_mde.runtime.Robot`.

A backend that can show where the parts are and what the camera sees implements
:class:`Scene`; one that cannot (the kinematic test robot) passes ``None`` and the
report says that the parts were not measured. Units: metres and radians; every
pose is a component's base frame in the world frame of the workcell.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

from highlap_mde.runtime.pose import Frame

__all__ = ["PartState", "Scene", "POSITION_TOLERANCE_MM", "ANGLE_TOLERANCE_DEG", "DROP_DISTANCE_MM"]

#: a part is in place when its base frame is within these of its assembled pose
POSITION_TOLERANCE_MM = 1.0
ANGLE_TOLERANCE_DEG = 1.0
#: a part not in place that lies farther than this from its supply and its assembled pose was lost (dropped)
DROP_DISTANCE_MM = 5.0


@dataclass(frozen=True)
class PartState:
    """One part now: its pose, the pose it has in the assembled product, the
    pose it was supplied at (None for the fixed component, which starts in place)
    and whether the gripper holds it."""

    name: str
    pose: Frame
    assembled: Frame
    supply: Frame | None = None
    held: bool = False

    @property
    def position_error_mm(self) -> float:
        """Distance of the base frame's origin from its assembled position (mm)."""
        return self.pose.distance(self.assembled) * 1000.0

    @property
    def angle_error_deg(self) -> float:
        """Rotation between the orientation and the assembled one (degrees)."""
        return self.pose.angle(self.assembled) * 57.29577951308232

    @property
    def in_place(self) -> bool:
        return self.position_error_mm <= POSITION_TOLERANCE_MM and self.angle_error_deg <= ANGLE_TOLERANCE_DEG

    @property
    def dropped(self) -> bool:
        """The part is not held and lies far (``DROP_DISTANCE_MM``) both from where it was
        supplied and from its assembled pose: it was lost on the way (a part merely
        misaligned in the product is not in place, but not dropped)."""
        if self.in_place or self.supply is None or self.held:
            return False
        return min(self.pose.distance(self.supply), self.pose.distance(self.assembled)) * 1000.0 > DROP_DISTANCE_MM


@runtime_checkable
class Scene(Protocol):
    """The parts and the camera of a simulated workcell."""

    def parts(self) -> list[PartState]:
        """Every part of the assembly, in model order."""
        ...

    def render(self, width: int, height: int) -> Any | None:
        """An RGB picture (``height x width x 3`` uint8 array) of the workcell from
        its camera, None when the backend cannot render."""
        ...
