"""A model with no feasible plan names the parts that cannot be separated, why, and
the lines of their relations (the failing cuts nearest the root first)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from highlap_mde.cli import main

MODELS = Path(__file__).resolve().parent / "models"
CAPTIVE = MODELS / "infeasible" / "captive.assembly.xmi"
BLOCK = '''  <components xmi:id="Block" name="Block" tool="jaw_gripper_1">
    <base x="0.03" z="0.03"/>
    <features xmi:id="Block.Bottom" name="Bottom" type="face" width="0.02" height="0.02">
      <frame z="-0.01" qw="0.0" qx="1.0"/>
    </features>
    <solid xsi:type="assembly:Box" sx="0.02" sy="0.02" sz="0.02"/>
  </components>
'''
BLOCK_RELATION = '''  <relations p="Block" q="Plate">
    <ssrs featureP="Block.Bottom" featureQ="Plate.Top" type="against"/>
  </relations>
'''


def _line(path: Path, text: str) -> int:
    return next(k for k, line in enumerate(path.read_text().splitlines(), start=1) if text in line)


def test_a_captive_part_names_both_parts_why_and_the_relation(tmp_path: Path,
                                                              capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    assert main(["plan", str(CAPTIVE), "-o", str(out)]) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err and not out.exists()
    relation = _line(CAPTIVE, '<relations p="Rivet"')
    assert (f"{CAPTIVE}:{relation}: error: cannot separate {{Rivet}} from {{Plate}}: moving {{Rivet}}: its sweep "
            f"collides along every candidate direction of its local depart space (+z, -z): it hits Plate along "
            f"+z, -z; relations: line {relation}: Rivet-Plate (Rivet.Shaft1 fits Plate.Hole1)") in err
    assert main(["plan", str(CAPTIVE), "-o", str(out), "--json"]) == 1
    doc = json.loads(capsys.readouterr().out)
    assert doc["ok"] is False and [d["line"] for d in doc["diagnostics"]][1:] == [relation]


def test_the_failing_cuts_nearest_the_root_come_first(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = CAPTIVE.read_text()
    text = text.replace('  <relations p="Rivet"', BLOCK + '  <relations p="Rivet"')
    text = text.replace("  <tools ", BLOCK_RELATION + "  <tools ")
    model = tmp_path / "captive3.assembly.xmi"
    model.write_text(text)
    assert main(["plan", str(model), "-o", str(tmp_path / "out"), "--json"]) == 1
    messages = [d["message"] for d in json.loads(capsys.readouterr().out)["diagnostics"]]
    assert messages[0].startswith("no feasible assembly plan: {Plate, Rivet, Block} cannot be disassembled")
    # the root: the block comes off, the rivet cannot leave the plate and the block
    assert messages[1].startswith("cannot separate {Rivet} from {Plate, Block}: moving {Rivet}: its sweep collides")
    assert "it hits Plate along +z, -z" in messages[1]
    # then the node the block's removal leaves: the rivet in the plate
    assert any(m.startswith("cannot separate {Rivet} from {Plate} (in {Plate, Rivet})") for m in messages[2:])


def test_a_cut_the_hierarchy_forbids_names_the_subassembly() -> None:
    from test_planning_plan import synthetic

    from highlap_mde.model.metamodel import metamodel
    from highlap_mde.planning.planner import run_planner

    A = metamodel().assembly
    asm = synthetic(3, [(0, 1), (1, 2)])  # P0 - P1 - P2 in a row
    p0, p1, p2 = asm.components
    ends = A.Subassembly(name="ends")
    ends.components.extend([p0, p2])  # the two ends first: impossible, they do not touch
    root = A.Subassembly(name="all")
    root.components.append(p1)
    root.children.append(ends)
    asm.hierarchy = root
    result = run_planner(asm)
    assert result.plans == []
    messages = [d.message for d in result.infeasible]
    assert messages[1:] == [
        "cannot separate {P0} from {P1, P2}: the cut splits the subassembly 'ends' of the model's hierarchy (H): "
        "its parts must be assembled together first; relations: P0-P1 (P0.f0_1 against P1.f1_0)",
        "cannot separate {P0, P1} from {P2}: the cut splits the subassembly 'ends' of the model's hierarchy (H): "
        "its parts must be assembled together first; relations: P1-P2 (P1.f1_2 against P2.f2_1)"]
