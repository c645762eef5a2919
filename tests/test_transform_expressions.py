import pytest

from highlap_mde.model.metamodel import metamodel
from highlap_mde.transform.expressions import ExpressionError, comparisons, copy_condition, parse, render

mm = metamodel()
SENSORS = {k: mm.task.Sensor(name=k, kind=mm.task.SensorKind.getEEnumLiteral(k))
           for k in ("Ip", "Ig", "Ef", "Ep", "St", "Sa", "Sf")}


@pytest.mark.parametrize("text, expected", [
    ("Ip(gripper) = init and Ig(gripper) = off", "S_Ip(gripper) = init ∧ S_Ig(gripper) = off"),
    ("S_Ep(peg) = no_peg ∨ S_Ef(gripper) ≥ epsilon", "S_Ep(peg) = no_peg ∨ S_Ef(gripper) ≥ epsilon"),
    ("Ef(TCP) >= epsilon & Ip(peg_tip.z) < hole_topz", "S_Ef(TCP) ≥ epsilon ∧ S_Ip(peg_tip.z) < hole_topz"),
    ("(Ip(a) = b | Ig(c) != d) & !(Ep(peg) = x)", "(S_Ip(a) = b ∨ S_Ig(c) ≠ d) ∧ ¬(S_Ep(peg) = x)"),
    ("Ip(TCP.xy) <= 0.005 or St(move) = TimeOut", "S_Ip(TCP.xy) ≤ 0.005 ∨ S_St(move) = TimeOut"),
])
def test_parse_render_round_trip(text, expected):
    condition = parse(text, SENSORS)
    assert render(condition) == expected
    assert render(parse(expected, SENSORS)) == expected


def test_and_binds_tighter_than_or():
    c = parse("Ip(a) = b or Ig(c) = d and Ep(e) = f", SENSORS)
    assert c.eClass.name == "Or"
    assert [o.eClass.name for o in c.operands] == ["Comparison", "And"]
    assert render(c) == "S_Ip(a) = b ∨ (S_Ig(c) = d ∧ S_Ep(e) = f)"


def test_comparisons_refer_to_the_given_sensors():
    c = parse("Ip(gripper) = init ∧ Sf(destroy) = Off", SENSORS)
    assert [x.sensor for x in comparisons(c)] == [SENSORS["Ip"], SENSORS["Sf"]]
    assert [x.operator.name for x in comparisons(c)] == ["eq", "eq"]


def test_copy_maps_sensors_and_values():
    other = {k: mm.task.Sensor(name=k, kind=s.kind) for k, s in SENSORS.items()}
    c = parse("Ip(gripper) = against_{k} ∨ Ef(face_{k}) ≥ epsilon", SENSORS)
    copy = copy_condition(c, lambda s: other[s.name], lambda v: v.replace("{k}", "2"))
    assert render(copy) == "S_Ip(gripper) = against_2 ∨ S_Ef(face_{k}) ≥ epsilon"
    assert all(x.sensor is other[x.sensor.name] for x in comparisons(copy))
    assert render(c) == "S_Ip(gripper) = against_{k} ∨ S_Ef(face_{k}) ≥ epsilon"  # the original is untouched


@pytest.mark.parametrize("text, position", [
    ("Ip(gripper) = init and", 22),
    ("Xx(gripper) = init", 0),
    ("Ip(gripper) init", 0),
    ("(Ip(a) = b", 10),
])
def test_errors_name_the_position(text, position):
    with pytest.raises(ExpressionError) as info:
        parse(text, SENSORS)
    assert info.value.position == position


def test_unknown_sensor_is_named():
    with pytest.raises(ExpressionError, match="unknown sensor 'Sa'"):
        parse("Sa(emergency) = Off", {"Ip": SENSORS["Ip"]})
