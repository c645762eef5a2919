"""The stages' documents as text: the planning and transform stages return data,
this module renders it through the shared jinja2 environment (templates in
``generators/<target>/``).

* :func:`render_plan_text` — the HighLAP text of a plan (Fig. 6) from
  :func:`highlap_mde.planning.output.plan_blocks` (``generators/highlap_text``);
* :func:`render_dot` — the AND/OR graph as Graphviz DOT from
  :func:`highlap_mde.planning.output.dot_context` (``generators/andor_dot``): OR nodes
  as boxes, each hyperarc as a small junction joined to its parent and to both
  children, the chosen plan in bold;
* :func:`render_report` — the Table II tables of a task program from
  :func:`highlap_mde.transform.report.report_context` (``generators/task_report``).
"""

from __future__ import annotations

from typing import Any

from highlap_mde.codegen.templates import render
from highlap_mde.planning.output import dot_context, plan_blocks
from highlap_mde.transform.report import report_context

__all__ = ["render_plan_text", "render_dot", "render_report", "REPORT_TARGET", "REPORT_TEMPLATES"]

#: the generator target (folder of generators/) of the report and its templates by format
REPORT_TARGET = "task_report"
REPORT_TEMPLATES = {"md": "tasks.md.j2", "html": "tasks.html.j2"}


def render_plan_text(graph: Any, plan: Any = None) -> str:
    """The HighLAP textual output (Fig. 6) of a plan of the graph (default: the best)."""
    return render("highlap_text", "plan.txt.j2", blocks=plan_blocks(graph, plan))


def render_dot(graph: Any) -> str:
    """The AND/OR graph as Graphviz DOT (the best plan highlighted)."""
    return render("andor_dot", "andor.dot.j2", **dot_context(graph))


def render_report(program: Any, fmt: str = "md", orphaned: list[dict[str, Any]] | None = None) -> str:
    """The Table II report of every task of ``program`` (``fmt``: ``md`` or ``html``);
    ``orphaned``: the documents of hand-written tasks the plan no longer has."""
    if fmt not in REPORT_TEMPLATES:
        raise ValueError(f"unknown report format {fmt!r}; one of {', '.join(REPORT_TEMPLATES)}")
    return render(REPORT_TARGET, REPORT_TEMPLATES[fmt], **report_context(program), orphaned=orphaned or [])
