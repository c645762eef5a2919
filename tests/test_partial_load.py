"""classify/decompose read only the plans' hyperarcs (and their nodes) of a saved AND/OR graph."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

from highlap_mde.model.resource import ModelSet, is_partial
from highlap_mde.planning import PlanOptions, plan
from highlap_mde.transform.classify import classify
from highlap_mde.transform.report import program_document
from highlap_mde.transform.source import load_plan

REPO = Path(__file__).resolve().parent.parent
CRANFIELD = REPO / "examples" / "cranfield" / "cranfield.assembly.xmi"


@pytest.fixture(scope="module")
def planned(tmp_path_factory: pytest.TempPathFactory) -> bytes:
    """The saved AND/OR graph of Cranfield with its three best plans (planned once)."""
    models = ModelSet()
    graph = plan(models.load(CRANFIELD), PlanOptions(k_best=3, best_only=False))
    return models.save(graph, tmp_path_factory.mktemp("plan") / "cranfield.andor.xmi").read_bytes()


def _copy(planned: bytes, tmp_path: Path) -> Path:
    """The saved graph copied into ``tmp_path``, its references made relative to there."""
    text = planned.decode()
    rel = os.path.relpath(CRANFIELD, tmp_path).replace(os.sep, "/")
    text = re.sub(r'href="[^"#]*cranfield\.assembly\.xmi#', f'href="{rel}#', text)
    text = re.sub(r'xsi:schemaLocation="(\S+) [^"]*"',
                  lambda m: f'xsi:schemaLocation="{m.group(1)} '
                            f'{os.path.relpath(REPO / "metamodel" / "andor.ecore", tmp_path)}"', text)
    out = tmp_path / "cranfield.andor.xmi"
    out.write_text(text)
    return out


def test_the_plans_classify_as_from_the_whole_graph(planned: bytes, tmp_path: Path) -> None:
    saved = _copy(planned, tmp_path)
    whole = ModelSet().load(saved)
    part, planned = load_plan(saved, ModelSet())
    assert not planned and is_partial(part) and not is_partial(whole)
    used = {h for p in whole.plans for h in p.hyperarcs}
    assert len(part.hyperarcs) == len(used) < len(whole.hyperarcs)
    assert len(part.nodes) < len(whole.nodes)
    for rank in range(len(whole.plans)):
        assert program_document(classify(part, rank=rank)) == program_document(classify(whole, rank=rank))


def test_lines_stay_those_of_the_file(planned: bytes, tmp_path: Path) -> None:
    from highlap_mde.model.resource import location

    saved = _copy(planned, tmp_path)
    part, _ = load_plan(saved, ModelSet())
    lines = saved.read_text().splitlines()
    for h in part.plans[0].hyperarcs:
        _, line, _ = location(h)
        assert f'xmi:id="{h._internal_id}"' in lines[line - 1]


def test_a_partial_graph_is_never_saved_over_a_file(planned: bytes, tmp_path: Path) -> None:
    saved = _copy(planned, tmp_path)
    before = saved.read_bytes()
    models = ModelSet()
    part, _ = load_plan(saved, models)
    models.save(part, saved)  # the same file: left as it is (it holds the whole graph)
    assert saved.read_bytes() == before
    other = models.save(part, tmp_path / "copy" / "cranfield.andor.xmi")  # elsewhere: the whole graph
    whole = ModelSet()
    assert len(whole.load(other).hyperarcs) == len(ModelSet().load(saved).hyperarcs)


def test_a_bad_plan_element_is_still_located(planned: bytes, tmp_path: Path) -> None:
    from highlap_mde.errors import ValidationError

    saved = _copy(planned, tmp_path)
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
