"""Semantic checks of a loaded model (placeholder, filled by validation)."""

from __future__ import annotations

from typing import Any

from highlap_mde.errors import Diagnostic

__all__ = ["check_semantics"]


def check_semantics(root: Any) -> list[Diagnostic]:
    return []
