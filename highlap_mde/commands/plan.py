"""``highlap plan``: plan every feasible assembly sequence of an assembly model into an AND/OR graph and pick the best plan (section III)."""

from __future__ import annotations

import argparse
import gc
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from highlap_mde.commands._common import Log, Outcome, model_name, output_dir
from highlap_mde.errors import PlanningError, ValidationError

NAME = "plan"
HELP = "plan every feasible assembly sequence of an assembly model into an AND/OR graph and pick the best plan (section III)"

DEFAULT_OUTPUT = Path("highlap-out")
_T = TypeVar("_T")
#: larger AND/OR graphs get a DOT file but no SVG (Graphviz's layout time explodes)
SVG_MAX_HYPERARCS = 2000
#: larger AND/OR graphs get no SVG: it would not be legible (Cranfield's 174 nodes drew 28,433 pt wide);
#: the interactive <name>.andor.html shows every graph
SVG_MAX_NODES = 40
#: seconds Graphviz may take for the SVG
SVG_TIMEOUT = 120


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("model", metavar="MODEL", help="the input model file (*.assembly.xmi)")
    parser.add_argument("-o", "--output", metavar="DIR",
                        help="the output folder (default: ./highlap-out/<name>/ in the current folder); "
                             "it receives <name>.andor.xmi, <name>.plan.txt (Fig. 6), <name>.andor.dot and, "
                             "<name>.plan.dot (the best plan as an assembly tree), <name>.andor.html (the whole graph, "
                             "interactive) and, when Graphviz 'dot' is installed, <name>.plan.svg and (for graphs "
                             f"of at most {SVG_MAX_NODES} nodes) <name>.andor.svg")
    parser.add_argument("-k", "--k-best", type=int, default=1, metavar="K",
                        help="keep the K best plans in the AND/OR graph (default 1)")
    parser.add_argument("-w", "--weight", action="append", default=[], metavar="CRITERION=VALUE",
                        help="override a cost weight (stability, separability, parallelism, directionality, "
                             "reorientations); repeatable; default: the model's CostWeights, else 1")
    parser.add_argument("--connectivity-only", action="store_true",
                        help="no geometry and no stability: every connected cut is a hyperarc (for counting; "
                             "stabilities are then not analysed and not set)")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--best-only", action="store_true",
                      help="search the best plan top-down with branch-and-bound instead of building the whole "
                           "AND/OR graph (the default above 12 parts); the graph then holds that plan only and "
                           "the plans are not counted")
    mode.add_argument("--full", action="store_true",
                      help="build the whole AND/OR graph and count its plans, whatever the size")
    parser.add_argument("--write-contacts", action="store_true",
                        help="also write the assembly with the derived physical contacts (derived=true) as "
                             "<name>.assembly.xmi into the output folder, for viewing in Eclipse; the AND/OR "
                             "graph then refers to that copy")


def _weights(items: list[str]) -> dict[str, float]:
    from highlap_mde.planning.costs import CRITERIA

    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or key not in CRITERIA:
            raise PlanningError(f"--weight {item!r}: expected CRITERION=VALUE with CRITERION one of "
                                f"{', '.join(CRITERIA)}")
        try:
            out[key] = float(value)
        except ValueError as exc:
            raise PlanningError(f"--weight {item!r}: {value!r} is not a number") from exc
        if out[key] < 0:
            raise PlanningError(f"--weight {item!r}: a weight must not be negative")
    return out


def _ssr(s: Any) -> str:
    from highlap_mde.geometry.contacts import ssr_text

    return ssr_text(s)


def _names(node: Any) -> list[str]:
    return [c.name for c in node.components]


def run(args: argparse.Namespace, log: Log) -> Outcome:
    # Python's cyclic garbage collector waits until the command ends: what it makes (the
    # imported modules, the model, the planner's caches, the AND/OR graph and its
    # documents) stays alive to the end, so its collections (about 240 on Cranfield,
    # 0.1-0.15 s of CPU) would walk every object again and free nothing. Where the
    # command is the whole program, the collector never walks them (see the end)
    paused = gc.isenabled()
    if paused:
        gc.disable()
    try:
        return _run(args, log)
    finally:
        if paused:
            if getattr(args, "process_ends", False):
                # the process ends with the command: the first collection after the pause
                # would walk everything made here, and the one at the exit everything
                # again (together 0.1-0.15 s of CPU on Cranfield), to free some cycles
                # that the exit frees anyway; frozen, the collector leaves them alone
                gc.freeze()
            gc.enable()


def _run(args: argparse.Namespace, log: Log) -> Outcome:
    from highlap_mde.geometry.contacts import check_contacts, write_contacts
    from highlap_mde.geometry.validation import checks_in_child, has_errors
    from highlap_mde.model.resource import ModelSet, write_atomic
    from highlap_mde.planning import PlanOptions, plan_with_result
    from highlap_mde.transform.report import plan_step_text

    model = Path(args.model)
    weights = _weights(args.weight)
    if args.k_best < 1:
        raise PlanningError("--k-best must be at least 1")
    models = ModelSet()
    # the model's checks run in a child process while this one plans (where a child can
    # be forked); their errors come first, as if they had run before the planning, and
    # before any file is written. The child also checks the derived contacts against the
    # meshes (the planner's warnings), so that this process makes no meshes (nor imports
    # trimesh) at all
    pending, in_background = checks_in_child(model, models, contacts=True)
    checked: list[Any] = []

    def valid() -> None:
        if not checked:
            checked.append(pending())
        diagnostics = checked[0][0]
        if has_errors(diagnostics):
            errors = [d for d in diagnostics if d.severity == "error"]
            raise ValidationError(f"{model}: {len(errors)} error(s); nothing was written", str(model),
                                  errors[0].line, diagnostics=diagnostics)

    if not in_background:
        valid()  # checked already: an invalid model is not planned

    name = model_name(model)
    out = output_dir(model, args.output)
    t0 = time.perf_counter()
    best_only = True if args.best_only else False if args.full else None
    progress = _ProgressLine() if not args.json and sys.stderr.isatty() else None
    options = PlanOptions(connectivity_only=args.connectivity_only, weights=weights or None, k_best=args.k_best,
                          progress=progress, best_only=best_only, check_contacts=not in_background)
    try:
        try:
            assembly = models.load(model, expected="assembly.Assembly")
            graph, result = plan_with_result(assembly, options)
        finally:
            if progress is not None:
                progress.done()
    except BaseException:
        valid()  # an invalid model is reported as such, not by what planning it then met
        raise
    valid()
    if in_background and not args.connectivity_only:
        # the contact warnings the planner would have found: the child's, or (where it did
        # not check them) found here
        warnings = checked[0][1]
        result.warnings = warnings if warnings is not None else check_contacts(result.contacts)
    seconds = time.perf_counter() - t0
    if not graph.plans:
        raise PlanningError(f"{model}: no feasible assembly plan: the AND/OR graph has {len(graph.nodes)} nodes "
                            f"and {len(graph.hyperarcs)} hyperarcs but the whole product cannot be reached; "
                            f"check the relations and the geometry", str(model),
                            diagnostics=result.infeasible)
    # the documents are made before the first file is written: a failure leaves no partial output
    documents = _documents(graph, name, connectivity_only=args.connectivity_only)
    if args.write_contacts and (out / f"{name}.assembly.xmi").resolve() == model.resolve():
        raise PlanningError(f"--write-contacts would overwrite the input model {model}; choose another "
                            f"output folder with -o", str(model))
    # Graphviz lays the pictures out in its own process while the XMI is written (a
    # missing or failing dot is a note, never an error, so no file depends on it)
    pending_svgs = _in_background(_svgs, len(graph.nodes), len(graph.hyperarcs), name, documents)
    written = []
    if args.write_contacts:
        write_contacts(assembly, result_contacts(result))
        written.append(models.save(assembly, out / f"{name}.assembly.xmi"))
    written.append(models.save(graph, out / f"{name}.andor.xmi"))
    svgs, svg_notes = pending_svgs()
    for file_name, data in {**documents, **svgs}.items():
        write_atomic(out / file_name, data)
        written.append(out / file_name)
    svg_note = "; ".join(svg_notes)
    best = graph.plans[0]
    best_plan = []
    for h in best.hyperarcs:
        best_plan.append({
            "number": h.number,
            "parent": _names(h.parent),
            "active": _names(h.active),
            "passive": _names(h.passive),
            "ssr": [_ssr(s) for s in h.ssrs],
            "lds": h.localDepartSpace.name,
            "depart": [float(x) for x in h.departDirection],
            "stability": None if args.connectivity_only or h.stability is None else h.stability.name,
            "node_cost": float(h.parent.nodeCost),
            "arc_cost": float(h.arcCost),
        })
    document = {
        "ok": True,
        "model": str(model),
        "output": [str(p) for p in written],
        "nodes": len(graph.nodes),
        "hyperarcs": len(graph.hyperarcs),
        "plans": None if graph.planCount is None else int(graph.planCount),
        "mode": result.stats.get("mode", "full"),
        # the best-plan search: proven best (gap 0), or the gap to its proven lower bound
        "exact": result.stats.get("exact", True),
        "optimality_gap": result.stats.get("optimality_gap", 0.0),
        "seconds": round(seconds, 4),
        "timings": {k: round(v, 4) for k, v in result.timings.items()},
        "weights": result.weights,
        "best_cost": float(best.totalCost),
        "best_plan": best_plan,
        "warnings": [d.as_dict() for d in result.warnings],
    }
    if svg_note:
        document["note"] = svg_note
    lines = [str(d) for d in result.warnings]
    counted = f"{graph.planCount} plans" if graph.planCount is not None else "plans not counted (best plan only)"
    lines.append(f"{model}: {len(graph.nodes)} nodes, {len(graph.hyperarcs)} hyperarcs, {counted} "
                 f"in {seconds:.2f} s; best plan cost {best.totalCost:.5f}:")
    if not result.stats.get("exact", True):
        lines.append(f"  (the search stopped at its limit of subassemblies: this plan is at most "
                     f"{result.stats['optimality_gap']:.5f} above the best, whose cost is at least "
                     f"{result.stats['lower_bound']:.5f})")
    for k, step in enumerate(best_plan, start=1):
        lines.append("  " + plan_step_text(k, step["active"], step["passive"], step["lds"], step["depart"],
                                           step["stability"]))
    lines += [f"wrote {p}" for p in written]
    if svg_note:
        lines.append(svg_note)
    return Outcome(document, "\n".join(lines), 0)


class _ProgressLine:
    """Progress of a long plan on one terminal line of stderr, rewritten in place."""

    def __init__(self) -> None:
        self.shown = False

    def __call__(self, message: str) -> None:
        sys.stderr.write(f"\r{message}\x1b[K")
        sys.stderr.flush()
        self.shown = True

    def done(self) -> None:
        if self.shown:
            sys.stderr.write("\n")
            sys.stderr.flush()


def _documents(graph: Any, name: str, connectivity_only: bool = False) -> dict[str, bytes]:
    """The text files of a plan, by file name: Fig. 6, the AND/OR graph's DOT, the plan
    tree's DOT and the interactive page of the AND/OR graph."""
    from highlap_mde.codegen.documents import render_dot, render_plan_text
    from highlap_mde.codegen.pictures import render_andor_page, render_plan_tree, task_labels

    labels = {} if connectivity_only else task_labels(graph)
    return {f"{name}.plan.txt": render_plan_text(graph).encode(),
            f"{name}.andor.dot": render_dot(graph).encode(),
            f"{name}.plan.dot": render_plan_tree(graph, labels).encode(),
            f"{name}.andor.html": render_andor_page(graph, labels).encode()}


def _in_background(fn: Callable[..., _T], *args: Any) -> Callable[[], _T]:
    """``fn(*args)`` started in a thread; the returned function waits for its result (or
    raises its exception). For work that waits on another process, such as Graphviz."""
    box: dict[str, Any] = {}

    def work() -> None:
        try:
            box["result"] = fn(*args)
        except BaseException as exc:  # handed to the caller by result()
            box["error"] = exc

    thread = threading.Thread(target=work, name="highlap-svg", daemon=True)
    thread.start()

    def result() -> _T:
        thread.join()
        if "error" in box:
            raise box["error"]
        value: _T = box["result"]
        return value

    return result


def _svgs(nodes: int, hyperarcs: int, name: str, documents: dict[str, bytes]) -> tuple[dict[str, bytes], list[str]]:
    """The SVGs Graphviz draws (the plan tree; the whole AND/OR graph of ``nodes`` nodes and
    ``hyperarcs`` hyperarcs only while it is legible) and the notes on those it did not draw."""
    from highlap_mde.codegen.graphviz import render_svg

    svgs: dict[str, bytes] = {}
    svg, note = render_svg(documents[f"{name}.plan.dot"].decode(), timeout=SVG_TIMEOUT)
    if svg is None:  # no Graphviz (or it failed): the DOT files are there to render
        return svgs, [f"{note} (the DOT files are written)"]
    svgs[f"{name}.plan.svg"] = svg
    if nodes > SVG_MAX_NODES:
        return svgs, [f"the AND/OR graph has {nodes} nodes, too many for a legible SVG (at most "
                      f"{SVG_MAX_NODES}): see {name}.andor.html (interactive) and the plan tree {name}.plan.svg"]
    if hyperarcs > SVG_MAX_HYPERARCS:
        return svgs, [f"the AND/OR graph has {hyperarcs} hyperarcs, more than Graphviz lays out in "
                      f"reasonable time ({SVG_MAX_HYPERARCS}): no SVG; see {name}.andor.html"]
    svg, note = render_svg(documents[f"{name}.andor.dot"].decode(), fast=True, timeout=SVG_TIMEOUT)
    if svg is None:
        return svgs, [note]
    svgs[f"{name}.andor.svg"] = svg
    return svgs, []


def result_contacts(result: Any) -> list[Any]:
    """The contacts the planner used (given or derived)."""
    return list(getattr(result, "contacts", []))


COMMAND = (NAME, HELP, add_arguments, run)
