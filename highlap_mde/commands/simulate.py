"""``highlap simulate``: run generated controllers on the pybullet workcell with a wrist force/torque sensor."""

from __future__ import annotations

import argparse

from highlap_mde.cli import Log, Outcome
from highlap_mde.commands._common import not_built

NAME = "simulate"
HELP = "(not built yet) run generated controllers on the pybullet workcell with a wrist force/torque sensor"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("model", metavar="MODEL", help="the input model file")
    parser.add_argument("-o", "--output", metavar="DIR", help="the output folder")


def run(args: argparse.Namespace, log: Log) -> Outcome:
    return not_built(NAME)


COMMAND = (NAME, HELP, add_arguments, run)
