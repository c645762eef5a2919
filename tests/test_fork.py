"""Work in a forked child (highlap_mde._fork): the same result or exception as in the caller.

The fork path is taken in a fresh process only (no native worker threads yet), so these
tests run their cases in new interpreters.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from highlap_mde import _fork

REPO = Path(__file__).resolve().parents[1]


def _env() -> dict[str, str]:
    # fork whenever it is safe, whatever the machine's load (the default waits for a free core)
    return {**os.environ, "HIGHLAP_FORK": "always"}


def _python(code: str, tmp_path: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                          timeout=300, cwd=tmp_path, env=_env())


def test_a_child_returns_the_result_and_the_caller_reruns_a_failure(tmp_path: Path) -> None:
    proc = _python("""
        import json, os
        from highlap_mde import _fork

        def square(x):
            return {"pid": os.getpid(), "value": x * x}

        def fails(x):
            raise KeyError(x)

        forked = _fork.can_fork()
        got = _fork.in_child(square, 7)()
        pending = _fork.in_child(fails, "where")
        try:
            pending()
        except KeyError as exc:
            raised = repr(exc)
        print(json.dumps({"forked": forked, "parent": os.getpid(), "got": got, "raised": raised}))
    """, tmp_path)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["forked"] is True
    assert out["got"]["value"] == 49
    assert out["got"]["pid"] != out["parent"]  # computed in the child
    assert out["raised"] == "KeyError('where')"  # the caller ran it again and met the exception


def test_no_fork_once_a_native_library_has_threads(tmp_path: Path) -> None:
    proc = _python("""
        import os
        from highlap_mde import _fork
        from highlap_mde.planning.stability import classify, Body, ContactPoint

        before = _fork.can_fork()
        bodies = [Body("a", 1.0, (0.0, 0.0, 0.0)), Body("b", 1.0, (0.0, 0.0, 0.01))]
        classify(bodies, [ContactPoint(0, 1, (x, y, 0.0), (0.0, 0.0, 1.0), 0.3) for x in (-0.01, 0.01)
                          for y in (-0.01, 0.01)])
        pid = _fork.in_child(os.getpid)()
        print(before, _fork.can_fork(), pid == os.getpid())
    """, tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["True", "False", "True"]  # after HiGHS ran: in the caller


def test_in_child_runs_in_the_caller_when_it_cannot_fork(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(_fork, "_started", {"highs"})
    monkeypatch.setenv("HIGHLAP_FORK", "always")
    assert _fork.can_fork(("manifold3d",))  # a child that does not use HiGHS could still be forked
    calls = []
    pending = _fork.in_child(lambda x: calls.append(x) or x + 1, 1)
    assert calls == []  # not before the result is asked for
    assert pending() == 2 and calls == [1]


@pytest.mark.parametrize(("policy", "spare", "forks"), [("never", True, False), ("always", False, True),
                                                         ("auto", True, True), ("auto", False, False)])
def test_the_fork_policy(monkeypatch: pytest.MonkeyPatch, policy: str, spare: bool, forks: bool) -> None:
    monkeypatch.setattr(_fork, "_started", set())
    monkeypatch.setattr(_fork, "spare_core", lambda: spare)
    monkeypatch.setenv("HIGHLAP_FORK", policy)
    assert _fork.can_fork() is (forks and hasattr(os, "fork") and sys.platform.startswith("linux"))


def test_plan_of_an_invalid_model_with_the_checks_in_a_child(tmp_path: Path) -> None:
    """highlap plan as a fresh process (its checks forked): the located validation error,
    nothing written."""
    model = REPO / "tests" / "models" / "broken" / "feature_off_solid.assembly.xmi"
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "highlap_mde.cli", "plan", "--json", str(model), "-o", str(out)],
                          capture_output=True, text=True, timeout=300, cwd=tmp_path, env=_env())
    assert proc.returncode == 1, proc.stderr
    assert "Traceback" not in proc.stdout + proc.stderr
    document = json.loads(proc.stdout)
    assert document["ok"] is False
    first = document["diagnostics"][0]
    assert (first["line"], first["severity"]) == (11, "error")
    assert "feature frame off the solid" in first["message"]
    assert not out.exists()


def test_the_full_graph_with_half_its_stability_analyses_in_a_child(tmp_path: Path) -> None:
    """A fresh process analyses every other node's stability in a forked child; planned
    again in the same process (HiGHS started: no fork) the graph is the same, bit for bit."""
    proc = _python(f"""
        import json, sys, tempfile
        from pathlib import Path
        sys.path.insert(0, {str(REPO / "tests")!r})
        from plan_fingerprints import fingerprint, plan_case
        from highlap_mde.model.resource import ModelSet
        from highlap_mde.planning import PlanOptions, plan_with_result

        out = []
        for k in range(2):
            path = Path({str(REPO / "examples" / "cranfield" / "cranfield.assembly.xmi")!r})
            graph, result = plan_with_result(ModelSet().load(path, expected="assembly.Assembly"), PlanOptions())
            out.append([fingerprint(graph, Path(tempfile.mkdtemp()) / "cranfield.andor.xmi"),
                        result.stats.get("stability_in_child", 0), result.stats["stability_analyses"],
                        result.stats["lp_solves"]])
        print(json.dumps(out))
    """, tmp_path)
    assert proc.returncode == 0, proc.stderr
    (forked, in_child, analyses, solves), (again, in_child_again, analyses_again, solves_again) = json.loads(proc.stdout)
    assert in_child == analyses // 2 > 0 and in_child_again == 0
    assert (analyses, solves) == (analyses_again, solves_again)
    assert forked == again


_COUNTING_FORKS = """
import os, sys
parent, forks = os.getpid(), []
real_fork = os.fork
def fork():
    pid = real_fork()
    if pid:
        forks.append(pid)
    return pid
os.fork = fork
from highlap_mde.cli import main
status = main(sys.argv[1:])
print(f"forks {len(forks)}", file=sys.stderr)
sys.exit(status)
"""


@pytest.mark.parametrize("model", ["examples/cranfield/cranfield.assembly.xmi",
                                   "tests/models/valid/blocks_on_plate.assembly.xmi"])
def test_highlap_plan_writes_the_same_with_and_without_children(tmp_path: Path, model: str) -> None:
    """``highlap plan`` as a user runs it, its checks and half of its stability analyses in
    forked children (HIGHLAP_FORK=always) and all in one process (never): the same JSON
    document (but for where and how long) and every output file byte for byte."""
    runs = {}
    for policy in ("always", "never"):
        out = tmp_path / policy
        proc = subprocess.run([sys.executable, "-c", _COUNTING_FORKS, "plan", "--json", str(REPO / model),
                               "-o", str(out)], capture_output=True, text=True, timeout=300, cwd=tmp_path,
                              env={**os.environ, "HIGHLAP_FORK": policy})
        assert proc.returncode == 0, proc.stderr
        forks = int(proc.stderr.rsplit("forks ", 1)[1].split()[0])
        document = json.loads(proc.stdout)
        for key in ("output", "seconds", "timings"):
            document.pop(key)
        files = {p.name: p.read_bytes() for p in sorted(out.iterdir())}
        runs[policy] = (forks, document, files)
    (forks_always, doc_always, files_always), (forks_never, doc_never, files_never) = runs["always"], runs["never"]
    assert forks_always > 0 and forks_never == 0
    assert doc_always == doc_never
    assert files_always.keys() == files_never.keys() and len(files_always) >= 4
    for name, data in files_always.items():
        assert data == files_never[name], name
