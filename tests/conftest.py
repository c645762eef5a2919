"""Shared fixtures of the test suite.

* ``repo``: the repository root (a ``Path``).
* ``emf``: the Java Eclipse EMF round-trip program (``tests/emf/EmfRoundTrip.java``),
  compiled once per session; skips when no JDK or no EMF jars are installed, and
  fails instead under ``CI=true``.
* ``graphviz``: the path of Graphviz's ``dot``; skips when it is not installed, and
  fails instead under ``CI=true``.
* ``model_diff``: the structural comparator of two models
  (:func:`emf.support.model_difference`).

Helpers that test modules import live in ``tests/emf/support.py``.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from collections.abc import Callable
from pathlib import Path

import pytest
from emf.support import EMF_JARS, EMF_SOURCE, REPO, EmfTool, model_difference, skip_or_fail, system_tool


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture(scope="session")
def emf(tmp_path_factory: pytest.TempPathFactory) -> EmfTool:
    javac = shutil.which("javac")
    java = shutil.which("java")
    if javac is None or java is None:
        skip_or_fail("no JDK (javac/java not on PATH): install default-jdk-headless to run the EMF interop tests")
    missing = [str(j) for j in EMF_JARS if not j.is_file()]
    if missing:
        skip_or_fail(f"Eclipse EMF jars missing ({', '.join(missing)}): install libeclipse-emf-ecore-java "
                     "and libeclipse-emf-ecore-xmi-java to run the EMF interop tests")
    assert javac is not None and java is not None
    classes = tmp_path_factory.mktemp("emf-classes")
    classpath = os.pathsep.join(str(j) for j in EMF_JARS)
    proc = subprocess.run([javac, "-nowarn", "-d", str(classes), "-cp", classpath, str(EMF_SOURCE)],
                          capture_output=True, text=True, timeout=300)
    if proc.returncode != 0:
        pytest.fail(f"compiling {EMF_SOURCE.name} failed:\n{proc.stdout}{proc.stderr}", pytrace=False)
    return EmfTool(java, os.pathsep.join([str(classes), classpath]))


@pytest.fixture(scope="session")
def graphviz() -> str:
    """Graphviz's ``dot`` (Debian package ``graphviz``), which draws every SVG."""
    return system_tool("dot", "graphviz", "draw the SVG diagrams")


@pytest.fixture(scope="session")
def model_diff() -> Callable[..., str | None]:
    """:func:`model_difference` as a fixture."""
    return model_difference

