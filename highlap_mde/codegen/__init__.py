"""Model-to-text generation with jinja2 templates from ``generators/`` (one folder per target).

:func:`generate` runs registered targets (:func:`targets`) for a task program;
each :class:`Generator` owns :class:`Task` s making one artefact from one template;
:func:`write_artefacts` writes incrementally and atomically, keeps user-code
regions and refuses hand-edited generated parts unless forced.

The names are imported from their modules when first asked for: ``highlap plan`` renders
its documents with :mod:`~highlap_mde.codegen.templates` without loading the generators.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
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

#: exported name -> the module that defines it
_FROM = {
    "MANIFEST": "engine", "Artefact": "engine", "GenerationResult": "engine", "Generator": "engine",
    "Task": "engine", "write_artefacts": "engine",
    "generate": "generate", "load_program": "generate",
    "register": "registry", "target": "registry", "targets": "registry",
    "environment": "templates", "render": "templates",
}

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


def __getattr__(name: str) -> Any:
    module = _FROM.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
