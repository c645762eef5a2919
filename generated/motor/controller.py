"""The robot program motor: its robot tasks in plan order.

Assembly motor, skill library highlap_skill_library. Run on a robot with
``run(robot)``; ``python -m motor.controller`` runs it on the kinematic test robot.
"""
# Generated from motor.tasks.xmi by highlap-mde 0.1.0 (target python_controller).
# Do not edit outside user-code regions; regenerate with `highlap generate`.

import json
import sys

from highlap_mde.runtime import KinematicRobot, ProgramReport, Robot, TaskSpec, run_program

from . import (
    t01_rt_1,
    t02_rt_2,
    t03_rt_3,
)

# region user: imports
# endregion

NAME = "motor"

#: the declared sensors (Definition IV.1), by name
SENSORS = ("Ip", "Ig", "Ef", "Ep", "St", "Sa", "Sf")
#: the kind of each declared sensor not named after its kind (name -> kind)
RENAMED_SENSORS: dict[str, str] = {}

#: the robot tasks in plan order
TASKS: tuple[TaskSpec, ...] = (
    t01_rt_1.TASK,
    t02_rt_2.TASK,
    t03_rt_3.TASK,
)


def run(robot: Robot) -> ProgramReport:
    """Run every task in plan order on ``robot``; stop at the first that fails."""
    # region user: before
    # endregion
    report = run_program(robot, NAME, TASKS)
    # region user: after
    # endregion
    return report


def main() -> int:
    """Run the program on the kinematic test robot and print the report as JSON."""
    report = run(KinematicRobot())
    json.dump(report.as_dict(), sys.stdout, indent=1)
    print()
    return 0 if report.ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
