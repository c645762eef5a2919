"""Contacts derived from SSRs, checked against the meshes, written back into the model."""

from pathlib import Path

import numpy as np
import pytest

from highlap_mde.geometry.contacts import (
    FIT_NORMALS,
    assembly_contacts,
    check_contacts,
    derive_contacts,
    write_contacts,
)
from highlap_mde.model.resource import ModelSet

REPO = Path(__file__).resolve().parent.parent
CRANFIELD = REPO / "examples" / "cranfield" / "cranfield.assembly.xmi"
MOTOR = REPO / "examples" / "motor" / "motor.assembly.xmi"


@pytest.fixture()
def cranfield():
    return ModelSet().load(CRANFIELD)


def relation(assembly, p, q):
    return next(r for r in assembly.relations if r.p.name == p and r.q.name == q)


def test_against_region_is_the_overlap_with_normal_from_p_to_q(cranfield):
    r = relation(cranfield, "Sideplate1", "Base")
    contacts = derive_contacts(r)
    assert len(contacts) == 3
    for c in contacts:
        assert np.allclose(c.normal, (0, 0, -1))  # Sideplate1's underside faces the Base
        assert np.allclose(c.region[:, 2], 0.015)
        extent = c.region.max(axis=0) - c.region.min(axis=0)
        assert np.allclose(extent[:2], (0.03, 0.03))  # the 30 x 30 pads


def test_against_region_is_clipped_to_the_material(cranfield):
    r = relation(cranfield, "Sideplate1", "SpacingPiece")
    (c,) = derive_contacts(r)
    extent = c.region.max(axis=0) - c.region.min(axis=0)
    assert np.allclose(extent[:2], (0.17, 0.028), atol=1e-9)  # the spacing piece's footprint
    assert np.allclose(c.normal, (0, 0, 1))


def test_fits_gives_radial_line_contacts_around_the_axis(cranfield):
    r = relation(cranfield, "Spacer1", "Sideplate1")
    fits = [c for c in derive_contacts(r) if c.ssr.type.name == "fits"]
    assert len(fits) == FIT_NORMALS
    normals = np.array([c.normal for c in fits])
    assert np.allclose(normals[:, 2], 0) and np.allclose(normals.sum(axis=0), 0, atol=1e-12)
    for c in fits:
        assert len(c.region) == 2 and c.frictionless
        assert c.clearance == pytest.approx(0.0003)
        zs = sorted(c.region[:, 2])
        assert zs[0] == pytest.approx(0.017) and zs[1] == pytest.approx(0.025)  # shaft end to plate top


def test_shipped_examples_agree_with_their_meshes():
    for path in (CRANFIELD, MOTOR):
        a = ModelSet().load(path)
        assert check_contacts(assembly_contacts(a)) == []


def test_a_misplaced_feature_is_reported_with_its_line(cranfield):
    spacer = next(c for c in cranfield.components if c.name == "Spacer3")
    face = next(f for f in spacer.features if f.name == "Face1")
    face.frame.z -= 0.005  # 5 mm below the collar: the relation no longer touches
    diags = check_contacts(assembly_contacts(cranfield))
    assert diags and all(d.severity == "warning" for d in diags)
    d = diags[0]
    assert "Spacer3.Face1 against Sideplate1.Face14" in d.message and "mm" in d.message
    assert d.file.endswith("cranfield.assembly.xmi") and d.line > 0


def test_written_contacts_are_derived_and_used_as_given(cranfield, tmp_path):
    n = write_contacts(cranfield)
    assert n == len(assembly_contacts(cranfield))
    assert write_contacts(cranfield) == 0  # a second call adds nothing
    models = ModelSet()
    path = models.save(cranfield, tmp_path / "c.assembly.xmi")
    back = ModelSet().load(path)
    pcs = [pc for r in back.relations for pc in r.contacts]
    assert len(pcs) == n and all(pc.derived for pc in pcs)
    assert all(abs(np.linalg.norm(list(pc.normal)) - 1) < 1e-9 for pc in pcs)
