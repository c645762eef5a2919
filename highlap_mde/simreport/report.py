"""The simulation report: ``report.json`` and ``report.html`` beside it.

The JSON document (units in the key names or stated here)::

    {"ok": true,                       every task ok and every measured part in place
     "program": "cranfield", "backend": "workcell", "seed": 0,
     "noise": {"position_mm": 0, "angle_deg": 0, "locate_mm": 0},
     "tasks": [{"name", "type", "ok", "status", "message", "sim_seconds", "peak_force" (N),
                "peak_torque" (N m), "search_steps", "plot", "keyframe",
                "primitives": [{"label", "action", "target", "status", "condition",
                                "sim_seconds", "steps", "peak_force", "peak_torque", "message"}]}],
     "not_run": ["RT_5", ...],
     "parts": [{"name", "position_error_mm", "angle_error_deg", "dropped", "in_place"}],
     "parts_measured": true,
     "failure": {"task", "primitive", "status", "condition", "message"} or null,
     "sim_seconds", "wall_seconds", "real_time_factor", "peak_force", "files": [{"path", "bytes"}]}

``condition`` is the goal term that ended the primitive (``fired``), or for a
start failure the start term that was false. ``real_time_factor`` is sim time
over the wall time of the run without the time spent rendering pictures.
"""

from __future__ import annotations

import html
import json
from pathlib import Path
from typing import Any

from highlap_mde.runtime.pose import norm
from highlap_mde.runtime.report import PrimitiveOutcome, ProgramReport, TaskReport
from highlap_mde.simreport.pictures import atomic_write
from highlap_mde.simreport.recorder import TaskTrace, primitive_spans
from highlap_mde.simreport.scene import PartState

__all__ = ["task_entry", "part_entry", "failure_of", "write_report", "render_html", "condition_of"]

_START_PREFIX = "is false: "


def condition_of(outcome: PrimitiveOutcome) -> str:
    """The condition that decided the outcome: the goal term that fired, or the false start term."""
    if outcome.fired:
        return outcome.fired
    if _START_PREFIX in outcome.message:
        return outcome.message.split(_START_PREFIX, 1)[1]
    return outcome.message


def _r(x: float, digits: int = 4) -> float:
    return round(float(x), digits)


def task_entry(trace: TaskTrace | None, report: TaskReport) -> dict[str, Any]:
    """The report entry of one task (its samples give sim time and the peak torque)."""
    spans = primitive_spans(trace, report) if trace is not None else None
    primitives: list[dict[str, Any]] = []
    for i, o in enumerate(report.outcomes):
        torque = 0.0
        if spans is not None and trace is not None:
            a, b = spans[i]
            torque = max((norm(s.torque) for s in trace.samples[a:b]), default=0.0)
        primitives.append({"label": o.label, "action": o.action, "target": o.target, "status": str(o.status),
                           "condition": condition_of(o), "sim_seconds": _r(o.sim_time), "steps": o.steps,
                           "peak_force": _r(o.peak_force, 3), "peak_torque": _r(torque, 4),
                           "message": o.message})
    sim = (trace.samples[-1].time - trace.samples[0].time if trace is not None and len(trace.samples) > 1
           else sum(o.sim_time for o in report.outcomes))
    task = trace.task if trace is not None else None
    return {"name": report.task, "type": task.type if task else "", "ok": report.ok, "status": str(report.status),
            "message": report.message, "sim_seconds": _r(sim),
            "peak_force": max((float(p["peak_force"]) for p in primitives), default=0.0),
            "peak_torque": max((float(p["peak_torque"]) for p in primitives), default=0.0),
            "search_steps": sum(1 for o in report.outcomes if o.target == "hole_next"),
            "primitives": primitives}


def part_entry(part: PartState) -> dict[str, Any]:
    return {"name": part.name, "position_error_mm": _r(part.position_error_mm, 3),
            "angle_error_deg": _r(part.angle_error_deg, 3), "dropped": part.dropped, "in_place": part.in_place}


def failure_of(report: ProgramReport) -> dict[str, Any] | None:
    """The failing task and primitive with its status and condition, None when every task ran ok."""
    for task in report.tasks:
        if task.ok:
            continue
        last = task.outcomes[-1] if task.outcomes else None
        return {"task": task.task, "primitive": last.label if last else "", "status": str(task.status),
                "condition": condition_of(last) if last else "", "message": task.message}
    return None


def write_report(document: dict[str, Any], folder: Path) -> list[Path]:
    """Write ``report.json`` and ``report.html`` into ``folder``; the two paths."""
    json_path, html_path = folder / "report.json", folder / "report.html"
    text = json.dumps(document, indent=1) + "\n"
    page = render_html(document)
    atomic_write(json_path, lambda tmp: tmp.write_text(text, encoding="utf-8"))
    atomic_write(html_path, lambda tmp: tmp.write_text(page, encoding="utf-8"))
    return [json_path, html_path]


def _cell(value: Any) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.3f}"
    return html.escape(str(value))


def _table(rows: list[dict[str, Any]], columns: list[tuple[str, str]]) -> str:
    head = "".join(f"<th>{html.escape(title)}</th>" for _, title in columns)
    body = []
    for row in rows:
        bad = row.get("ok") is False or row.get("status") not in (None, "ok") or row.get("in_place") is False
        cells = "".join(f"<td>{_cell(row.get(key, ''))}</td>" for key, _ in columns)
        body.append(f"<tr class=\"{'bad' if bad else 'ok'}\">{cells}</tr>")
    return f"<table><tr>{head}</tr>{''.join(body)}</table>"


def render_html(doc: dict[str, Any]) -> str:
    """A self-contained page of the report; pictures are linked relative to it."""
    title = f"Simulation of {doc.get('program', '')}: {'ok' if doc.get('ok') else 'FAILED'}"
    noise = doc.get("noise", {})
    parts = [f"<h1>{html.escape(title)}</h1>",
             f"<p>backend {_cell(doc.get('backend', ''))}, seed {_cell(doc.get('seed'))}, feeder noise "
             f"±{_cell(noise.get('position_mm', 0))} mm / ±{_cell(noise.get('angle_deg', 0))}°, locate noise "
             f"{_cell(noise.get('locate_mm', 0))} mm; sim {_cell(doc.get('sim_seconds', 0.0))} s in "
             f"{_cell(doc.get('wall_seconds', 0.0))} s wall: real-time factor "
             f"{_cell(doc.get('real_time_factor', 0.0))}; peak force {_cell(doc.get('peak_force', 0.0))} N</p>"]
    failure = doc.get("failure")
    if failure:
        parts.append(f"<p class=\"bad\">{_cell(failure['task'])}: '{_cell(failure['primitive'])}' ended "
                     f"<b>{_cell(failure['status'])}</b> on {_cell(failure['condition'])}</p>")
    parts.append("<h2>Tasks</h2>")
    parts.append(_table(doc.get("tasks", []), [("name", "task"), ("type", "type"), ("status", "status"),
                                               ("sim_seconds", "sim s"), ("peak_force", "peak N"),
                                               ("peak_torque", "peak N m"), ("search_steps", "search steps")]))
    if doc.get("not_run"):
        parts.append(f"<p>not run: {_cell(', '.join(doc['not_run']))}</p>")
    parts.append("<h2>Parts</h2>")
    if doc.get("parts_measured"):
        parts.append(_table(doc.get("parts", []), [("name", "part"), ("position_error_mm", "position error mm"),
                                                   ("angle_error_deg", "angle error °"), ("in_place", "in place"),
                                                   ("dropped", "dropped")]))
    else:
        parts.append("<p>this backend does not measure part poses</p>")
    for task in doc.get("tasks", []):
        parts.append(f"<h2 id=\"{html.escape(task['name'])}\">{html.escape(task['name'])} "
                     f"({html.escape(task['type'])}): {html.escape(task['status'])}</h2>")
        for key in ("plot", "keyframe"):
            if task.get(key):
                parts.append(f"<img src=\"{html.escape(task[key])}\" alt=\"{key} of {html.escape(task['name'])}\">")
        parts.append(_table(task["primitives"], [("label", "primitive"), ("action", "action"),
                                                 ("target", "target"), ("status", "status"),
                                                 ("condition", "deciding condition"), ("sim_seconds", "sim s"),
                                                 ("steps", "steps"), ("peak_force", "peak N"),
                                                 ("peak_torque", "peak N m")]))
    if doc.get("video"):
        parts.append(f"<h2>Video</h2><img src=\"{html.escape(doc['video'])}\" alt=\"video of the run\">")
    style = ("body{font-family:sans-serif;margin:1.5em}table{border-collapse:collapse;margin:.5em 0}"
             "td,th{border:1px solid #bbb;padding:2px 6px;font-size:13px}tr.bad td,.bad{color:#b00}"
             "img{max-width:100%;display:block;margin:.5em 0}")
    return (f"<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{html.escape(title)}</title>"
            f"<style>{style}</style></head><body>\n" + "\n".join(parts) + "\n</body></html>\n")
