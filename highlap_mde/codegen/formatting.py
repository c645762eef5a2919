"""The formatter post-step of the Python targets (pymultigen's ``formatter`` hook).

Every generated Python module is rendered from its template and then formatted
by ``ruff format`` with the project's settings (line length
:data:`~highlap_mde.codegen.context.LINE_LENGTH`, Python 3.11), so that it reads
like hand-written code and passes ``ruff format --check``. Ruff is a dependency
of the package, pinned to one minor series in ``pyproject.toml``: its formatter
style changes only between minor versions, so the output stays byte for byte
the same (``tests/test_codegen_generated.py``). The ruff of the running
interpreter is used, never one found elsewhere on ``PATH``; ruff's own
configuration discovery is switched off (``--isolated``), so a ``ruff.toml``
beside the output folder cannot change what is generated.
"""

from __future__ import annotations

import subprocess

from highlap_mde.codegen.context import LINE_LENGTH
from highlap_mde.codegen.engine import Task
from highlap_mde.errors import CodegenError

__all__ = ["format_python", "PythonTask", "TARGET_VERSION"]

#: the Python version the generated code is formatted for
TARGET_VERSION = "py311"


def _ruff() -> str:
    try:
        from ruff.__main__ import find_ruff_bin
    except ImportError:  # pragma: no cover - ruff is a declared dependency
        raise CodegenError("formatting generated Python needs ruff, a dependency of highlap-mde: "
                           "pip install 'ruff>=0.17,<0.18'") from None
    return str(find_ruff_bin())


def format_python(text: str, name: str = "generated.py") -> str:
    """``text`` formatted by ``ruff format``; ``name`` (the template) names it in an error."""
    try:
        run = subprocess.run(
            [_ruff(), "format", "--isolated", "--line-length", str(LINE_LENGTH), "--target-version",
             TARGET_VERSION, "--stdin-filename", name, "-"],
            input=text, capture_output=True, text=True, encoding="utf-8", check=False, timeout=60)
    except (OSError, subprocess.SubprocessError) as exc:
        raise CodegenError(f"could not run ruff to format the output of {name}: {exc}") from exc
    if run.returncode != 0:
        detail = run.stderr.strip().splitlines()
        raise CodegenError(f"the output of {name} is not valid Python (ruff format: "
                           f"{detail[-1] if detail else 'exit ' + str(run.returncode)}); the template or a "
                           "name in the model makes code that does not parse", name)
    return run.stdout


class PythonTask(Task):
    """A task whose artefact is a Python module: rendered, then formatted by ruff."""

    def format(self, text: str) -> str:
        return format_python(text, f"{self.generator.target}/{self.template_name}")
