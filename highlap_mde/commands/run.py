"""``highlap run``: every stage on one assembly model (the main job).

validate -> plan -> classify + decompose -> generate -> simulate, each stage reading
the file the previous one saved (so a user can restart from any of them), all into
one output folder::

    highlap-out/<name>/<name>.andor.xmi, .plan.txt, .andor.dot, .andor.svg   plan
    highlap-out/<name>/<name>.tasks.xmi, .tasks.md, .tasks.html             decompose
    highlap-out/<name>/generated/<name>/                                    generate
    highlap-out/<name>/sim/report.json, report.html, plots/, frames/, <name>.gif   simulate

The simulation runs the generated controllers on the pybullet workcell; the run
fails (exit 1) when a task fails or a part is not in place.

With ``--watch`` it stays and re-runs after each save of the model (from the plan on)
or of the skill library (from decompose on), printing the output files that changed;
the generator rewrites only the files whose text changed. A save with an error prints
the error and keeps watching (the outputs stay as they were). Ctrl-C ends it.
"""

from __future__ import annotations

import argparse
import hashlib
import importlib
import importlib.util
import threading
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from highlap_mde.commands import decompose, generate, plan, simulate
from highlap_mde.commands._common import Log, Outcome, UsageError, model_name, output_dir
from highlap_mde.errors import HighlapError, terminal_lines

NAME = "run"
HELP = ("run all stages on an assembly model: validate, plan, classify, decompose, generate, simulate; "
        "outputs into -o DIR (default ./highlap-out/<name>/)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("model", metavar="MODEL", help="the assembly model (*.assembly.xmi)")
    parser.add_argument("-o", "--output", metavar="DIR",
                        help="the output folder (default: ./highlap-out/<name>/)")
    parser.add_argument("--force", action="store_true",
                        help="let generate overwrite generated files that were edited by hand")
    parser.add_argument("--no-simulate", action="store_true",
                        help="stop after generate (do not run the controllers on the pybullet workcell)")
    parser.add_argument("--library", metavar="FILE",
                        help="a skill library model to use instead of the shipped generators/skill_library.xmi")
    parser.add_argument("--watch", action="store_true",
                        help="stay and re-run after each save of the model or the skill library, printing what "
                             "changed (Ctrl-C ends it)")


def _stage(module: Any, log: Log, **values: Any) -> Outcome:
    parser = argparse.ArgumentParser(prog=f"highlap {module.NAME}")
    module.add_arguments(parser)
    defaults = vars(parser.parse_args([values.pop("model")]))
    defaults.update(json=True, debug=False, **values)
    outcome: Outcome = module.run(argparse.Namespace(**defaults), log)
    return outcome


def run(args: argparse.Namespace, log: Log) -> Outcome:
    if getattr(args, "watch", False):
        if args.json:
            raise UsageError("--watch prints a summary after each save; it cannot be combined with --json")
        return watch(args, log)
    return run_stages(args, log)


def run_stages(args: argparse.Namespace, log: Log, start: str = "plan") -> Outcome:
    """Every stage from ``start`` (``plan``, or ``decompose`` when only the skill
    library changed) into the output folder."""
    name = model_name(args.model)
    out = output_dir(args.model, args.output)
    stages: list[dict[str, Any]] = []
    lines: list[str] = []

    def record(stage: str, outcome: Outcome, seconds: float, summary: str) -> None:
        stages.append({"stage": stage, "ok": True, "seconds": round(seconds, 3), "result": outcome.document})
        lines.append(f"{stage}: {summary} ({seconds:.2f} s)")

    andor = out / f"{name}.andor.xmi"
    if start == "plan" or not andor.is_file():
        t = time.perf_counter()
        log(f"plan {args.model}")
        planned = _stage(plan, log, model=args.model, output=str(out))
        doc = planned.document
        record("validate+plan", planned, time.perf_counter() - t,
               f"{doc['nodes']} nodes, {doc['hyperarcs']} hyperarcs, "
               f"{'best plan only' if doc['plans'] is None else str(doc['plans']) + ' plans'}, "
               f"best plan of {len(doc['best_plan'])} steps")
        if doc.get("note"):
            lines.append(f"plan: {doc['note']}")  # e.g. no Graphviz: no SVG

    t = time.perf_counter()
    log(f"classify and decompose {andor}")
    decomposed = _stage(decompose, log, model=str(andor), output=str(out), library=getattr(args, "library", None))
    tasks = decomposed.document["tasks"]
    kinds = ", ".join(f"{task['name']} {task['type']}" + (f" {task['n']}" if task["n"] > 1 else "")
                      for task in tasks)
    record("classify+decompose", decomposed, time.perf_counter() - t,
           f"{len(tasks)} robot tasks ({kinds}), "
           f"{sum(len(task['primitives']) for task in tasks)} skill primitives")

    t = time.perf_counter()
    task_file = out / f"{name}.tasks.xmi"
    log(f"generate {task_file}")
    generated = _stage(generate, log, model=str(task_file), output=str(out / "generated"), force=args.force)
    gdoc = generated.document
    record("generate", generated, time.perf_counter() - t,
           f"{len(gdoc['files'])} files into {out / 'generated'} ({gdoc['written']} written, "
           f"{gdoc['unchanged']} unchanged, {gdoc['removed']} removed)")

    ok = True
    if args.no_simulate:
        stages.append({"stage": "simulate", "ok": None, "skipped": True})
        lines.append("simulate: skipped (--no-simulate)")
    elif importlib.util.find_spec("highlap_mde.sim") is None:
        stages.append({"stage": "simulate", "ok": None, "built": False})
        lines.append("simulate: the pybullet workcell is not built yet, skipped")
    elif not importlib.import_module("highlap_mde.sim").ASSEMBLES_PROGRAMS:
        stages.append({"stage": "simulate", "ok": None, "built": True, "assembles_programs": False})
        lines.append("simulate: the pybullet workcell does not yet assemble whole programs, skipped "
                     "(highlap simulate runs them on it)")
    else:
        t = time.perf_counter()
        # the package generate wrote (named after the product, not after the model file)
        program = next((Path(f).parent for f in gdoc["files"] if Path(f).name == "controller.py"),
                       out / "generated" / name)
        log(f"simulate {program} on the pybullet workcell")
        simulated = _stage(simulate, log, model=str(program), output=str(out / "sim"), assembly=str(args.model),
                           video=str(out / "sim" / f"{name}.gif"), progress=not args.json)
        seconds = time.perf_counter() - t
        ok = simulated.code == 0
        stages.append({"stage": "simulate", "ok": ok, "seconds": round(seconds, 3), "result": simulated.document})
        lines.append(f"simulate ({seconds:.2f} s): " + simulate.summary(simulated.document))
        lines.append(f"simulation report: {out / 'sim' / 'report.html'}")
    lines.append(f"outputs in {out}")
    return Outcome({"ok": ok, "model": args.model, "output": str(out), "stages": stages}, "\n".join(lines),
                   0 if ok else 1)


#: a batch of file changes as watchfiles reports it: (change kind, path) pairs
Changes = Iterable[set[tuple[Any, str]]]


def _snapshot(folder: Path) -> dict[str, str]:
    """The content hash of every file below ``folder``, by relative path."""
    if not folder.is_dir():
        return {}
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file() and "__pycache__" not in p.parts}


def changed_files(before: dict[str, str], after: dict[str, str]) -> list[str]:
    """``+ new``, ``~ modified`` and ``- removed`` files between two snapshots."""
    out = [f"+ {k}" for k in after if k not in before]
    out += [f"~ {k}" for k in after if k in before and before[k] != after[k]]
    out += [f"- {k}" for k in before if k not in after]
    return sorted(out, key=lambda line: line[2:])


def library_file(args: argparse.Namespace) -> Path:
    """The skill library ``run`` decomposes with: ``--library``, else the shipped one."""
    from highlap_mde.transform.library import default_library_path

    return Path(args.library) if getattr(args, "library", None) else default_library_path()


def watch(args: argparse.Namespace, log: Log, changes: Changes | None = None,
          stop: threading.Event | None = None, echo: Callable[[str], None] | None = None) -> Outcome:
    """Run every stage, then again after each save of the model (from the plan on) or
    of the skill library (from decompose on), until ``stop`` is set or the change
    stream ends. ``changes`` is the stream of change batches (default: watchfiles on
    the two files' folders); ``echo`` prints each run's summary (default: stdout)."""
    echo = echo or (lambda text: print(text, flush=True))
    model, library = Path(args.model).resolve(), library_file(args).resolve()
    out = output_dir(args.model, args.output)
    runs = failures = 0

    def once(start: str) -> None:
        nonlocal runs, failures
        before = _snapshot(out)
        try:
            outcome = run_stages(args, log, start)
        except HighlapError as exc:  # a save with an error: say so, keep the outputs and keep watching
            failures += 1
            echo("\n".join(terminal_lines(exc.as_diagnostics())) + "\nwatching: fix the model and save again")
            return
        runs += 1
        failures += outcome.code != 0  # e.g. a task that fails in the simulation
        diff = changed_files(before, _snapshot(out))
        echo(outcome.text + "\n" + (f"{len(diff)} file(s) changed in {out}:\n  " + "\n  ".join(diff) if diff
                                    else f"no output changed in {out}"))

    once("plan")
    if changes is None:
        import watchfiles

        watched = {model, library}
        changes = watchfiles.watch(*sorted({p.parent for p in watched}), stop_event=stop, raise_interrupt=False,
                                   watch_filter=lambda _change, path: Path(path).resolve() in watched)
    echo(f"watching {model} and {library} (Ctrl-C ends it)")
    for batch in changes:
        if stop is not None and stop.is_set():
            break
        paths = {Path(p).resolve() for _, p in batch}
        if model in paths:
            echo(f"changed: {model.name}: re-running from the plan")
            once("plan")
        elif library in paths:
            echo(f"changed: {library.name}: re-running from decompose")
            once("decompose")
    return Outcome({"ok": failures == 0, "runs": runs, "failed_runs": failures, "output": str(out)},
                   f"stopped watching after {runs} run(s), {failures} with errors", 0)


COMMAND = (NAME, HELP, add_arguments, run)
