"""``highlap generate``: generate Python controllers and validation tests from a task model."""

from __future__ import annotations

import argparse
from pathlib import Path

from highlap_mde.commands._common import Log, Outcome, UsageError, output_dir

NAME = "generate"
HELP = "generate Python controllers and validation tests from a task model"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("model", metavar="TASKS", nargs="?", help="the task model (*.tasks.xmi)")
    parser.add_argument("-o", "--output", metavar="DIR",
                        help="the folder that receives <program>/ (default: ./highlap-out/<name>/generated, "
                             "where 'highlap run' puts it; never the committed generated/)")
    parser.add_argument("--target", dest="targets", metavar="NAME", action="append",
                        help="a target to generate (repeatable; default: python_controller, validation_tests, "
                             "task_report, andor_dot, highlap_text); see --list-targets")
    parser.add_argument("--list-targets", action="store_true", help="list the targets and exit")
    parser.add_argument("--force", action="store_true",
                        help="overwrite files whose generated part was edited by hand")


def run(args: argparse.Namespace, log: Log) -> Outcome:
    from highlap_mde.codegen import generate, target, targets

    if args.list_targets:
        names = targets()
        lines = [f"{n}: {target(n).description}" for n in names]
        return Outcome({"targets": names}, "\n".join(lines), 0)
    if not args.model:
        raise UsageError("name the task model to generate from: highlap generate TASKS [-o DIR]")
    unknown = [t for t in args.targets or () if t not in targets()]
    if unknown:
        raise UsageError(f"unknown target(s) {', '.join(unknown)}; the targets are: {', '.join(targets())}")
    out = Path(args.output) if args.output else output_dir(args.model, None) / "generated"
    log(f"highlap generate: {args.model} -> {out}")
    result = generate(Path(args.model), out, args.targets, force=args.force)
    doc = result.as_dict()
    text = (f"{len(doc['files'])} file(s): {doc['written']} written, {doc['unchanged']} unchanged, "
            f"{doc['removed']} removed")
    if result.orphaned:
        text += "\nuser code of vanished regions kept in: " + ", ".join(result.orphaned)
    if result.kept:
        text += "\nhand-edited files overwritten by --force kept as: " + ", ".join(result.kept)
    return Outcome(doc, text, 0)


COMMAND = (NAME, HELP, add_arguments, run)
