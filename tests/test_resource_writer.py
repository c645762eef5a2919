"""The streaming XMI writer gives the bytes of the tree serializer it replaced, on every model."""

from __future__ import annotations

from pathlib import Path

import pytest

from highlap_mde.model.resource import ModelSet, serialize, serialize_tree
from highlap_mde.planning import PlanOptions, plan

REPO = Path(__file__).resolve().parent.parent
MODELS = sorted(p for p in [*REPO.glob("examples/**/*.xmi"), *REPO.glob("tests/models/valid/*.xmi"),
                            *REPO.glob("tests/models/tasks/*.xmi"), *REPO.glob("generated/**/*.xmi"),
                            *REPO.glob("generators/*.xmi")])


@pytest.mark.parametrize("path", MODELS, ids=[str(p.relative_to(REPO)) for p in MODELS])
def test_loaded_models_serialize_as_before(path: Path, tmp_path: Path) -> None:
    root = ModelSet().load(path)
    for target in (path, tmp_path / "sub" / path.name):  # hrefs and schema locations relative to each
        assert serialize(root, target) == serialize_tree(root, target)


def test_planned_graphs_serialize_as_before(tmp_path: Path) -> None:
    for name in ("motor", "cranfield"):
        path = REPO / "examples" / name / f"{name}.assembly.xmi"
        assembly = ModelSet().load(path)
        for options in (PlanOptions(), PlanOptions(connectivity_only=True), PlanOptions(best_only=True)):
            graph = plan(assembly, options)
            target = tmp_path / f"{name}.andor.xmi"
            assert serialize(graph, target) == serialize_tree(graph, target)


def test_odd_strings_are_escaped_as_lxml_does(tmp_path: Path) -> None:
    assembly = ModelSet().load(REPO / "examples" / "motor" / "motor.assembly.xmi")
    assembly.name = 'odd & <name> "quoted"\n\ttabbed\r ü €'
    assert serialize(assembly, tmp_path / "x.assembly.xmi") == serialize_tree(assembly, tmp_path / "x.assembly.xmi")
    assembly.name = "bad \x01 control"
    with pytest.raises(ValueError):
        serialize(assembly, tmp_path / "x.assembly.xmi")
    with pytest.raises(ValueError):
        serialize_tree(assembly, tmp_path / "x.assembly.xmi")
