"""Benchmark of the code generators (not a test): prints figures and writes JSON.

* Cranfield: ``generate`` of the shipped example's task program (when the planner
  and decomposition can make it; else the hand-built Table II demo program), first
  run (writes) and second run (unchanged), target < 0.5 s;
* synthetic: a program of about 10,000 primitives (Table II Peg-In-Hole tasks of 11
  primitives), full generation target < 5 s, and the template rendering alone
  against a plain string-formatting baseline that prints the same task modules
  from the same contexts (the ratio says what jinja costs).

Usage: ``python bench/codegen.py [--primitives N] [--json FILE]``.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from codegen_models import build_program  # noqa: E402

from highlap_mde.codegen import generate  # noqa: E402
from highlap_mde.codegen.context import TaskContext, program_context  # noqa: E402
from highlap_mde.codegen.pyexpr import pystr  # noqa: E402
from highlap_mde.codegen.templates import environment  # noqa: E402


def _timed(fn: Any, *args: Any, **kw: Any) -> tuple[float, Any]:
    t0 = time.perf_counter()
    out = fn(*args, **kw)
    return time.perf_counter() - t0, out


def cranfield_program(work: Path) -> tuple[Any, str]:
    """The Cranfield task program, decomposed from the shipped example when possible."""
    try:
        from highlap_mde.cli import main

        example = ROOT / "examples" / "cranfield" / "cranfield.assembly.xmi"
        if main(["decompose", str(example), "-o", str(work / "cranfield")]) == 0:
            from highlap_mde.codegen import load_program

            return load_program(work / "cranfield" / "cranfield.tasks.xmi"), "examples/cranfield"
    except Exception:  # the planner may not be available: fall back, and say so
        pass
    return build_program(tasks=9), "hand-built Table II program, 9 tasks (the planner was not available)"


def baseline_module(t: TaskContext, ctx: dict[str, Any]) -> str:
    """The task module by plain string formatting (same content as the template)."""
    out = [f'"""Robot task {t.index} of {ctx["name"]}: {t.name}, {t.type}."""\n',
           f"# Generated from {ctx['source']} by {ctx['generator']} (target python_controller).\n",
           "# Do not edit outside user-code regions; regenerate with `highlap generate`.\n\n",
           "from highlap_mde.runtime import (\n", "".join(f"    {n},\n" for n in t.imports), ")\n\n",
           f"NAME = {pystr(t.name)}\nTYPE = {pystr(t.type)}\n\nFRAMES = {{\n"]
    out.extend(f"    {pystr(n)}: {c},\n" for n, c in t.frames)
    out.append("}\n\nPARAMETERS = {\n")
    out.extend(f"    {pystr(n)}: {v},  # {u}\n" for n, v, u, _ in t.parameters)
    out.append("}\n\nPRIMITIVES = (\n")
    for p in t.primitives:
        out.append(f"    # {p.index}. {p.label}\n    Primitive(\n        {pystr(p.label)},\n        {p.action},\n")
        out.append("        sensors=(" + ", ".join(pystr(s) for s in p.sensors) + "),\n")
        if p.start:
            out.append(f"        start={p.start},\n")
        if p.goal:
            out.append(f"        goal={p.goal},\n")
        if p.cf:
            out.append(f"        cf={p.cf},\n")
        if p.successors:
            out.append("        successors=(" + ", ".join(pystr(s) for s in p.successors) + ",),\n")
        out.append("    ),\n")
    out.append(")\n")
    return "".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--primitives", type=int, default=10_000)
    ap.add_argument("--json", default=str(ROOT / "bench" / "codegen.json"))
    args = ap.parse_args(argv)
    figures: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        program, origin = cranfield_program(work)
        first, res = _timed(generate, program, work / "gen")
        second, res2 = _timed(generate, program, work / "gen")
        figures["cranfield"] = {"source": origin, "tasks": len(program.tasks),
                                "primitives": sum(len(t.primitives) for t in program.tasks),
                                "first_run_s": first, "second_run_s": second, "files": len(res.files),
                                "written_first": len(res.written), "unchanged_second": len(res2.unchanged),
                                "target_s": 0.5}
        ntasks = max(1, -(-args.primitives // 11))  # at least the asked number of primitives
        build, big = _timed(build_program, tasks=ntasks)
        nprims = sum(len(t.primitives) for t in big.tasks)
        full, res = _timed(generate, big, work / "big", ["python_controller", "validation_tests"])
        ctx_s, ctx = _timed(program_context, big)
        ctx.update({"source": "synthetic.tasks.xmi", "generator": "highlap-mde bench", "target": "python_controller",
                    "tools": [("jaw_gripper_1", "jaw_gripper")]})
        template = environment("python_controller").get_template("task.py.j2")
        jinja_s, texts = _timed(lambda: [template.render(**ctx, t=t) for t in ctx["tasks"]])
        base_s, btexts = _timed(lambda: [baseline_module(t, ctx) for t in ctx["tasks"]])
        figures["synthetic"] = {"tasks": ntasks, "primitives": nprims, "model_build_s": build,
                                "generate_s": full, "files": len(res.files), "context_s": ctx_s,
                                "render_jinja_s": jinja_s, "render_baseline_s": base_s,
                                "ratio_jinja_to_baseline": jinja_s / base_s if base_s else None,
                                "ratio_generate_to_baseline_pipeline": full / (ctx_s + base_s),
                                "bytes_jinja": sum(map(len, texts)), "bytes_baseline": sum(map(len, btexts)),
                                "target_s": 5.0}
    c, s = figures["cranfield"], figures["synthetic"]
    print(f"cranfield ({c['source']}): {c['tasks']} tasks, {c['primitives']} primitives, {c['files']} files: "
          f"first run {c['first_run_s']:.3f} s, second run {c['second_run_s']:.3f} s (target < 0.5 s)")
    print(f"synthetic: {s['primitives']} primitives in {s['tasks']} tasks, {s['files']} files: generate "
          f"{s['generate_s']:.2f} s (target < 5 s); contexts {s['context_s']:.2f} s; render jinja "
          f"{s['render_jinja_s']:.3f} s vs string formatting {s['render_baseline_s']:.3f} s "
          f"(ratio {s['ratio_jinja_to_baseline']:.2f}); whole generation (two targets, writes, regions, record) "
          f"vs contexts + string formatting: ratio {s['ratio_generate_to_baseline_pipeline']:.2f}")
    Path(args.json).write_text(json.dumps(figures, indent=1, sort_keys=True) + "\n")
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
