"""``highlap classify``: classify the hyperarcs of a plan into robot tasks (Fig. 5, Table I)."""

from __future__ import annotations

import argparse
from pathlib import Path

from highlap_mde.commands._common import Log, Outcome, add_plan_arguments, model_name
from highlap_mde.errors import Diagnostic
from highlap_mde.model.resource import ModelSet

NAME = "classify"
HELP = "classify the hyperarcs of a plan into robot tasks (Fig. 5, Table I)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_plan_arguments(parser, "also write <name>.andor.xmi and the classified <name>.tasks.xmi into DIR")


def tuple_text(doc: dict[str, object]) -> str:
    """``RT_1 = <Put-Down, {Sideplate1; Base}, {...}, halfspace, jaw_gripper_1>`` as §V-B prints it."""
    ssr = ", ".join(doc["ssr"])  # type: ignore[arg-type]
    active = ", ".join(doc["active"])  # type: ignore[arg-type]
    passive = ", ".join(doc["passive"])  # type: ignore[arg-type]
    kind = doc["type"] if doc["type"] != "Peg-In-Hole n-times" else f"Peg-In-Hole {doc['n']}-times"
    text = f"{doc['name']} = <{kind}, {{{active}; {passive}}}, {{{ssr}}}, {doc['lds']}, {doc['tool']}>"
    if doc.get("note"):
        text += f"\n    note: {doc['note']}"
    return text


def run(args: argparse.Namespace, log: Log) -> Outcome:
    from highlap_mde.transform.classify import classify
    from highlap_mde.transform.report import program_document
    from highlap_mde.transform.source import load_plan

    models = ModelSet()
    graph, _ = load_plan(args.model, models, log)
    diagnostics: list[Diagnostic] = []
    program = classify(graph, diagnostics=diagnostics)
    for d in diagnostics:
        log(str(d))
    document = program_document(program)
    if args.output:
        out = Path(args.output)
        name = model_name(args.model)
        models.save(graph, out / f"{name}.andor.xmi")
        models.save(program, out / f"{name}.tasks.xmi")
        log(f"wrote {out / f'{name}.tasks.xmi'}")
    text = "\n".join(tuple_text(t) for t in document["tasks"])
    return Outcome(document, text, 0, diagnostics)


COMMAND = (NAME, HELP, add_arguments, run)
