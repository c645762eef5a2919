"""The metamodel itself: documented for Eclipse users, vectors not unique, defaults as literals."""

import pytest
from pyecore.ecore import EAttribute, EClass

from highlap_mde.model.metamodel import metamodel

GENMODEL = "http://www.eclipse.org/emf/2002/GenModel"


def _classifiers():
    mm = metamodel()
    return [(p.name, c) for p in mm.packages() for c in p.classifiers()]


@pytest.mark.parametrize("package,classifier", _classifiers(), ids=lambda v: getattr(v, "name", v))
def test_every_classifier_is_documented(package, classifier):
    docs = [a.details.get("documentation") for a in classifier.eAnnotations if a.source == GENMODEL]
    assert docs and docs[0], f"{package}.{classifier.name} has no GenModel documentation"


def test_multi_valued_numbers_are_not_unique():
    for _, c in _classifiers():
        if isinstance(c, EClass):
            for f in c.eStructuralFeatures:
                if isinstance(f, EAttribute) and f.many and f.eType.name in ("EDouble", "EInt"):
                    assert f.unique is False, f"{c.name}.{f.name} must set unique=false"
