"""The pyecore internals that reading and writing XMI needs, in one place.

pyecore (0.15) has no public API for two things EMF interchange depends on:

* an element's ``xmi:id``: pyecore's own XMI reader and writer keep it in the private
  ``EObject._internal_id``, and the canonical serializer (:mod:`.resource`) must read
  the ids a user's file had and give new ones to new elements;
* the href of a cross-document proxy that does not resolve (``EProxy._proxy_path``),
  which a diagnostic names and an unresolved reference is saved back as;
* a feature's value without the empty holder that ``getattr`` creates for a feature
  never read (the streaming writer reads every feature of every element once).

This module is the only one in the package that touches pyecore's private
attributes, so that a pyecore release that renames them breaks here, visibly, and
nowhere else. Everything else uses the public API: ``eIsSet`` for "was this attribute
set", ``EProxy.force_resolve()`` (which returns the element) for what a proxy stands for.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from pyecore.ecore import EProxy

__all__ = ["xmi_id", "set_xmi_id", "proxy_href", "real", "feature_value", "feature_values"]


def xmi_id(obj: Any) -> str | None:
    """The element's ``xmi:id`` as loaded or assigned, None when it has none."""
    value = obj._internal_id
    return str(value) if value else None


_OWN = object()


def set_xmi_id(obj: Any, value: str | None, resource: Any = _OWN) -> None:
    """Give the element the ``xmi:id`` ``value`` and register it with the element's
    resource, as pyecore's reader does, so that ``#value`` references resolve.
    ``resource``: the element's resource when the caller knows it already (that of its
    root: pyecore finds it by walking up the containers)."""
    obj._internal_id = value
    if resource is _OWN:
        resource = obj.eResource
    if value and resource is not None:
        resource.uuid_dict[value] = obj


def proxy_href(proxy: EProxy) -> str:
    """The reference text (``other.xmi#id`` or a fragment) a proxy was read from."""
    return str(proxy._proxy_path)


def real(obj: Any) -> Any:
    """The element itself behind a proxy (resolving it; pyecore raises when it cannot),
    else ``obj``."""
    if isinstance(obj, EProxy):
        return obj.force_resolve()
    return obj


def feature_values(obj: Any, features: Sequence[tuple[str, bool]]) -> list[Any]:
    """:func:`feature_value` of each (name, many) of ``features``, in one call."""
    held = obj.__dict__
    out = []
    for name, many in features:
        holder = held.get(name)
        out.append((() if many else None) if holder is None else holder if many else holder._get())
    return out


def feature_value(obj: Any, name: str, many: bool) -> Any:
    """What ``obj.eGet(name)`` returns, read from the element's value holder (pyecore keeps
    one per feature in the instance ``__dict__``, created on first access): ``()`` for a
    many-valued feature never accessed, ``None`` for a single one."""
    holder = obj.__dict__.get(name)
    if holder is None:
        return () if many else None
    return holder if many else holder._get()
