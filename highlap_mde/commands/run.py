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
"""

from __future__ import annotations

import argparse
import importlib.util
import time
from typing import Any

from highlap_mde.commands import decompose, generate, plan, simulate
from highlap_mde.commands._common import Log, Outcome, model_name, output_dir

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


def _stage(module: Any, log: Log, **values: Any) -> Outcome:
    parser = argparse.ArgumentParser(prog=f"highlap {module.NAME}")
    module.add_arguments(parser)
    defaults = vars(parser.parse_args([values.pop("model")]))
    defaults.update(json=True, debug=False, **values)
    outcome: Outcome = module.run(argparse.Namespace(**defaults), log)
    return outcome


def run(args: argparse.Namespace, log: Log) -> Outcome:
    name = model_name(args.model)
    out = output_dir(args.model, args.output)
    stages: list[dict[str, Any]] = []
    lines: list[str] = []

    def record(stage: str, outcome: Outcome, seconds: float, summary: str) -> None:
        stages.append({"stage": stage, "ok": True, "seconds": round(seconds, 3), "result": outcome.document})
        lines.append(f"{stage}: {summary} ({seconds:.2f} s)")

    t = time.perf_counter()
    log(f"plan {args.model}")
    planned = _stage(plan, log, model=args.model, output=str(out))
    doc = planned.document
    record("validate+plan", planned, time.perf_counter() - t,
           f"{doc['nodes']} nodes, {doc['hyperarcs']} hyperarcs, {doc['plans']} plans, "
           f"best plan of {len(doc['best_plan'])} steps")
    if doc.get("note"):
        lines.append(f"plan: {doc['note']}")  # e.g. no Graphviz: no SVG
    andor = out / f"{name}.andor.xmi"

    t = time.perf_counter()
    log(f"classify and decompose {andor}")
    decomposed = _stage(decompose, log, model=str(andor), output=str(out))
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
    else:
        t = time.perf_counter()
        program = out / "generated" / name
        log(f"simulate {program} on the pybullet workcell")
        simulated = _stage(simulate, log, model=str(program), output=str(out / "sim"),
                           video=str(out / "sim" / f"{name}.gif"), progress=not args.json)
        seconds = time.perf_counter() - t
        ok = simulated.code == 0
        stages.append({"stage": "simulate", "ok": ok, "seconds": round(seconds, 3), "result": simulated.document})
        lines.append(f"simulate ({seconds:.2f} s): " + simulate.summary(simulated.document))
        lines.append(f"simulation report: {out / 'sim' / 'report.html'}")
    lines.append(f"outputs in {out}")
    return Outcome({"ok": ok, "model": args.model, "output": str(out), "stages": stages}, "\n".join(lines),
                   0 if ok else 1)


COMMAND = (NAME, HELP, add_arguments, run)
