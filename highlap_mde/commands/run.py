"""``highlap run``: every stage on one assembly model (the main job)."""

from __future__ import annotations

import argparse

from highlap_mde.cli import Log, Outcome
from highlap_mde.model.validation import has_errors, validate

NAME = "run"
HELP = ("run all stages on an assembly model: validate, plan, classify, decompose, generate, simulate; "
        "stages not built yet are reported and skipped")

LATER_STAGES = ("plan", "classify", "decompose", "generate", "simulate")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("model", metavar="MODEL", help="the assembly model (*.assembly.xmi)")
    parser.add_argument("-o", "--output", metavar="DIR", help="the output folder")


def run(args: argparse.Namespace, log: Log) -> Outcome:
    stages: list[dict[str, object]] = []
    log(f"validate {args.model}")
    diagnostics = validate(args.model)
    ok = not has_errors(diagnostics)
    stages.append({"stage": "validate", "ok": ok, "diagnostics": [d.as_dict() for d in diagnostics]})
    lines = [str(d) for d in diagnostics]
    if not ok:
        lines.append("validate: failed; later stages not run")
        return Outcome({"ok": False, "stages": stages}, "\n".join(lines), 1)
    lines.append(f"validate: ok ({len(diagnostics)} warning(s))")
    for stage in LATER_STAGES:
        stages.append({"stage": stage, "ok": None, "built": False})
        lines.append(f"{stage}: not built yet, skipped")
    return Outcome({"ok": True, "stages": stages}, "\n".join(lines), 0)


COMMAND = (NAME, HELP, add_arguments, run)
