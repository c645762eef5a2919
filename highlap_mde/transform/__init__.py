"""Robot tasks and skill primitives (§IV): model-to-model transformations from a plan.

* :func:`classify` — the hyperarcs of a plan -> a ``task.TaskProgram`` of typed
  ``RobotTask`` 5-tuples (Fig. 5, Table I), each with a trace link to its hyperarc;
* :func:`decompose` — every task bound to the skill library's template of its type
  -> ``SkillPrimitive`` 6-tuples with a trace link to their template (Table II);
* :func:`load_library` — the skill library model (``generators/skill_library.xmi``);
* :func:`report_context` — the Table II rows of a program (rendered by
  :func:`highlap_mde.codegen.documents.render_report`);
* :func:`render` (in :mod:`.expressions`) — a condition as Table II text.
"""

from highlap_mde.transform.classify import RULES, TYPE_NAMES, TransformWarning, classify
from highlap_mde.transform.decompose import decompose
from highlap_mde.transform.library import default_library_path, load_library
from highlap_mde.transform.report import program_document, report_context, task_document

__all__ = [
    "classify",
    "decompose",
    "load_library",
    "default_library_path",
    "report_context",
    "program_document",
    "task_document",
    "RULES",
    "TYPE_NAMES",
    "TransformWarning",
]
