"""``validate(path)``: every structural and semantic diagnostic of a model file.

Structural checks (:mod:`highlap_mde.model.structure`) run on the XML against the
metamodel, so a broken file is reported with its lines before pyecore sees it;
semantic checks (:mod:`highlap_mde.model.semantics`) run on the loaded model.
Validators collect all diagnostics rather than stopping at the first.
"""

from __future__ import annotations

import os

from highlap_mde.errors import Diagnostic, HighlapError
from highlap_mde.model.resource import ModelSet

__all__ = ["validate", "has_errors"]


def validate(path: str | os.PathLike[str], models: ModelSet | None = None) -> list[Diagnostic]:
    """All diagnostics of the model in ``path`` (an empty list for a clean model)."""
    models = models or ModelSet()
    try:
        root = models.load(path)
    except HighlapError as exc:
        return exc.as_diagnostics()
    from highlap_mde.model.semantics import check_semantics

    return check_semantics(root)


def has_errors(diagnostics: list[Diagnostic]) -> bool:
    return any(d.severity == "error" for d in diagnostics)
