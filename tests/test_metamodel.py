"""The metamodel itself: documented for Eclipse users, vectors not unique, defaults as literals."""

from pathlib import Path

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


def test_a_second_load_of_an_unchanged_file_is_the_loaded_model(tmp_path: Path) -> None:
    """ModelSet.load of a file it loaded whole returns that model without reading the file
    again while the file is unchanged; a wrong expected class is still the located error,
    and a changed file is read and checked again."""
    import shutil

    from highlap_mde.errors import ValidationError
    from highlap_mde.model.resource import ModelSet

    src = Path(__file__).resolve().parent.parent / "examples" / "cranfield"
    for f in src.glob("*.xmi"):
        shutil.copy(f, tmp_path / f.name)
    path = tmp_path / "cranfield.assembly.xmi"
    models = ModelSet()
    first = models.load(path)
    assert models.load(path, expected="assembly.Assembly") is first
    with pytest.raises(ValidationError, match="wrong root class"):
        models.load(path, expected="andor.AndOrGraph")
    text = path.read_text()
    path.write_text(text.replace("<components ", "<componentz ", 1))
    with pytest.raises(ValidationError, match="componentz"):
        models.load(path, expected="assembly.Assembly")
