"""The robot program cranfield: its robot tasks in plan order.

Assembly cranfield, skill library highlap_skill_library. Run on a robot with
``run(robot)``; ``python -m cranfield.controller`` runs it on the kinematic test robot.
"""
# Generated from cranfield.tasks.xmi by highlap-mde 0.1.0 (target python_controller).
# Do not edit outside user-code regions; regenerate with `highlap generate`.

import json
import sys

from highlap_mde.runtime import KinematicRobot, ProgramReport, Robot, TaskSpec, run_program

from . import (
    t01_rt_1,
    t02_rt_2,
    t03_rt_3,
    t04_rt_4,
    t05_rt_5,
    t06_rt_6,
    t07_rt_7,
    t08_rt_8,
    t09_rt_9,
)

# region user: imports
# endregion

NAME = "cranfield"

#: the declared sensors (Definition IV.1), by name
SENSORS = ("Ip", "Ig", "Ef", "Ep", "St", "Sa", "Sf")
#: the kind of each declared sensor not named after its kind (name -> kind)
RENAMED_SENSORS: dict[str, str] = {}

#: the robot tasks in plan order
TASKS: tuple[TaskSpec, ...] = (
    t01_rt_1.TASK,
    t02_rt_2.TASK,
    t03_rt_3.TASK,
    t04_rt_4.TASK,
    t05_rt_5.TASK,
    t06_rt_6.TASK,
    t07_rt_7.TASK,
    t08_rt_8.TASK,
    t09_rt_9.TASK,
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
