"""The wheel: it carries the data folders as package data and works installed outside the repo.

Builds the wheel into a temporary folder, checks its contents, installs it with
``--no-deps`` into a fresh venv outside the repository (the dependencies are made
visible through a ``.pth`` file that points at this interpreter's site-packages),
then runs that venv's ``highlap validate`` on the packaged Cranfield example from a
temporary working folder.
"""

from __future__ import annotations

import json
import os
import shutil
import site
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import pytest
from emf.support import REPO, skip_or_fail

DATA = ("metamodel", "generators", "sim", "examples")
EXAMPLE = Path("examples/cranfield/cranfield.assembly.xmi")


def _run(command: list[str], cwd: Path, timeout: float = 300, env: dict[str, str] | None = None
         ) -> subprocess.CompletedProcess[str]:
    proc = subprocess.run(command, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)
    return proc


def _check(proc: subprocess.CompletedProcess[str], what: str) -> str:
    if proc.returncode != 0:
        pytest.fail(f"{what} failed (exit {proc.returncode}): {' '.join(map(str, proc.args))}\n"
                    f"{proc.stdout}\n{proc.stderr}", pytrace=False)
    return proc.stdout


def _clean_env() -> dict[str, str]:
    """The environment without the variables that would point Python back at the repo."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    env["PYTHONNOUSERSITE"] = "1"
    return env


def _tracked(folder: str) -> list[str]:
    """The files of a data folder that a fresh clone has (git's list; the folder's files
    without caches when this is no git checkout)."""
    git = shutil.which("git")
    if git is not None:
        proc = _run([git, "ls-files", "-z", "--", folder], cwd=REPO)
        if proc.returncode == 0:
            return sorted(p for p in proc.stdout.split("\0") if p)
    return sorted(p.relative_to(REPO).as_posix() for p in (REPO / folder).rglob("*")
                  if p.is_file() and "__pycache__" not in p.parts)


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    proc = _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q",
                 "-w", str(out), str(REPO)], cwd=out, env=_clean_env())
    _check(proc, "building the wheel")
    wheels = list(out.glob("highlap_mde-*.whl"))
    assert len(wheels) == 1, f"expected one wheel in {out}: {os.listdir(out)}"
    return wheels[0]


def test_wheel_contents(wheel: Path) -> None:
    names = zipfile.ZipFile(wheel).namelist()
    tops = {n.split("/", 1)[0] for n in names}
    others = sorted(t for t in tops if t != "highlap_mde" and not t.endswith(".dist-info"))
    assert not others, f"unexpected top-level entries in the wheel: {others}"
    for folder in DATA:
        assert folder not in tops, f"the wheel has a top-level '{folder}' package"
        assert any(n.startswith(f"highlap_mde/_data/{folder}/") for n in names), \
            f"highlap_mde/_data/{folder} missing from the wheel"
    ecores = sorted(n for n in names if n.startswith("highlap_mde/_data/metamodel/") and n.endswith(".ecore"))
    assert ecores == [f"highlap_mde/_data/metamodel/{p}.ecore" for p in ("andor", "assembly", "task")]
    # every file of the data folders that a fresh clone has, at its packaged place
    missing = [f for folder in DATA for f in _tracked(folder) if f"highlap_mde/_data/{f}" not in names]
    assert not missing, f"data files missing from the wheel: {missing[:10]}"
    entry_points = next(n for n in names if n.endswith(".dist-info/entry_points.txt"))
    text = zipfile.ZipFile(wheel).read(entry_points).decode()
    assert "highlap = highlap_mde.cli:main" in text


@pytest.fixture(scope="module")
def installed(wheel: Path, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """(venv folder, its site-packages) with the wheel installed and no access to the repo."""
    venv = tmp_path_factory.mktemp("venv") / "env"
    _check(_run([sys.executable, "-m", "venv", str(venv)], cwd=venv.parent, env=_clean_env()),
           "creating a venv")
    python = venv / ("Scripts/python.exe" if os.name == "nt" else "bin/python")
    purelib = Path(_check(_run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               cwd=venv.parent, env=_clean_env()), "asking the venv for its site-packages").strip())
    # The dependencies, cheaply: this interpreter's site-packages as plain path entries
    # (after the venv's own; the .pth files in them, such as an editable install of the
    # repo, are not processed, so highlap_mde comes from the wheel).
    ours = [p for p in site.getsitepackages() + [sysconfig.get_paths()["purelib"]] if Path(p).is_dir()]
    (purelib / "zz_test_dependencies.pth").write_text("\n".join(dict.fromkeys(ours)) + "\n")
    _check(_run([str(python), "-m", "pip", "install", "--no-deps", "--no-index", "-q", str(wheel)],
                cwd=venv.parent, env=_clean_env()), "installing the wheel")
    return venv, purelib


def _bin(venv: Path, name: str) -> Path:
    return venv / ("Scripts" if os.name == "nt" else "bin") / name


def test_installed_package_uses_its_packaged_data(installed: tuple[Path, Path], tmp_path: Path) -> None:
    venv, purelib = installed
    code = ("import highlap_mde, highlap_mde._resources as r; print(highlap_mde.__file__); "
            "print(*(r.data_dir(n) for n in r.DATA_FOLDERS), sep='\\n')")
    lines = _check(_run([str(_bin(venv, "python")), "-c", code], cwd=tmp_path, env=_clean_env()),
                   "importing the installed package").split()
    package = Path(lines[0]).resolve()
    assert package.is_relative_to(purelib.resolve()), f"highlap_mde imported from {package}, not the wheel"
    for folder, line in zip(DATA, lines[1:], strict=True):
        found = Path(line).resolve()
        assert found == (purelib / "highlap_mde" / "_data" / folder).resolve(), f"data_dir({folder!r}) = {found}"
        assert found.is_dir()
    help_text = _check(_run([str(_bin(venv, "highlap")), "--help"], cwd=tmp_path, env=_clean_env()),
                       "highlap --help")
    assert "validate" in help_text


def test_installed_highlap_validates_the_packaged_example(installed: tuple[Path, Path], tmp_path: Path) -> None:
    venv, purelib = installed
    if not (REPO / EXAMPLE).is_file():
        skip_or_fail(f"{EXAMPLE} does not exist yet")
    model = purelib / "highlap_mde" / "_data" / EXAMPLE
    assert model.is_file(), f"{model} is not in the installed wheel"
    # its xsi:schemaLocation (relative) finds the packaged .ecore, as in the repo
    root = ElementTree.parse(model).getroot()
    parts = (root.get("{http://www.w3.org/2001/XMLSchema-instance}schemaLocation") or "").split()
    assert parts, f"{model} has no xsi:schemaLocation"
    for location in parts[1::2]:
        assert (model.parent / location).is_file(), f"{model}: schemaLocation {location} not in the wheel"
    proc = _run([str(_bin(venv, "highlap")), "validate", "--json", str(model)], cwd=tmp_path,
                env=_clean_env())
    try:
        document = json.loads(proc.stdout)
    except json.JSONDecodeError:
        pytest.fail(f"highlap validate --json printed no JSON document (exit {proc.returncode}):\n"
                    f"{proc.stdout}\n{proc.stderr}", pytrace=False)
    assert proc.returncode == 0 and document["ok"] is True, \
        f"the packaged example does not validate:\n{proc.stdout}\n{proc.stderr}"
    assert "Traceback" not in proc.stderr
