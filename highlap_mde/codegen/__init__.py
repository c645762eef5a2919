"""Model-to-text generation with jinja2 templates from ``generators/`` (one folder per target).

:func:`generate` runs registered targets (:func:`targets`) for a task program;
each :class:`Generator` owns :class:`Task` s making one artefact from one template;
:func:`write_artefacts` writes incrementally and atomically, keeps user-code
regions and refuses hand-edited generated parts unless forced.
"""

from highlap_mde.codegen.engine import (
    MANIFEST,
    Artefact,
    GenerationResult,
    Generator,
    Task,
    write_artefacts,
)
from highlap_mde.codegen.generate import generate, load_program
from highlap_mde.codegen.registry import register, target, targets
from highlap_mde.codegen.templates import environment, render

__all__ = [
    "MANIFEST",
    "Artefact",
    "GenerationResult",
    "Generator",
    "Task",
    "environment",
    "generate",
    "load_program",
    "register",
    "render",
    "target",
    "targets",
    "write_artefacts",
]
