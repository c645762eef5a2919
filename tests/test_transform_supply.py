"""Where parts are picked up: the supply area of the workcell, a component's own ``supply`` frame."""

import json
import math
from itertools import combinations

import numpy as np
import pytest
from transform_models import CASES, build_graph

from highlap_mde._resources import data_dir
from highlap_mde.errors import Diagnostic
from highlap_mde.model import frames
from highlap_mde.model.resource import ModelSet
from highlap_mde.model.semantics import check_semantics
from highlap_mde.transform import classify, decompose
from highlap_mde.transform.decompose import supply_area, supply_layout
from highlap_mde.transform.geometry import world_points

EXAMPLES = data_dir("examples")
WORKCELL = json.loads((data_dir("sim") / "workcell.json").read_text(encoding="utf-8"))


def _decomposed(fixture, tmp_path):
    models, graph = build_graph(f"{fixture}.assembly.xmi", CASES[fixture][0], tmp_path)
    diagnostics: list[Diagnostic] = []
    return graph, decompose(classify(graph, diagnostics=diagnostics), diagnostics=diagnostics)


def _frame(task, name):
    return frames.to_matrix(next(f.frame for f in task.frames if f.name == name))


def _boxes(assembly):
    """(min, max) corners of every laid-out part's bounding box at its supply pose."""
    layout = supply_layout(assembly)
    out = {}
    for c in assembly.components:
        if id(c) not in layout:
            continue
        T = layout[id(c)] @ np.linalg.inv(frames.world_matrix(c))
        pts = world_points(c) @ T[:3, :3].T + T[:3, 3]
        out[c.name] = (pts.min(axis=0), pts.max(axis=0))
    return out


def test_a_single_part_is_grasped_at_its_supply_slot(tmp_path):
    graph, program = _decomposed("peg_in_hole", tmp_path)
    task = program.tasks[0]
    peg = task.active[0]
    slot = supply_layout(graph.assembly)[id(peg)]
    T = slot @ np.linalg.inv(frames.world_matrix(peg))
    assembled = _frame(task, "assembly")
    grasp = _frame(task, "grasp")
    # the assembled grasp moved with the part to its slot; the hole and assembly stay assembled
    assert np.allclose(grasp, T @ assembled)
    assert np.linalg.norm(grasp[:3, 3] - assembled[:3, 3]) > 0.05
    assert np.allclose(grasp[:3, :3], assembled[:3, :3])  # orientation kept
    assert _frame(task, "hole")[:3, 3][:2] == pytest.approx(assembled[:3, 3][:2])
    # the part rests on the supply plane: its lowest point at the plane's height
    pts = world_points(peg) @ T[:3, :3].T + T[:3, 3]
    assert float(pts[:, 2].min()) == pytest.approx(WORKCELL["supply"]["origin"][2])
    # the first slot starts at the area's origin along the row, or farther along it where its
    # centre comes to lie min_distance from the arm's base (the peg's slot: origin's is too near)
    area = supply_area()
    start = float((pts @ area["row"]).min())
    centre = (pts.min(axis=0) + pts.max(axis=0)) / 2.0
    reach = float(np.linalg.norm((centre - area["robot_base"])[:2]))
    origin_start = float(area["origin"] @ area["row"])
    assert start == pytest.approx(origin_start) or (start > origin_start and reach == pytest.approx(area["min_distance"]))
    assert reach >= area["min_distance"] - 1e-9


def test_a_given_supply_frame_is_used(tmp_path):
    graph, program = _decomposed("peg_in_hole", tmp_path)
    task = program.tasks[0]
    peg = task.active[0]
    given = frames.matrix(0.3, -0.25, 0.0, math.cos(0.25), 0.0, 0.0, math.sin(0.25))  # turned 0.5 rad about z
    peg.supply = frames.from_matrix(given)
    decompose(program)
    task = program.tasks[0]
    expected = given @ np.linalg.inv(frames.world_matrix(peg)) @ _frame(task, "assembly")
    assert np.allclose(_frame(task, "grasp"), expected)
    # approach and depart are mapped with the part too
    off = next(p.value for p in task.parameters if p.name == "approach_offset")
    up = given[:3, :3] @ np.linalg.inv(frames.world_matrix(peg))[:3, :3] @ np.array([0.0, 0.0, 1.0])
    assert _frame(task, "approach_grasp")[:3, 3] == pytest.approx(expected[:3, 3] + off * up)


@pytest.mark.parametrize("name", ["cranfield", "motor"])
def test_supply_slots_do_not_overlap_and_lie_in_the_workcell(name):
    assembly = ModelSet().load(EXAMPLES / name / f"{name}.assembly.xmi", expected="assembly.Assembly")
    boxes = _boxes(assembly)
    assert set(boxes) == {c.name for c in assembly.components if not c.fixed}
    spacing = WORKCELL["supply"]["spacing"]
    for (a, (lo_a, hi_a)), (b, (lo_b, hi_b)) in combinations(boxes.items(), 2):
        gap = max(lo_b[0] - hi_a[0], lo_a[0] - hi_b[0], lo_b[1] - hi_a[1], lo_a[1] - hi_b[1])
        assert gap >= spacing - 1e-9, f"{a} and {b} overlap in the supply area"
    product = np.concatenate([world_points(c) for c in assembly.components])
    p_lo, p_hi = product.min(axis=0), product.max(axis=0)
    base = np.array(WORKCELL["robot"]["base"])
    for part, (lo, hi) in boxes.items():
        assert lo[2] == pytest.approx(WORKCELL["table"]["top"])  # resting on the table
        assert lo[1] >= p_hi[1] or hi[1] <= p_lo[1] or lo[0] >= p_hi[0] or hi[0] <= p_lo[0], part
        for axis, key in enumerate("xy"):
            assert WORKCELL["table"][key][0] <= lo[axis] and hi[axis] <= WORKCELL["table"][key][1]
            assert WORKCELL["workspace"][key][0] <= lo[axis] and hi[axis] <= WORKCELL["workspace"][key][1]
        for corner in np.array(np.meshgrid(*zip(lo, hi, strict=True))).T.reshape(-1, 3):
            assert np.linalg.norm(corner - base) <= WORKCELL["robot"]["reach"], part


def test_two_parts_get_different_slots(tmp_path):
    graph, program = _decomposed("two_pegs", tmp_path)
    assembly = graph.assembly
    # the fixed base has no slot; make it movable, drop the plate's own supply pose (the model names
    # one inside the arm's reach for the workcell) and both parts are laid out apart
    assembly.components[0].fixed = False
    assembly.components[1].supply = None
    boxes = _boxes(assembly)
    (lo_a, hi_a), (lo_b, hi_b) = boxes.values()
    assert hi_a[0] + WORKCELL["supply"]["spacing"] <= lo_b[0] + 1e-9 or hi_a[1] <= lo_b[1] or hi_b[1] <= lo_a[1]


def test_a_supply_frame_that_is_no_rigid_transform_is_a_located_error(tmp_path):
    models = ModelSet()
    assembly = models.load(EXAMPLES / "motor" / "motor.assembly.xmi", expected="assembly.Assembly")
    crank = next(c for c in assembly.components if c.name == "crank")
    crank.supply = frames.from_matrix(np.eye(4))
    crank.supply.qw = 2.0
    path = tmp_path / "motor.assembly.xmi"
    models.save(assembly, path)
    loaded = ModelSet().load(path, expected="assembly.Assembly")
    found = [d for d in check_semantics(loaded) if d.severity == "error"]
    assert any("rigid" in d.message and d.file and d.line and "crank" in (d.path or "") for d in found), found


def test_a_multi_part_active_half_is_picked_where_it_was_assembled(tmp_path):
    graph, program = _decomposed("peg_in_hole", tmp_path)
    task = program.tasks[0]
    assert not np.allclose(_frame(task, "grasp"), _frame(task, "assembly"))
    # with a second part in the active half, the subassembly was built in place: no supply slot
    other = next(c for c in graph.assembly.components if c.name != task.active[0].name)
    task.active.append(other)
    decompose(program)
    task = program.tasks[0]
    assert np.allclose(_frame(task, "grasp"), _frame(task, "assembly"))
