"""Helpers shared by the tests: where the repository is, the Java EMF round-trip
program, CI-aware skipping, and the structural comparator of two models.

Imported by ``tests/conftest.py`` (which wraps them in fixtures) and by test modules
as ``from emf.support import ...`` (``tests/`` is on ``sys.path`` under pytest).
"""

from __future__ import annotations

import math
import os
import subprocess
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from pyecore.ecore import EObject, EProxy

from highlap_mde.model.pyecore_adapter import real, xmi_id

__all__ = ["REPO", "EMF_SOURCE", "EMF_JARS", "in_ci", "skip_or_fail", "system_tool", "EmfResult", "EmfTool",
           "element_path", "model_difference"]

REPO = Path(__file__).resolve().parents[2]
EMF_SOURCE = REPO / "tests" / "emf" / "EmfRoundTrip.java"
EMF_JARS = tuple(Path("/usr/share/java") / name for name in (
    "eclipse-emf-common.jar", "eclipse-emf-ecore.jar", "eclipse-emf-ecore-xmi.jar"))


def in_ci() -> bool:
    """Whether the suite runs under CI (``CI=true``, also 1 or yes): missing tools fail instead of skipping."""
    return os.environ.get("CI", "").strip().lower() in ("true", "1", "yes")


def skip_or_fail(reason: str) -> None:
    """Skip with ``reason``, or fail with it under CI."""
    if in_ci():
        pytest.fail(f"{reason} (CI=true: this test must run, not skip)", pytrace=False)
    pytest.skip(reason)


def system_tool(program: str, package: str, purpose: str) -> str:
    """The path of ``program`` on PATH; else skip (fail under CI) naming the Debian ``package``."""
    import shutil

    found = shutil.which(program)
    if found is None:
        skip_or_fail(f"'{program}' is not on PATH: install Debian's {package} to {purpose}")
    assert found is not None
    return found




# --------------------------------------------------------------------------- Java EMF


@dataclass(frozen=True)
class EmfResult:
    """What one run of the EMF program printed, and its exit status."""

    returncode: int
    output: str
    command: Sequence[str]

    def lines(self, kind: str) -> list[str]:
        """The output lines of one kind (``DIAGNOSTIC``, ``UNRESOLVED``, ``SAVED``...)."""
        return [line for line in self.output.splitlines() if line.startswith(kind + " ")]

    @property
    def errors(self) -> list[str]:
        return [line for line in self.output.splitlines()
                if line.startswith(("DIAGNOSTIC ERROR", "UNRESOLVED", "EXCEPTION"))]


@dataclass(frozen=True)
class EmfTool:
    """The compiled EMF round-trip program."""

    java: str
    classpath: str

    def run(self, models: Sequence[Path], base: Path, out: Path,
            metamodel: Path | None = None, schema_location: bool = False) -> EmfResult:
        """Load ``models`` (under ``base``), validate, save under ``out``.

        With ``schema_location`` the metamodel is not registered: EMF must find the
        packages through each file's ``xsi:schemaLocation``, as Eclipse's reflective
        editor does.
        """
        command = [self.java, "-cp", self.classpath, "EmfRoundTrip",
                   "--metamodel", str(metamodel or REPO / "metamodel"),
                   "--base", str(base), "--out", str(out)]
        if schema_location:
            command.append("--schema-location")
        command += [str(m) for m in models]
        proc = subprocess.run(command, capture_output=True, text=True, timeout=300)
        return EmfResult(proc.returncode, proc.stdout + proc.stderr, command)




# --------------------------------------------------------------------------- comparing models


def _real(obj: Any) -> Any:
    """The object behind a (resolved) proxy."""
    return real(obj)


def _step(obj: EObject) -> str:
    feat = obj.eContainmentFeature()
    container = obj.eContainer()
    for key in ("name", "label"):
        f = obj.eClass.findEStructuralFeature(key)
        if f is not None and not f.many and obj.eGet(f):
            return f"{feat.name}[{obj.eGet(f)}]"
    if feat.many:
        return f"{feat.name}[{list(container.eGet(feat)).index(obj)}]"
    return feat.name


def element_path(obj: EObject) -> str:
    """Path of an element in its document: ``/components[Base]/features[Face1]/frame``,
    list positions where there is no name (``/relations[0]``)."""
    steps: list[str] = []
    obj = _real(obj)
    while isinstance(obj.eContainer(), EObject):
        steps.append(_step(obj))
        obj = obj.eContainer()
    return "/" + "/".join(reversed(steps))


def _identity(obj: Any, roots: tuple[Path, Path], side: int) -> str:
    """A reference target as (document relative to its side's root folder, element path)."""
    if obj is None:
        return "None"
    obj = _real(obj)
    if isinstance(obj, EProxy) or not isinstance(obj, EObject):
        return f"<unresolved {obj!r}>"
    resource = obj.eResource
    where = "<no resource>"
    if resource is not None:
        file = Path(resource.uri.plain).resolve()
        try:
            where = file.relative_to(roots[side].resolve()).as_posix()
        except ValueError:
            where = file.as_posix()
    return f"{where}#{element_path(obj)}"


def _same_value(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    if hasattr(a, "name") and hasattr(b, "name") and not isinstance(a, EObject):
        return bool(a.name == b.name)  # enum literals of two loads of the metamodel
    return bool(a == b and type(a) is type(b))


def _values(obj: EObject, feat: Any) -> list[Any]:
    value = obj.eGet(feat)
    if feat.many:
        return list(value)
    return [] if value is None else [value]


def model_difference(a: EObject, b: EObject, roots: tuple[Path, Path] | None = None,
                     ids: bool = True) -> str | None:
    """The first difference between two model trees, or None when they are equal.

    Compares the class of every element, every attribute value (by value: an unset
    attribute equals one set to its default; floats exactly), every containment
    recursively (in order), every non-containment reference by the identity of its
    targets (document relative to ``roots`` plus the target's element path), and with
    ``ids`` the ``xmi:id`` of every element. The message starts with the model path
    of the difference.
    """
    roots = roots or (Path("/"), Path("/"))

    def walk(x: EObject, y: EObject, path: str) -> Iterator[str]:
        x, y = _real(x), _real(y)
        cx, cy = x.eClass, y.eClass
        if (cx.name, cx.ePackage.nsURI) != (cy.name, cy.ePackage.nsURI):
            yield f"{path}: class {cx.ePackage.name}.{cx.name} != {cy.ePackage.name}.{cy.name}"
            return
        if ids and xmi_id(x) != xmi_id(y):
            yield f"{path}: xmi:id {xmi_id(x)!r} != {xmi_id(y)!r}"
            return
        for feat in cx.eAllStructuralFeatures():
            if feat.derived or feat.transient:
                continue
            vx, vy = _values(x, feat), _values(y, feat)
            is_ref = hasattr(feat, "containment")
            if not is_ref:
                if len(vx) != len(vy) or not all(_same_value(p, q) for p, q in zip(vx, vy, strict=True)):
                    shown_x = [getattr(v, "name", v) for v in vx]
                    shown_y = [getattr(v, "name", v) for v in vy]
                    yield f"{path}: attribute '{feat.name}' {shown_x!r} != {shown_y!r}"
                    return
            elif feat.containment:
                if len(vx) != len(vy):
                    yield f"{path}: containment '{feat.name}' has {len(vx)} != {len(vy)} elements"
                    return
                for cx_, cy_ in zip(vx, vy, strict=True):
                    yield from walk(cx_, cy_, f"{path.rstrip('/')}/{_step(_real(cx_))}")
            else:
                ix = [_identity(t, roots, 0) for t in vx]
                iy = [_identity(t, roots, 1) for t in vy]
                if ix != iy:
                    yield f"{path}: reference '{feat.name}' {ix!r} != {iy!r}"
                    return

    return next(walk(a, b, "/"), None)
