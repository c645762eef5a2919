"""The package layers: the import-linter contracts of ``pyproject.toml`` hold, and no
import cycle exists between subpackages or between modules.

grimp reads every import statement, at module level or inside a function, so an
acyclic graph also shows that no function-level import is holding a cycle together.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import grimp
import pytest

REPO = Path(__file__).resolve().parent.parent
PACKAGE = "highlap_mde"


def package_cycles(graph: grimp.ImportGraph, package: str) -> list[list[str]]:
    """Every cycle of the graph whose vertices are the direct children of ``package``
    (an import anywhere below a child counts for the child), each as a closed path."""
    children = sorted(graph.find_children(package))
    edges = {a: [b for b in children if b != a and graph.direct_import_exists(importer=a, imported=b, as_packages=True)]
             for a in children}
    return _cycles(edges)


def module_cycles(graph: grimp.ImportGraph) -> list[list[str]]:
    """The import cycles between single modules (one closed path per strongly connected set)."""
    edges = {m: sorted(graph.find_modules_directly_imported_by(m)) for m in sorted(graph.modules)}
    return _cycles(edges)


def _cycles(edges: dict[str, list[str]]) -> list[list[str]]:
    # Tarjan's strongly connected components, iteratively; one closed path for each
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    for start in edges:
        if start in index:
            continue
        work = [(start, iter(edges[start]))]
        index[start] = low[start] = len(index)
        stack.append(start)
        on_stack.add(start)
        while work:
            v, successors = work[-1]
            w = next(successors, None)
            if w is not None:
                if w not in edges:
                    continue
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(edges[w])))
                elif w in on_stack:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                component = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    component.append(w)
                    if w == v:
                        break
                if len(component) > 1:
                    found.append(_closed_path(sorted(component), edges))
    return found


def _closed_path(component: list[str], edges: dict[str, list[str]]) -> list[str]:
    """A shortest path from the first vertex of a strongly connected set back to itself."""
    inside = set(component)
    start = component[0]
    parent: dict[str, str | None] = {start: None}
    frontier = [start]
    while frontier:
        nxt = []
        for v in frontier:
            for w in edges[v]:
                if w == start:
                    path = [v]
                    while (p := parent[path[-1]]) is not None:
                        path.append(p)
                    return [*reversed(path), start]
                if w in inside and w not in parent:
                    parent[w] = v
                    nxt.append(w)
        frontier = nxt
    raise AssertionError(f"not strongly connected: {component}")


def _explain(graph: grimp.ImportGraph, cycle: list[str], as_packages: bool) -> str:
    lines = [" -> ".join(cycle)]
    for a, b in zip(cycle, cycle[1:], strict=False):
        if as_packages:
            pairs = graph.find_shortest_chains(importer=a, imported=b, as_packages=True)
            chains = sorted(pairs)[:2]
            lines += [f"    {' -> '.join(chain)}" for chain in chains]
        else:
            for d in graph.get_import_details(importer=a, imported=b)[:2]:
                lines.append(f"    {d['importer']}:{d['line_number']}: {d['line_contents']}")
    return "\n".join(lines)


@pytest.fixture(scope="module")
def graph() -> grimp.ImportGraph:
    return grimp.build_graph(PACKAGE, cache_dir=None)


def test_lint_imports_keeps_every_contract() -> None:
    """``lint-imports`` with the contracts of pyproject.toml (layers naming every subpackage)."""
    code = "import sys; from importlinter.cli import lint_imports; sys.exit(lint_imports(no_cache=True))"
    proc = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]
    assert "0 broken" in proc.stdout


def test_no_import_cycle_between_subpackages(graph: grimp.ImportGraph) -> None:
    cycles = package_cycles(graph, PACKAGE)
    assert not cycles, "\n".join(_explain(graph, c, as_packages=True) for c in cycles)


def test_no_import_cycle_between_modules() -> None:
    # type-only imports (under TYPE_CHECKING) never run: a protocol and the data it is
    # given may name each other
    graph = grimp.build_graph(PACKAGE, cache_dir=None, exclude_type_checking_imports=True)
    cycles = module_cycles(graph)
    assert not cycles, "\n".join(_explain(graph, c, as_packages=False) for c in cycles)


def test_the_cycle_checks_find_a_function_level_cycle(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The checks above see a cycle that a function-level import hides from Python."""
    root = tmp_path / "cyclic_probe"
    (root / "low").mkdir(parents=True)
    (root / "high").mkdir()
    (root / "__init__.py").write_text("")
    (root / "high" / "__init__.py").write_text("from cyclic_probe.low import helper\n")
    (root / "low" / "__init__.py").write_text(textwrap.dedent("""\
        def helper():
            from cyclic_probe.high import helper as again  # the dodge

            return again
        """))
    monkeypatch.syspath_prepend(str(tmp_path))
    probe = grimp.build_graph("cyclic_probe", cache_dir=None)
    assert package_cycles(probe, "cyclic_probe") == [["cyclic_probe.high", "cyclic_probe.low", "cyclic_probe.high"]]
    assert module_cycles(probe) == [["cyclic_probe.high", "cyclic_probe.low", "cyclic_probe.high"]]
