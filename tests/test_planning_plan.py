"""The planner on models: closed forms through plan(), the motor of Fig. 3/6, Cranfield (section V)."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from highlap_mde.cli import main
from highlap_mde.codegen.documents import render_dot, render_plan_text
from highlap_mde.geometry.collision import SweepChecker
from highlap_mde.geometry.convex import convex_pieces
from highlap_mde.model.metamodel import metamodel
from highlap_mde.model.resource import ModelSet
from highlap_mde.planning import (
    PlanOptions,
    parse_plan_text,
    plan,
    plan_blocks,
    plan_with_result,
    resolve_plan,
)
from highlap_mde.planning.planner import _Context

REPO = Path(__file__).resolve().parent.parent
MOTOR = REPO / "examples" / "motor" / "motor.assembly.xmi"
CRANFIELD = REPO / "examples" / "cranfield" / "cranfield.assembly.xmi"


def synthetic(n: int, edges: list[tuple[int, int]]):
    """n boxes in a row, one 'against' relation per edge (no geometry is needed)."""
    A = metamodel().assembly
    asm = A.Assembly(name="synthetic")
    comps = []
    for i in range(n):
        c = A.Component(name=f"P{i}", base=A.Frame(x=0.1 * i), solid=A.Box(sx=0.1, sy=0.1, sz=0.1))
        c.features.append(A.Feature(name="right", type=A.FeatureType.face, frame=A.Frame(x=0.05, qw=0.7071068, qy=0.7071068),
                                    width=0.1, height=0.1))
        asm.components.append(c)
        comps.append(c)
    for i, j in edges:
        fi = A.Feature(name=f"f{i}_{j}", type=A.FeatureType.face, frame=A.Frame(), width=0.1, height=0.1)
        fj = A.Feature(name=f"f{j}_{i}", type=A.FeatureType.face, frame=A.Frame(qw=0.0, qx=1.0), width=0.1, height=0.1)
        comps[i].features.append(fi)
        comps[j].features.append(fj)
        r = A.Relation(p=comps[i], q=comps[j])
        r.ssrs.append(A.SpatialRelation(featureP=fi, featureQ=fj, type=A.RelationType.against))
        asm.relations.append(r)
    return asm


def catalan(n):
    return math.comb(2 * n, n) // (n + 1)


@pytest.mark.parametrize("n", [1, 2, 3, 5, 8, 10])
def test_connectivity_only_chain_matches_closed_forms(n):
    g = plan(synthetic(n, [(i, i + 1) for i in range(n - 1)]), PlanOptions(connectivity_only=True))
    assert len(g.nodes) == n * (n + 1) // 2
    assert len(g.hyperarcs) == (n**3 - n) // 6
    assert g.planCount == catalan(n - 1)


@pytest.mark.parametrize("n", [2, 4, 6, 7])
def test_connectivity_only_complete_matches_closed_forms(n):
    g = plan(synthetic(n, [(i, j) for i in range(n) for j in range(i + 1, n)]), PlanOptions(connectivity_only=True))
    assert len(g.nodes) == 2**n - 1
    assert len(g.hyperarcs) == (3**n - 2 ** (n + 1) + 1) // 2
    assert g.planCount == math.prod(range(2 * n - 3, 0, -2))


@pytest.fixture(scope="module")
def motor():
    models = ModelSet()
    assembly = models.load(MOTOR)
    graph, result = plan_with_result(assembly)
    return models, assembly, graph, result


def names(node):
    return {c.name for c in node.components}


def test_motor_crank_into_case_right(motor):
    _, _, graph, _ = motor
    arcs = [h for h in graph.hyperarcs if names(h.parent) == {"crank", "case_right"}]
    assert len(arcs) == 1
    h = arcs[0]
    assert names(h.active) == {"crank"} and names(h.passive) == {"case_right"}
    # the crank's collar (face3 against face6) stops it: a half line, not a line
    assert h.localDepartSpace.name == "halfline"
    assert np.allclose(list(h.departDirection), (0, 0, 1))
    assert h.stability.name == "PARTIAL"
    assert {s.type.name for s in h.ssrs} == {"fits", "against"}


def test_motor_best_plan_starts_with_the_crank_and_round_trips(motor):
    _, _, graph, _ = motor
    best = graph.plans[0]
    assert names(best.hyperarcs[0].parent) == {"crank", "case_right"}
    assert names(best.hyperarcs[-1].parent) == names(graph.root)
    text = render_plan_text(graph)
    assert text.startswith("Parent node: ")
    assert "SSR: shaft2 of crank fits hole2 of case_right\n      face3 of crank against face6 of case_right" in text
    blocks = parse_plan_text(text)
    assert blocks == plan_blocks(graph)
    assert resolve_plan(blocks, graph) == list(best.hyperarcs)


def test_fig6_layout_exactly(motor):
    _, _, graph, _ = motor
    h = graph.plans[0].hyperarcs[0]
    expected = f"""Parent node: {h.parent.number}
Elements: 2, case_right, crank
Node-Costs: {h.parent.nodeCost:.5f}
Arc-Costs: {h.arcCost:.5f}
Stability: PARTIAL
Depart: HALFLINE
SSR: shaft2 of crank fits hole2 of case_right
      face3 of crank against face6 of case_right

Left node: {h.active.number}
Elements: 1, crank
Node-Costs: 0.00000
active
Stability: TOTAL
Depart: SPACE

Right node: {h.passive.number}
Elements: 1, case_right
Node-Costs: 0.00000
passive
Stability: TOTAL
Depart: SPACE

Parent node: """
    assert render_plan_text(graph).startswith(expected)


def test_parser_names_the_bad_line(motor):
    _, _, graph, _ = motor
    text = render_plan_text(graph).replace("Arc-Costs:", "Arc-Cost:", 1)
    from highlap_mde.errors import PlanningError

    with pytest.raises(PlanningError) as info:
        parse_plan_text(text)
    assert info.value.line == 4


def test_graph_saves_and_reloads_with_references_into_the_assembly(motor, tmp_path):
    _, assembly, graph, _ = motor
    models = ModelSet()
    asm_copy = tmp_path / "motor.assembly.xmi"
    shutil.copy(MOTOR, asm_copy)
    a2 = models.load(asm_copy)
    g2 = plan(a2)
    out = models.save(g2, tmp_path / "motor.andor.xmi")
    text = out.read_text()
    assert 'href="motor.assembly.xmi#crank"' in text
    back = ModelSet().load(out, expected="andor.AndOrGraph")
    assert back.planCount == graph.planCount and len(back.hyperarcs) == len(graph.hyperarcs)
    assert back.plans[0].hyperarcs[0].ssrs[0].featureP.name == "shaft2"
    assert models.save(g2, tmp_path / "again.andor.xmi").read_bytes() == out.read_bytes()


def test_graph_loads_in_eclipse_emf(emf, motor, tmp_path):
    models = ModelSet()
    shutil.copy(MOTOR, tmp_path / "motor.assembly.xmi")
    g = plan(models.load(tmp_path / "motor.assembly.xmi"))
    models.save(g, tmp_path / "motor.andor.xmi")
    result = emf.run([tmp_path / "motor.andor.xmi"], base=tmp_path, out=tmp_path / "emf")
    assert result.returncode == 0, result.output
    assert not result.errors, result.output


def test_k_best_plans_are_ranked(motor):
    _, assembly, _, _ = motor
    g = plan(assembly, PlanOptions(k_best=3))
    costs = [p.totalCost for p in g.plans]
    assert [p.rank for p in g.plans] == list(range(1, len(costs) + 1))
    assert costs == sorted(costs) and len(costs) == min(3, g.planCount)


def test_weights_change_the_costs(motor):
    _, assembly, graph, _ = motor
    g = plan(assembly, PlanOptions(weights={"parallelism": 0.0}))
    assert all(h.costs.parallelism >= 0 for h in g.hyperarcs)
    assert g.weights.parallelism == 0.0
    assert g.plans[0].totalCost <= graph.plans[0].totalCost


def test_hierarchy_keeps_subassemblies_as_subtrees(motor):
    models = ModelSet()
    assembly = models.load(MOTOR)
    A = metamodel().assembly
    comps = {c.name: c for c in assembly.components}
    top = A.Subassembly(name="motor")
    group = A.Subassembly(name="crank_gear")
    group.components.extend([comps["crank"], comps["gear"]])
    top.children.append(group)
    top.components.extend([comps["case_right"], comps["case_left"]])
    assembly.hierarchy = top
    g = plan(assembly, PlanOptions(k_best=10))
    for node in g.nodes:
        s = names(node)
        inter = s & {"crank", "gear"}
        assert not inter or inter == {"crank", "gear"} or s <= {"crank", "gear"}
    for p in g.plans:
        assert any(names(h.parent) == {"crank", "gear"} for h in p.hyperarcs)


def test_interpenetrating_halves_have_an_empty_depart_space():
    asm = synthetic(2, [(0, 1)])
    comps = list(asm.components)
    comps[1].base.x = 0.09  # 10 mm of overlap, more than any tolerance
    ctx = _Context(asm, PlanOptions())
    ctx.geometry()
    assert ctx.depart_kind(0b01, 0b10) == "empty"
    comps[1].base.x = 0.1
    from highlap_mde.geometry import clear_cache

    clear_cache()
    ctx = _Context(asm, PlanOptions())
    ctx.geometry()
    assert ctx.depart_kind(0b01, 0b10) == "halfspace"
    g = plan(asm)
    assert g.planCount == 1


@pytest.fixture(scope="module")
def cranfield():
    models = ModelSet()
    assembly = models.load(CRANFIELD)
    graph, result = plan_with_result(assembly)
    return assembly, graph, result


def test_cranfield_best_plan_is_the_papers(cranfield):
    assembly, graph, _ = cranfield
    steps = graph.plans[0].hyperarcs
    assert len(steps) == 9
    actives = [names(h.active) for h in steps]
    assert all(len(a) == 1 for a in actives), actives
    order = [next(iter(a)) for a in actives]
    # Sideplate1 put down on the Base first
    assert order[0] == "Sideplate1" and names(steps[0].passive) == {"Base"}
    assert steps[0].localDepartSpace.name == "halfspace"
    # spacers and axis into Sideplate1 after that, each a peg in a hole with a shoulder
    for part in ("Spacer1", "Spacer2", "Spacer3", "Spacer4", "Axis"):
        h = steps[order.index(part)]
        assert {"Base", "Sideplate1"} <= names(h.passive)
        assert h.localDepartSpace.name == "halfline"
        assert any(s.type.name == "fits" and s.featureQ.eContainer().name == "Sideplate1" for s in h.ssrs)
    assert order.index("SpacingPiece") > max(order.index("Spacer1"), order.index("Spacer2"))
    assert order.index("Pendulum") > order.index("Axis")
    # Sideplate2 last, over all five pegs
    last = steps[-1]
    assert order[-1] == "Sideplate2"
    fits = [s for s in last.ssrs if s.type.name == "fits"]
    assert {s.featureP.eContainer().name for s in fits} == {"Spacer1", "Spacer2", "Spacer3", "Spacer4", "Axis"}


def test_cranfield_best_plan_is_feasible(cranfield):
    assembly, graph, _ = cranfield
    comps = list(assembly.components)
    index = {c.name: i for i, c in enumerate(comps)}
    checker = SweepChecker([convex_pieces(c) for c in comps])
    for h in graph.plans[0].hyperarcs:
        active = [index[c.name] for c in h.active.components]
        passive = [index[c.name] for c in h.passive.components]
        d = np.array(list(h.departDirection))
        assert h.localDepartSpace.name not in ("empty", "point")
        assert not checker.interpenetrates(active, passive)
        assert checker.sweep_free(active, passive, d)
        # and the opposite direction is blocked: the pegs really sit in their holes
        assert not checker.sweep_free(active, passive, -d)
        assert h.parent.stability.name in ("TOTAL", "PARTIAL")


def test_cranfield_text_round_trips(cranfield):
    _, graph, _ = cranfield
    text = render_plan_text(graph)
    assert resolve_plan(parse_plan_text(text), graph) == list(graph.plans[0].hyperarcs)
    dot = render_dot(graph)
    assert dot.count("penwidth=2.5") >= 9 * 3


def run_cli(args, capsys):
    code = main(args)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_cli_plan_json(tmp_path, capsys):
    code, out, err = run_cli(["plan", str(MOTOR), "-o", str(tmp_path), "--json"], capsys)
    assert code == 0, err
    doc = json.loads(out)
    for key in ("nodes", "hyperarcs", "plans", "seconds", "best_plan"):
        assert key in doc
    first = doc["best_plan"][0]
    assert first["active"] == ["crank"] and first["passive"] == ["case_right"]
    assert "crank.shaft2 fits case_right.hole2" in first["ssr"]
    assert first["lds"] == "halfline" and first["stability"] == "PARTIAL"
    assert set(first) >= {"parent", "active", "passive", "ssr", "lds", "depart", "stability", "node_cost", "arc_cost"}
    for suffix in (".andor.xmi", ".plan.txt", ".andor.dot"):
        assert (tmp_path / f"motor{suffix}").is_file()


def test_cli_plan_best_only_keeps_the_best_plan_and_does_not_count(tmp_path, capsys):
    code, out, err = run_cli(["plan", str(MOTOR), "-o", str(tmp_path / "full"), "--json", "--full"], capsys)
    assert code == 0, err
    full = json.loads(out)
    code, out, err = run_cli(["plan", str(MOTOR), "-o", str(tmp_path / "best"), "--json", "--best-only"], capsys)
    assert code == 0, err
    best = json.loads(out)
    assert (full["mode"], best["mode"]) == ("full", "best-only")
    assert best["plans"] is None and full["plans"] == 3
    def steps(doc):  # hyperarc numbers differ: the smaller graph numbers its own
        return [{k: v for k, v in step.items() if k != "number"} for step in doc["best_plan"]]

    assert steps(best) == steps(full) and best["best_cost"] == full["best_cost"]
    assert err == ""  # no progress line without a terminal
    saved = ModelSet().load(tmp_path / "best" / "motor.andor.xmi")
    assert saved.planCount is None and len(saved.plans) == 1
    # the k best need the whole graph, and the two modes exclude each other
    code, out, _ = run_cli(["plan", str(MOTOR), "-o", str(tmp_path / "k"), "--json", "--best-only", "-k", "2"], capsys)
    assert code == 1 and "--full" in json.loads(out)["error"]
    with pytest.raises(SystemExit) as exc:
        main(["plan", str(MOTOR), "--best-only", "--full"])
    assert exc.value.code == 2


def test_cli_plan_draws_the_svg_with_graphviz(tmp_path, capsys, graphviz):
    code, _, err = run_cli(["plan", str(MOTOR), "-o", str(tmp_path)], capsys)
    assert code == 0, err
    assert (tmp_path / "motor.andor.svg").read_text().lstrip().startswith("<?xml")


def test_cli_bad_model_writes_nothing(tmp_path, capsys):
    bad = tmp_path / "bad.assembly.xmi"
    bad.write_text(MOTOR.read_text().replace('featureQ="case_right.hole2"', 'featureQ="case_right.nohole"'))
    out = tmp_path / "out"
    code, _, err = run_cli(["plan", str(bad), "-o", str(out)], capsys)
    assert code == 1
    assert "bad.assembly.xmi:" in err and "Traceback" not in err
    assert not out.exists()


def test_cli_write_contacts(tmp_path, capsys):
    code, _, err = run_cli(["plan", str(MOTOR), "-o", str(tmp_path), "--write-contacts"], capsys)
    assert code == 0, err
    a = ModelSet().load(tmp_path / "motor.assembly.xmi")
    contacts = [pc for r in a.relations for pc in r.contacts]
    assert contacts and all(pc.derived for pc in contacts)
    assert 'href="motor.assembly.xmi#' in (tmp_path / "motor.andor.xmi").read_text()


def test_cranfield_equal_cost_steps_follow_the_model_order_as_in_the_paper(cranfield):
    _, graph, _ = cranfield
    order = [h.active.components[0].name for h in graph.plans[0].hyperarcs]
    # RT_1 .. RT_9 of section V-B
    assert order == ["Sideplate1", "Spacer1", "Spacer2", "Spacer3", "Spacer4", "Axis", "SpacingPiece", "Pendulum",
                     "Sideplate2"]


def test_unconnected_components_are_a_located_planning_error(tmp_path, capsys):
    text = MOTOR.read_text()
    start = text.index('  <relations p="case_left" q="case_right">')
    end = text.index("</relations>", start) + len("</relations>\n")
    start2 = text.index('  <relations p="crank" q="case_left">')
    end2 = text.index("</relations>", start2) + len("</relations>\n")
    cut = text[:start2] + text[end2:start] + text[end:]
    bad = tmp_path / "apart.assembly.xmi"
    bad.write_text(cut)
    code, _, err = run_cli(["plan", str(bad), "-o", str(tmp_path / "out")], capsys)
    assert code == 1 and "unconnected groups" in err and "case_left" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_unknown_weight_is_a_planning_error(motor):
    from highlap_mde.errors import PlanningError

    _, assembly, _, _ = motor
    with pytest.raises(PlanningError):
        plan(assembly, PlanOptions(weights={"speed": 1.0}))


def test_written_contacts_plan_the_same(motor, tmp_path, capsys):
    code, _, err = run_cli(["plan", str(MOTOR), "-o", str(tmp_path), "--write-contacts", "--json"], capsys)
    assert code == 0, err
    first = ModelSet()
    g1 = plan(first.load(MOTOR))
    g2 = plan(ModelSet().load(tmp_path / "motor.assembly.xmi"))
    assert [h.arcCost for h in g1.hyperarcs] == [h.arcCost for h in g2.hyperarcs]
    assert [n.stability for n in g1.nodes] == [n.stability for n in g2.nodes]


def test_write_contacts_never_overwrites_the_input(tmp_path, capsys):
    model = tmp_path / "motor.assembly.xmi"
    shutil.copy(MOTOR, model)
    before = model.read_bytes()
    code, _, err = run_cli(["plan", str(model), "-o", str(tmp_path), "--write-contacts"], capsys)
    assert code == 1 and "overwrite" in err
    assert model.read_bytes() == before


def test_progress_lines_name_cuts_nodes_and_best_cost(motor, monkeypatch):
    """A long plan reports (here: every expansion) what it has examined and the best cost so far."""
    import highlap_mde.planning.cutsets as cutsets
    import highlap_mde.planning.topdown as topdown

    monkeypatch.setattr(topdown, "PROGRESS_EVERY", 0.0)
    monkeypatch.setattr(cutsets, "PROGRESS_EVERY", 0.0)
    for best_only, words in ((True, ("subassemblies expanded", "cuts examined", "best cost so far")),
                             (False, ("nodes expanded", "cuts examined", "best cost"))):
        lines: list[str] = []
        plan(motor[1], PlanOptions(best_only=best_only, progress=lines.append))
        assert lines and all(w in lines[-1] for w in words), lines


def test_a_stopped_best_plan_search_states_its_gap(motor):
    """At its limit of expanded subassemblies the search keeps a feasible plan and states a
    proven optimality gap (the plan's cost less an admissible bound of the best cost)."""
    from highlap_mde.planning import plan_with_result

    cranfield = ModelSet().load(CRANFIELD)
    exact, r_exact = plan_with_result(cranfield, PlanOptions(best_only=True))
    stopped, r_stopped = plan_with_result(cranfield, PlanOptions(best_only=True, search_limit=2))
    assert r_exact.stats["exact"] and r_exact.stats["optimality_gap"] == 0.0
    assert not r_stopped.stats["exact"]
    best, found = exact.plans[0].totalCost, stopped.plans[0].totalCost
    lower = r_stopped.stats["lower_bound"]
    assert lower <= best + 1e-12 <= found + 2e-12
    assert r_stopped.stats["optimality_gap"] == pytest.approx(found - lower, abs=1e-9)
    assert len(stopped.plans[0].hyperarcs) == len(cranfield.components) - 1
