"""Structural checks of an XMI file against the metamodel (placeholder, filled by validation)."""

from __future__ import annotations

from typing import Any

from highlap_mde.errors import Diagnostic
from highlap_mde.model.metamodel import Metamodel

__all__ = ["check_structure"]


def check_structure(tree: Any, file: str, mm: Metamodel, expected: str | None = None) -> list[Diagnostic]:
    return []
