"""The shipped examples: Cranfield benchmark (paper section V) and the motor subassembly (Fig. 3, Fig. 6).

Geometry is checked on the meshes the planner uses (highlap_mde.geometry.csg), in
the world frame of the assembled product (m).
"""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from manifold3d import Manifold, OpType

from highlap_mde.geometry import convex, csg
from highlap_mde.geometry.validation import validate
from highlap_mde.model import frames
from highlap_mde.model.resource import ModelSet, serialize

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = {name: REPO / "examples" / name / f"{name}.assembly.xmi" for name in ("cranfield", "motor")}

#: volume (m^3) below which two solids count as not interpenetrating (0.001 mm^3)
OVERLAP_TOLERANCE = 1e-12
#: a probe shift (m) that must create an overlap where two features touch
PROBE = 2e-5

CRANFIELD_PARTS = ["Base", "Sideplate1", "Sideplate2", "Spacer1", "Spacer2", "Spacer3", "Spacer4", "Axis",
                   "SpacingPiece", "Pendulum"]

#: every SSR of the nine robot tasks of section V-B, as the paper writes them (featureP first);
#: the paper's "Spacer1.Face1" in RT_3..RT_5 and "Axis1.Face1" in RT_6 are read as the
#: task's own spacer and the axis.
PAPER_SSRS = {
    "Sideplate1.Face1 against Base.Face1",
    "Sideplate1.Face2 against Base.Face2",
    "Sideplate1.Face3 against Base.Face3",
    *(f"Spacer{k}.Shaft1 fits Sideplate1.Hole{k}" for k in range(1, 5)),
    *(f"Spacer{k}.Face1 against Sideplate1.Face14" for k in range(1, 5)),
    "Axis.Shaft1 fits Sideplate1.Hole5",
    "Axis.Face1 against Sideplate1.Face14",
    "Spacer1.Shaft2 fits SpacingPiece.Hole1",
    "Spacer2.Shaft2 fits SpacingPiece.Hole2",
    "Sideplate1.Face14 against SpacingPiece.Face1",
    "Axis.Shaft3 fits Pendulum.Hole",
    "Sideplate1.Face14 against Pendulum.Face1",
    "Axis.Shaft2 fits Sideplate2.Hole5",
    *(f"Spacer{k}.Shaft2 fits Sideplate2.Hole{k}" for k in range(1, 5)),
    "Sideplate2.Face1 against SpacingPiece.Face2",
}

MOTOR_SSRS = {"crank.shaft2 fits case_right.hole2", "crank.face3 against case_right.face6"}


def _ssr_text(ssr: Any) -> str:
    fp, fq = ssr.featureP, ssr.featureQ
    return f"{fp.eContainer().name}.{fp.name} {ssr.type.name} {fq.eContainer().name}.{fq.name}"


@pytest.fixture(scope="module", params=sorted(EXAMPLES))
def example(request: pytest.FixtureRequest) -> tuple[str, Any]:
    csg.clear_cache()
    return request.param, ModelSet().load(EXAMPLES[request.param], expected="assembly.Assembly")


@pytest.fixture(scope="module")
def cranfield() -> Any:
    return ModelSet().load(EXAMPLES["cranfield"], expected="assembly.Assembly")


@pytest.fixture(scope="module")
def motor() -> Any:
    return ModelSet().load(EXAMPLES["motor"], expected="assembly.Assembly")


def _world(feature: Any) -> np.ndarray:
    return frames.world_matrix(feature.eContainer(), feature.frame)


def _manifold(component: Any, shift: np.ndarray | None = None) -> Manifold:
    m = csg.to_manifold(csg.component_mesh(component))
    return m if shift is None else m.translate([float(v) for v in shift])


def _overlap(a: Any, b: Any, shift_b: np.ndarray | None = None) -> float:
    return float((_manifold(a) ^ _manifold(b, shift_b)).volume())


def _fits(root: Any) -> list[tuple[Any, Any, Any]]:
    """(ssr, shaft, hole) of every fits SSR."""
    out = []
    for rel in root.relations:
        for ssr in rel.ssrs:
            if ssr.type.name == "fits":
                fp, fq = ssr.featureP, ssr.featureQ
                out.append((ssr, fp, fq) if fp.type.name == "shaft" else (ssr, fq, fp))
    return out


# --------------------------------------------------------------------------- both examples


def test_validates_clean(example: tuple[str, Any]) -> None:
    name, _ = example
    assert validate(EXAMPLES[name]) == []


def test_resave_is_byte_identical(example: tuple[str, Any], tmp_path: Path) -> None:
    name, root = example
    path = EXAMPLES[name]
    assert serialize(root, path) == path.read_bytes()
    # and saving through ModelSet twice gives the same bytes
    ms = ModelSet()
    copy = ms.load(path)
    first = ms.save(copy, tmp_path / path.name).read_bytes()
    second = ms.save(ms.load(tmp_path / path.name), tmp_path / "again.assembly.xmi").read_bytes()
    assert first == second
    assert b'xsi:schemaLocation="http://highlap-mde.org/assembly/1.0 ../../metamodel/assembly.ecore"' \
        in path.read_bytes()


def test_parts_have_mass_friction_tool_and_real_csg(example: tuple[str, Any]) -> None:
    _, root = example
    tools = {t.name: t for t in root.tools}
    assert "jaw_gripper_1" in tools and tools["jaw_gripper_1"].kind.name == "jaw_gripper"
    for c in root.components:
        assert c.mass > 0 and c.friction > 0, c.name
        assert c.tool is tools["jaw_gripper_1"], c.name
        assert c.solid.eClass.name in ("Union", "Difference"), c.name  # a real CSG tree, not a mesh file
        # the mass is the solid's volume times a plausible density (aluminium .. steel)
        density = c.mass / csg.component_mesh(c).volume
        assert 2000 < density < 8500, (c.name, density)
    assert any(c.fixed for c in root.components)


def test_no_two_parts_interpenetrate(example: tuple[str, Any]) -> None:
    _, root = example
    for a, b in itertools.combinations(root.components, 2):
        assert _overlap(a, b) <= OVERLAP_TOLERANCE, (a.name, b.name)


def test_every_fit_has_clearance_and_the_shaft_lies_in_its_hole(example: tuple[str, Any]) -> None:
    _, root = example
    fits = _fits(root)
    assert fits
    for ssr, shaft, hole in fits:
        label = _ssr_text(ssr)
        clearance = hole.radius - shaft.radius
        assert 0.2e-3 - 1e-12 <= clearance <= 0.5e-3 + 1e-12, label
        S, H = _world(shaft), _world(hole)
        s_axis, h_axis = S[:3, 2], H[:3, 2]
        assert np.dot(s_axis, h_axis) == pytest.approx(-1.0, abs=1e-9), label  # the shaft points into the hole
        offset = S[:3, 3] - H[:3, 3]
        assert np.linalg.norm(offset - np.dot(offset, h_axis) * h_axis) < 1e-9, label  # collinear
        # along the hole axis (0 at the entry, negative inside): shaft [root - length, root], hole [-depth, 0]
        root_at = float(np.dot(offset, h_axis))
        engaged = min(0.0, root_at) - max(-hole.length, root_at - shaft.length)
        assert engaged > 1e-3, label  # at least 1 mm of the shaft is inside the hole


def test_fits_clearance_is_real_in_the_geometry(example: tuple[str, Any]) -> None:
    """Sideways, the shaft's part moves freely by less than the clearance and collides beyond it."""
    _, root = example
    for ssr, shaft, hole in _fits(root):
        label = _ssr_text(ssr)
        a, b = shaft.eContainer(), hole.eContainer()
        H = _world(hole)
        clearance = hole.radius - shaft.radius
        for direction in (H[:3, 0], H[:3, 1], (H[:3, 0] + H[:3, 1]) / np.sqrt(2)):
            free = _overlap(b, a, 0.5 * clearance * direction)
            assert free <= OVERLAP_TOLERANCE, (label, "collides within the clearance")
            hit = _overlap(b, a, (clearance + 4 * csg.CHORD_TOLERANCE + PROBE) * direction)
            assert hit > OVERLAP_TOLERANCE, (label, "no wall beyond the clearance")


def test_against_faces_coincide_and_touch(example: tuple[str, Any]) -> None:
    _, root = example
    for rel in root.relations:
        for ssr in rel.ssrs:
            if ssr.type.name != "against":
                continue
            label = _ssr_text(ssr)
            P, Q = _world(ssr.featureP), _world(ssr.featureQ)
            n = P[:3, 2]
            assert np.dot(n, Q[:3, 2]) == pytest.approx(-1.0, abs=1e-9), label
            assert abs(np.dot(Q[:3, 3] - P[:3, 3], n)) < 1e-9, label  # one plane
            p, q = ssr.featureP.eContainer(), ssr.featureQ.eContainer()
            # they touch: pushing q into p along p's outward normal by a hair makes them overlap
            assert _overlap(p, q) <= OVERLAP_TOLERANCE, label
            assert _overlap(p, q, -PROBE * n) > OVERLAP_TOLERANCE, label


def test_every_touching_pair_has_a_relation(example: tuple[str, Any]) -> None:
    _, root = example
    related = {frozenset((r.p.name, r.q.name)) for r in root.relations}
    for a, b in itertools.combinations(root.components, 2):
        gap = _manifold(a).min_gap(_manifold(b), 2e-3)
        if frozenset((a.name, b.name)) in related:
            assert gap < 0.6e-3, (a.name, b.name, gap)  # touching or within a fit's clearance
        else:
            assert gap >= 1e-3, (a.name, b.name, gap)
    assert all(len(r.contacts) == 0 for r in root.relations)  # the planner derives them


def test_holes_are_open_in_meshes_and_convex_pieces(example: tuple[str, Any]) -> None:
    _, root = example
    for c in root.components:
        mesh = csg.component_mesh(c)
        pieces = convex.convex_pieces(c)
        union = Manifold.batch_boolean([csg.to_manifold(p) for p in pieces], OpType.Add)
        assert union.volume() == pytest.approx(mesh.volume, rel=0.01), c.name
        for f in c.features:
            if f.type.name != "hole":
                continue
            M = _world(f)
            inside = np.array([M[:3, 3] - t * f.length * M[:3, 2] for t in (0.1, 0.5, 0.9)])
            assert not mesh.contains(inside).any(), (c.name, f.name)
            for p in pieces:
                assert not p.contains(inside).any(), (c.name, f.name)


def test_straight_insertion_paths_are_free(example: tuple[str, Any]) -> None:
    """Each fitted pair of parts separates along the hole axis without collision."""
    _, root = example
    for ssr, shaft, hole in _fits(root):
        a, b = shaft.eContainer(), hole.eContainer()
        axis = _world(hole)[:3, 2]
        for t in np.linspace(0.0, shaft.length + 0.002, 12):
            assert _overlap(b, a, float(t) * axis) <= OVERLAP_TOLERANCE, (_ssr_text(ssr), t)


# --------------------------------------------------------------------------- Cranfield


def test_cranfield_parts_and_paper_ssrs(cranfield: Any) -> None:
    assert [c.name for c in cranfield.components] == [
        "Base", "Sideplate1", "Spacer1", "Spacer2", "Spacer3", "Spacer4", "Axis", "SpacingPiece", "Pendulum",
        "Sideplate2"]
    assert sorted(c.name for c in cranfield.components) == sorted(CRANFIELD_PARTS)
    ssrs = {_ssr_text(s) for r in cranfield.relations for s in r.ssrs}
    assert ssrs == PAPER_SSRS
    base = next(c for c in cranfield.components if c.name == "Base")
    assert base.fixed and sum(c.fixed for c in cranfield.components) == 1


def test_cranfield_is_built_lying_down(cranfield: Any) -> None:
    by = {c.name: c for c in cranfield.components}
    feats = {(c.name, f.name): f for c in cranfield.components for f in c.features}
    up = np.array([0.0, 0.0, 1.0])
    for k in (1, 2, 3):
        assert np.allclose(_world(feats["Base", f"Face{k}"])[:3, 2], up)
        assert np.allclose(_world(feats["Sideplate1", f"Face{k}"])[:3, 2], -up)
    assert np.allclose(_world(feats["Sideplate1", "Face14"])[:3, 2], up)
    # every hole of Sideplate1 goes through the plate (entry on Face14, depth = thickness)
    top = _world(feats["Sideplate1", "Face14"])[2, 3]
    bottom = _world(feats["Sideplate1", "Face1"])[2, 3]
    for k in range(1, 6):
        hole = feats["Sideplate1", f"Hole{k}"]
        assert _world(hole)[2, 3] == pytest.approx(top)
        assert hole.length == pytest.approx(top - bottom)
    # the spacers' and axis' Shaft1 are shorter than the plate: they never reach the Base
    for name in ("Spacer1", "Spacer2", "Spacer3", "Spacer4", "Axis"):
        assert feats[name, "Shaft1"].length < top - bottom
        gap = _manifold(by[name]).min_gap(_manifold(by["Base"]), 5e-3)
        assert gap >= 1e-3, name


def test_cranfield_sideplate2_rests_on_the_spacing_piece(cranfield: Any) -> None:
    """Sideplate2's centre of mass lies over the spacing piece's top face (lying down, it is stable)."""
    by = {c.name: c for c in cranfield.components}
    com = csg.component_mesh(by["Sideplate2"]).center_mass
    lo, hi = csg.component_mesh(by["SpacingPiece"]).bounds
    assert lo[0] < com[0] < hi[0] and lo[1] < com[1] < hi[1]


# --------------------------------------------------------------------------- motor


def test_motor_has_the_fig6_relations(motor: Any) -> None:
    names = [c.name for c in motor.components]
    assert {"crank", "case_right"} <= set(names) and 4 <= len(names) <= 5
    ssrs = {_ssr_text(s) for r in motor.relations for s in r.ssrs}
    assert MOTOR_SSRS <= ssrs
    rel = next(r for r in motor.relations if {r.p.name, r.q.name} == {"crank", "case_right"})
    assert {_ssr_text(s) for s in rel.ssrs} == MOTOR_SSRS
    assert all(f.name == f.name.lower() for c in motor.components for f in c.features)


def test_cranfield_collars_fix_the_order(cranfield: Any) -> None:
    """The pegs' collars cannot pass the counterbored holes above them: the spacing piece
    comes after Spacer1 and Spacer2, the pendulum after the axis, Sideplate2 after every peg."""
    by = {c.name: c for c in cranfield.components}
    up = np.array([0.0, 0.0, 1.0])
    blocked = [("Spacer1", "SpacingPiece"), ("Spacer2", "SpacingPiece"), ("Axis", "Pendulum"),
               ("Spacer3", "Sideplate2"), ("Spacer4", "Sideplate2"), ("Axis", "Sideplate2")]
    for peg, above in blocked:
        hit = max(_overlap(by[above], by[peg], t * up) for t in np.linspace(0.5e-3, 30e-3, 60))
        assert hit > OVERLAP_TOLERANCE, (peg, "leaves upward through", above)
    # while each upper part alone lifts off freely
    for peg, above in blocked:
        for t in np.linspace(0.0, 30e-3, 31):
            assert _overlap(by[peg], by[above], t * up) <= OVERLAP_TOLERANCE, (above, "cannot lift off", peg)
