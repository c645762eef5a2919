"""classify/decompose read only the plans' hyperarcs (and their nodes) of a saved AND/OR graph."""

from __future__ import annotations

from pathlib import Path

from highlap_mde.model.resource import ModelSet, is_partial
from highlap_mde.planning import PlanOptions, plan
from highlap_mde.transform.classify import classify
from highlap_mde.transform.report import program_document
from highlap_mde.transform.source import load_plan

REPO = Path(__file__).resolve().parent.parent
CRANFIELD = REPO / "examples" / "cranfield" / "cranfield.assembly.xmi"


def _saved(tmp_path: Path, k: int = 3) -> Path:
    models = ModelSet()
    graph = plan(models.load(CRANFIELD), PlanOptions(k_best=k, best_only=False))
    return models.save(graph, tmp_path / "cranfield.andor.xmi")


def test_the_plans_classify_as_from_the_whole_graph(tmp_path: Path) -> None:
    saved = _saved(tmp_path)
    whole = ModelSet().load(saved)
    part, planned = load_plan(saved, ModelSet())
    assert not planned and is_partial(part) and not is_partial(whole)
    used = {h for p in whole.plans for h in p.hyperarcs}
    assert len(part.hyperarcs) == len(used) < len(whole.hyperarcs)
    assert len(part.nodes) < len(whole.nodes)
    for rank in range(len(whole.plans)):
        assert program_document(classify(part, rank=rank)) == program_document(classify(whole, rank=rank))


def test_lines_stay_those_of_the_file(tmp_path: Path) -> None:
    from highlap_mde.model.resource import location

    saved = _saved(tmp_path, k=1)
    part, _ = load_plan(saved, ModelSet())
    lines = saved.read_text().splitlines()
    for h in part.plans[0].hyperarcs:
        _, line, _ = location(h)
        assert f'xmi:id="{h._internal_id}"' in lines[line - 1]


def test_a_partial_graph_is_never_saved_over_a_file(tmp_path: Path) -> None:
    saved = _saved(tmp_path, k=1)
    before = saved.read_bytes()
    models = ModelSet()
    part, _ = load_plan(saved, models)
    models.save(part, saved)  # the same file: left as it is (it holds the whole graph)
    assert saved.read_bytes() == before
    other = models.save(part, tmp_path / "copy" / "cranfield.andor.xmi")  # elsewhere: the whole graph
    whole = ModelSet()
    assert len(whole.load(other).hyperarcs) == len(ModelSet().load(saved).hyperarcs)


def test_a_bad_plan_element_is_still_located(tmp_path: Path) -> None:
    import pytest

    from highlap_mde.errors import ValidationError

    saved = _saved(tmp_path, k=1)
    text = saved.read_text()
    graph = ModelSet().load(saved)
    first = graph.plans[0].hyperarcs[0]._internal_id
    marker = f'xmi:id="{first}" '
    assert marker in text
    saved.write_text(text.replace(marker, marker + 'arcCost="lots" ', 1))
    with pytest.raises(ValidationError) as exc:
        load_plan(saved, ModelSet())
    line = next(i for i, t in enumerate(saved.read_text().splitlines(), start=1) if 'arcCost="lots"' in t)
    assert exc.value.line == line
