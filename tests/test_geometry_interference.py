"""validate finds solids that interpenetrate where the features say they fit."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from highlap_mde.cli import main
from highlap_mde.geometry.interference import interpenetrations
from highlap_mde.model.resource import ModelSet

ROOT = Path(__file__).resolve().parents[1]
PEG = ROOT / "tests" / "models" / "tasks" / "peg_in_hole.assembly.xmi"
HOLE_CSG = '<operands xsi:type="assembly:Cylinder" radius="0.0051" length="0.03"/>'


def _shrunk_hole(tmp_path: Path) -> Path:
    """The peg model with the CSG hole made 0.1 mm smaller than the 5 mm shaft (the
    hole feature still says 5.1 mm)."""
    text = PEG.read_text()
    assert HOLE_CSG in text
    model = tmp_path / "tight.assembly.xmi"
    model.write_text(text.replace(HOLE_CSG, HOLE_CSG.replace("0.0051", "0.0049")))
    return model


@pytest.mark.parametrize("model", [PEG, ROOT / "examples" / "cranfield" / "cranfield.assembly.xmi",
                                   ROOT / "examples" / "motor" / "motor.assembly.xmi"])
def test_the_shipped_models_do_not_interpenetrate(model: Path) -> None:
    assert interpenetrations(ModelSet().load(model)) == []


def test_a_csg_hole_smaller_than_its_shaft_is_rejected_by_validate(tmp_path: Path,
                                                                  capsys: pytest.CaptureFixture[str]) -> None:
    model = _shrunk_hole(tmp_path)
    [hit] = interpenetrations(ModelSet().load(model))
    assert {hit.p.name, hit.q.name} == {"Plate", "Peg"}
    assert hit.depth == pytest.approx(1e-4, rel=0.25)  # the 0.1 mm ring (2V/A, tessellated)
    assert main(["validate", str(model)]) == 1
    err = capsys.readouterr().err
    line = next(k for k, t in enumerate(model.read_text().splitlines(), start=1) if "<relations " in t)
    assert f"{model}:{line}: error: the solids of Plate and Peg interpenetrate in the assembled pose" in err
    assert "mm deep" in err and "Traceback" not in err
    assert main(["validate", str(model), "--json"]) == 1
    doc = json.loads(capsys.readouterr().out)
    assert doc["ok"] is False and doc["diagnostics"][0]["line"] == line


def test_plan_stops_at_the_interpenetration_and_writes_nothing(tmp_path: Path,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    model = _shrunk_hole(tmp_path)
    assert main(["plan", str(model), "-o", str(tmp_path / "out")]) == 1
    assert "interpenetrate" in capsys.readouterr().err and not (tmp_path / "out").exists()
