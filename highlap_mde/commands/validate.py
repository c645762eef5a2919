"""``highlap validate``: check a model file, with diagnostics that name file and line."""

from __future__ import annotations

import argparse

from highlap_mde.commands._common import Log, Outcome
from highlap_mde.errors import terminal_lines

NAME = "validate"
HELP = ("check a model (assembly, AND/OR graph, task program or skill library): structure against "
        "the metamodel and the semantics of the assembly; prints FILE:LINE: error|warning: message [path]")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("model", metavar="MODEL", nargs="+", help="the model file(s) to check")


def run(args: argparse.Namespace, log: Log) -> Outcome:
    from highlap_mde.geometry.validation import has_errors, validate

    diagnostics = [d for path in args.model for d in validate(path)]
    ok = not has_errors(diagnostics)
    lines = terminal_lines(diagnostics)
    errors = sum(d.severity == "error" for d in diagnostics)
    warnings = len(diagnostics) - errors
    if ok:
        lines.append(f"{', '.join(args.model)}: valid ({warnings} warning(s))")
    else:
        lines.append(f"{errors} error(s), {warnings} warning(s)")
    return Outcome({"ok": ok, "diagnostics": [d.as_dict() for d in diagnostics]},
                   "\n".join(lines), 0 if ok else 1)


COMMAND = (NAME, HELP, add_arguments, run)
