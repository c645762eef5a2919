"""The runtime's condition vocabulary follows the metamodel's enumerations.

The stdlib-only runtime cannot read ``metamodel/*.ecore`` at run time, so
``highlap_mde.runtime.vocabulary`` declares the literals again; these tests fail
as soon as a literal is added, removed or renamed on one side only.
"""

from __future__ import annotations

import pytest

from highlap_mde.model.metamodel import metamodel
from highlap_mde.runtime import vocabulary as v

#: (package, enumeration) -> the runtime's constant, in the enumeration's order
TIED = {
    ("task", "SensorKind"): v.SENSOR_KINDS,
    ("task", "ComparisonOperator"): tuple(v.OPERATORS),
    ("task", "ComplianceAxis"): v.COMPLIANCE_AXES,
    ("task", "CentreOfCompliance"): v.CENTRES_OF_COMPLIANCE,
    ("task", "ToolState"): v.TOOL_STATES,
    ("assembly", "ToolKind"): v.TOOL_KINDS,
}


def _literals(package: str, enum: str) -> tuple[str, ...]:
    classifier = getattr(getattr(metamodel(), package), enum)
    return tuple(lit.name for lit in sorted(classifier.eLiterals, key=lambda lit: lit.value))


@pytest.mark.parametrize(("package", "enum"), list(TIED), ids=lambda x: x)
def test_runtime_constant_lists_the_enumeration(package: str, enum: str) -> None:
    ecore = _literals(package, enum)
    runtime = TIED[package, enum]
    only_ecore = [x for x in ecore if x not in runtime]
    only_runtime = [x for x in runtime if x not in ecore]
    assert not only_ecore and not only_runtime and ecore == runtime, (
        f"{package}.ecore {enum} {list(ecore)} and the runtime's vocabulary {list(runtime)} differ: "
        f"only in the metamodel {only_ecore}, only in the runtime {only_runtime} "
        "(change highlap_mde/runtime/vocabulary.py and the metamodel together)")


def test_every_operator_has_both_spellings() -> None:
    assert set(v.PYTHON_OPERATORS) == set(v.OPERATORS)
    assert len(set(v.OPERATORS.values())) == len(v.OPERATORS)


def test_states_and_failure_terms_are_of_the_vocabulary() -> None:
    assert set(v.TOOL_STATES) <= v.STATE_LITERALS
    assert not v.STATE_LITERALS & set(v.TOOL_KINDS)
    for kind, value in v.FAILURE_TERMS:
        assert kind in v.SENSOR_KINDS and value in v.STATE_LITERALS
