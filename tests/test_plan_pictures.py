"""Plan pictures: the best plan as an assembly tree (<name>.plan.dot/.svg) and the whole
AND/OR graph as one self-contained interactive page (<name>.andor.html), opened in a
real headless browser."""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

import pytest
from emf.support import system_tool

from highlap_mde.cli import main

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ("cranfield", "motor")
#: the flags headless Debian chromium needs here (no sandbox as root, no GPU, no network)
CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync")


@pytest.fixture(scope="module")
def planned(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Path, dict]]:
    """Each example planned once: its output folder and the plan --json document."""
    import contextlib
    import io

    out = {}
    for name in EXAMPLES:
        folder = tmp_path_factory.mktemp(name)
        buffer = io.StringIO()
        with contextlib.redirect_stdout(buffer):
            assert main(["plan", str(ROOT / "examples" / name / f"{name}.assembly.xmi"), "-o", str(folder),
                         "--json"]) == 0
        out[name] = (folder, json.loads(buffer.getvalue()))
    return out


def test_the_plan_tree_labels_each_operation_with_its_robot_task(planned: dict) -> None:
    folder, doc = planned["cranfield"]
    dot = (folder / "cranfield.plan.dot").read_text()
    labels = re.findall(r'h\d+ \[label="([^"]*)"', dot)
    assert len(labels) == len(doc["best_plan"]) == 9
    assert labels[-1] == "RT_1 Put-Down\\nLDS halfspace"  # drawn from the root: the first operation last
    assert "RT_9 Peg-In-Hole 5-times\\nLDS halfline" in labels and "RT_7 Peg-In-Hole 2-times\\nLDS halfline" in labels
    assert '[label="Sideplate1"' in dot and "PARTIAL" in dot  # leaves are parts, inner nodes say their stability
    folder, _ = planned["motor"]
    assert "RT_1 Peg-In-Hole\\nLDS halfline" in (folder / "motor.plan.dot").read_text()


def test_svgs_the_plan_tree_always_the_whole_graph_only_while_legible(planned: dict, graphviz: str) -> None:
    folder, doc = planned["cranfield"]
    svg = (folder / "cranfield.plan.svg").read_text()
    width, height = (float(v) for v in re.search(r'width="([\d.]+)pt" height="([\d.]+)pt"', svg).groups())
    assert width < 1000 and height < 1200, (width, height)  # one screen (was 28,433 pt wide for the graph)
    assert not (folder / "cranfield.andor.svg").exists()
    assert "too many for a legible SVG" in doc["note"] and "cranfield.andor.html" in doc["note"]
    folder, doc = planned["motor"]
    assert (folder / "motor.andor.svg").is_file() and (folder / "motor.plan.svg").is_file()
    assert "legend" in (folder / "motor.andor.svg").read_text()


@pytest.mark.parametrize("name", EXAMPLES)
def test_the_page_is_self_contained(planned: dict, name: str) -> None:
    folder, doc = planned[name]
    page = (folder / f"{name}.andor.html").read_text()
    assert "<script src" not in page and "<link" not in page  # nothing fetched: it works offline
    assert "Copyright (c) 2016-2026, The Cytoscape Consortium." in page and "Chris Pettitt" in page
    data = json.loads(re.search(r'<script type="application/json" id="andor-data">(.*?)</script>', page, re.S)[1])
    assert len(data["nodes"]) == doc["nodes"] and len(data["arcs"]) == doc["hyperarcs"]
    assert sum(a["plan"] for a in data["arcs"]) == len(doc["best_plan"])
    assert all(a["task"] for a in data["arcs"] if a["plan"])


@pytest.fixture(scope="module")
def chromium() -> str:
    return system_tool("chromium", "chromium", "open the interactive AND/OR page in a headless browser")


def _browse(chromium: str, page: Path, profile: Path, *args: str, fragment: str = "") -> str:
    proc = subprocess.run([chromium, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", "--window-size=1600,1000",
                           *args, page.as_uri() + fragment], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout


@pytest.mark.parametrize("name", EXAMPLES)
def test_the_page_draws_every_node_in_a_browser(planned: dict, name: str, chromium: str, tmp_path: Path) -> None:
    folder, doc = planned[name]
    page = folder / f"{name}.andor.html"
    dom = _browse(chromium, page, tmp_path / "profile", "--dump-dom")
    status = json.loads(re.search(r'<pre id="status">(.*?)</pre>', dom, re.S)[1])
    assert status["errors"] == []
    assert status["drawn_nodes"] == status["nodes"] == doc["nodes"]
    assert status["drawn_arcs"] == status["arcs"] == doc["hyperarcs"]
    assert status["edges"] == 3 * doc["hyperarcs"]
    plan_view = _browse(chromium, page, tmp_path / "profile3", "--dump-dom", fragment="#plan")
    assert re.search(r'<button id="plan"[^>]*>whole graph</button>', plan_view)  # the best plan alone
    search = _browse(chromium, page, tmp_path / "profile4", "--dump-dom", fragment="#part=Base" if name == "cranfield"
                     else "#part=crank")
    found = re.search(r'<span id="found">(\d+) of (\d+) nodes</span>', search)
    assert found and 0 < int(found[1]) < int(found[2]) == doc["nodes"]
    shot = tmp_path / f"{name}.png"
    _browse(chromium, page, tmp_path / "profile2", f"--screenshot={shot}")
    data = shot.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    assert (int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")) == (1600, 1000)


def test_the_numbered_steps_plan_prints_are_in_the_task_report(planned: dict,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    folder, _ = planned["motor"]
    assert main(["plan", str(ROOT / "examples" / "motor" / "motor.assembly.xmi"), "-o", str(folder)]) == 0
    steps = [line.strip() for line in capsys.readouterr().out.splitlines() if re.match(r"  \d+\. ", line)]
    assert len(steps) == 3
    assert main(["decompose", str(folder / "motor.andor.xmi"), "-o", str(folder)]) == 0
    report = (folder / "motor.tasks.md").read_text()
    for k, step in enumerate(steps, start=1):
        assert f"    {step}: RT_{k}\n" in report
    assert "1. crank -&gt; case_right" in (folder / "motor.tasks.html").read_text()
