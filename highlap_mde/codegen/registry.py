"""The targets by name: the built-in ones (:mod:`highlap_mde.codegen.builtin`) and any
that :func:`register` adds (a later registration replaces an earlier one)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from highlap_mde.codegen.builtin import BUILTIN
from highlap_mde.codegen.engine import Generator
from highlap_mde.errors import CodegenError

__all__ = ["register", "targets", "target"]

#: makes the generator of a target from what the generators of one run share
Factory = Callable[[dict[Any, Any] | None], Generator]

_TARGETS: dict[str, Factory] = dict(BUILTIN)


def register(name: str, factory: Factory) -> None:
    """Register a target by name (a later registration replaces an earlier one)."""
    _TARGETS[name] = factory


def targets() -> list[str]:
    """The names of the registered targets, sorted."""
    return sorted(_TARGETS)


def target(name: str, shared: dict[Any, Any] | None = None) -> Generator:
    """The generator of the target ``name``; a :class:`CodegenError` names the known ones.
    ``shared`` is what the generators of one run share."""
    if name not in _TARGETS:
        raise CodegenError(f"unknown target '{name}'; the targets are: {', '.join(targets())}")
    return _TARGETS[name](shared)
