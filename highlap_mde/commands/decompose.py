"""``highlap decompose``: decompose the robot tasks of a plan into skill primitives (Table II)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from highlap_mde.commands._common import Log, Outcome, add_plan_arguments, model_name, output_dir
from highlap_mde.errors import Diagnostic, HighlapError, TransformError
from highlap_mde.model.resource import ModelSet, free_name, location, write_atomic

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
    from highlap_mde.transform.handwritten import carry_over
    from highlap_mde.transform.library import load_library
    from highlap_mde.transform.report import program_document, task_document
    from highlap_mde.transform.source import load_plan

    models = ModelSet()
    library = load_library(args.library, models)
    graph, _ = load_plan(args.model, models, log)
    diagnostics: list[Diagnostic] = []
    program = classify(graph, diagnostics=diagnostics)
    name = model_name(args.model)
    out = output_dir(args.model, args.output)
    previous_file = out / f"{name}.tasks.xmi"
    carried = carry_over(program, _previous(previous_file))
    decompose(program, library, diagnostics=diagnostics)
    orphaned = [task_document(t, primitives=True) for t in carried.orphaned]
    kept_orphans = free_name(previous_file.with_name(previous_file.name + ".orphaned")) if orphaned else None
    for t in carried.orphaned:
        file, line, path = location(t)
        if Path(file).name != previous_file.name:  # read without its plan links: lines moved
            file, line = str(previous_file), 0
        diagnostics.append(Diagnostic(file, line, "warning",
                                      f"{t.name} ({', '.join(c.name for c in t.active)} -> "
                                      f"{', '.join(c.name for c in t.passive)}) has hand-written primitives but the "
                                      f"plan has no such task any more: orphaned, kept in {kept_orphans}", path))
    for d in diagnostics:
        log(str(d))
    # everything is computed before the first file is written: a failure leaves no partial output
    reports = {f"{name}.tasks.md": render_report(program, "md", orphaned),
               f"{name}.tasks.html": render_report(program, "html", orphaned)}
    if kept_orphans is not None:  # the previous model, whole: the orphaned primitives are not lost
        write_atomic(kept_orphans, previous_file.read_bytes())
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
    document["handwritten"] = [t.name for t in program.tasks if t.userPrimitives]
    document["orphaned"] = orphaned
    if kept_orphans is not None:
        document["orphaned_file"] = str(kept_orphans)
    counts = ", ".join(f"{t['name']} {t['type']}: {len(t['primitives'])} primitives" for t in document["tasks"])
    text = f"{len(document['tasks'])} robot tasks ({counts})\nwrote " + ", ".join(str(f) for f in files)
    return Outcome(document, text, 0, diagnostics)


def _previous(path: Path) -> Any:
    """The task model a previous decompose wrote into the output folder (it may hold
    hand-written primitives), or None. One that cannot be read is an error when it has
    hand-written primitives (they must not be lost), else ignored."""
    if not path.is_file():
        return None
    try:
        return ModelSet().load(path, expected="task.TaskProgram")
    except HighlapError as exc:
        if not _has_handwritten_text(path):
            return None
        untraced = _without_plan_links(path)  # e.g. its hyperarcs are gone from a plan made anew
        if untraced is not None:
            return untraced
        raise TransformError(f"the previous task model {path} holds hand-written primitives but cannot be read "
                             f"({exc.message}); fix it, or move it away to start afresh", str(path), exc.line,
                             diagnostics=exc.diagnostics) from exc


def _without_plan_links(path: Path) -> Any:
    """The task model in ``path`` loaded without its trace links into the plan (``plan``
    and each task's ``hyperarc``), which a re-plan may have invalidated and which carrying
    primitives over does not need; None when it still does not load."""
    import os
    import tempfile

    from lxml import etree

    try:
        tree = etree.parse(str(path))
    except (OSError, etree.XMLSyntaxError):
        return None
    root = tree.getroot()
    for link in [*root.findall("plan"), *root.findall("tasks/hyperarc")]:
        link.getparent().remove(link)
    # beside the original, so that its relative references still resolve; removed at once
    fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".xmi", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(etree.tostring(tree, xml_declaration=True, encoding="UTF-8"))
        return ModelSet().load(name, expected="task.TaskProgram")
    except HighlapError:
        return None
    finally:
        os.unlink(name)


def _has_handwritten_text(path: Path) -> bool:
    from lxml import etree

    try:
        root = etree.parse(str(path)).getroot()
    except (OSError, etree.XMLSyntaxError):
        return True  # unreadable: assume the worst
    for task in root.iter("tasks"):
        has_primitives = task.find("primitives") is not None
        if has_primitives and (task.get("userPrimitives") == "true" or task.get("type") == "Unclassified"):
            return True
    return False


COMMAND = (NAME, HELP, add_arguments, run)
