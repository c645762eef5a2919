"""``highlap plan``: plan every feasible assembly sequence of an assembly model into an AND/OR graph and pick the best plan (section III)."""

from __future__ import annotations

import argparse

from highlap_mde.cli import Log, Outcome
from highlap_mde.commands._common import not_built

NAME = "plan"
HELP = "plan every feasible assembly sequence of an assembly model into an AND/OR graph and pick the best plan (section III)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("model", metavar="MODEL", help="the input model file")
    parser.add_argument("-o", "--output", metavar="DIR", help="the output folder")


def run(args: argparse.Namespace, log: Log) -> Outcome:
    return not_built(NAME)


COMMAND = (NAME, HELP, add_arguments, run)
