"""``highlap decompose``: decompose the robot tasks of a plan into skill primitives (Table II)."""

from __future__ import annotations

import argparse

from highlap_mde.commands._common import Log, Outcome, add_plan_arguments, model_name, output_dir
from highlap_mde.errors import Diagnostic
from highlap_mde.model.resource import ModelSet, write_atomic

NAME = "decompose"
LIBRARY_COPY = "skill_library.xmi"
HELP = "decompose the robot tasks of a plan into skill primitives (Table II)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_plan_arguments(parser, "the output folder (default ./highlap-out/<name>/): <name>.andor.xmi, "
                               "<name>.tasks.xmi, <name>.tasks.md, <name>.tasks.html and skill_library.xmi (the "
                               "library the primitives trace to)")
    parser.add_argument("--library", metavar="FILE",
                        help="a skill library model to use instead of the shipped generators/skill_library.xmi")


def run(args: argparse.Namespace, log: Log) -> Outcome:
    from highlap_mde.codegen.documents import render_report
    from highlap_mde.transform.classify import classify
    from highlap_mde.transform.decompose import decompose
    from highlap_mde.transform.library import load_library
    from highlap_mde.transform.report import program_document
    from highlap_mde.transform.source import load_plan

    models = ModelSet()
    library = load_library(args.library, models)
    graph, _ = load_plan(args.model, models, log)
    diagnostics: list[Diagnostic] = []
    program = classify(graph, diagnostics=diagnostics)
    decompose(program, library, diagnostics=diagnostics)
    for d in diagnostics:
        log(str(d))
    name = model_name(args.model)
    out = output_dir(args.model, args.output)
    # everything is computed before the first file is written: a failure leaves no partial output
    reports = {f"{name}.tasks.md": render_report(program, "md"), f"{name}.tasks.html": render_report(program, "html")}
    files = [out / f"{name}.andor.xmi", out / LIBRARY_COPY, out / f"{name}.tasks.xmi"]
    models.save(graph, files[0])
    # the primitives' trace links go to a copy beside the task model, so the folder is
    # self-contained (not tied to where the package or the --library file is installed)
    models.save(library, files[1])
    models.save(program, files[2])
    for file_name, text in reports.items():
        write_atomic(out / file_name, text.encode("utf-8"))
        files.append(out / file_name)
    document = program_document(program, primitives=True)
    document["files"] = [str(f) for f in files]
    counts = ", ".join(f"{t['name']} {t['type']}: {len(t['primitives'])} primitives" for t in document["tasks"])
    text = f"{len(document['tasks'])} robot tasks ({counts})\nwrote " + ", ".join(str(f) for f in files)
    return Outcome(document, text, 0, diagnostics)


COMMAND = (NAME, HELP, add_arguments, run)
