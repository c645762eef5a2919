"""The metamodel, loaded dynamically from the ``.ecore`` files in ``metamodel/``.

The ``.ecore`` files are the single source of truth: no model class is declared
in Python. :func:`metamodel` loads the three packages once and returns them::

    >>> mm = metamodel()
    >>> c = mm.assembly.Component(name="Base")
    >>> c.eClass.name
    'Component'
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

from pyecore.ecore import EClass, EEnum, EPackage
from pyecore.resources import URI, ResourceSet

from highlap_mde._resources import data_dir

__all__ = ["Metamodel", "metamodel", "PACKAGE_FILES", "ecore_file"]

#: package name -> .ecore file name, in dependency order
PACKAGE_FILES = {"assembly": "assembly.ecore", "andor": "andor.ecore", "task": "task.ecore"}


class _Package:
    """Attribute access to the classifiers of one EPackage (``mm.assembly.Component``)."""

    def __init__(self, epackage: EPackage) -> None:
        self.epackage = epackage
        self.nsURI: str = epackage.nsURI
        self.nsPrefix: str = epackage.nsPrefix
        self.name: str = epackage.name

    def __getattr__(self, name: str) -> Any:
        classifier = self.epackage.getEClassifier(name)
        if classifier is None:
            raise AttributeError(f"the metamodel package {self.name!r} has no classifier {name!r}")
        # kept on the instance: the next access finds it without asking the package (a
        # linear search by name), and the loaded metamodel never changes
        self.__dict__[name] = classifier
        return classifier

    def classifiers(self) -> list[Any]:
        return list(self.epackage.eClassifiers)


@dataclass(frozen=True)
class Metamodel:
    """The three packages of DESIGN section 3 and the resource set that holds them."""

    assembly: _Package
    andor: _Package
    task: _Package
    resource_set: ResourceSet

    def packages(self) -> list[_Package]:
        return [self.assembly, self.andor, self.task]

    def by_uri(self, ns_uri: str) -> _Package | None:
        return next((p for p in self.packages() if p.nsURI == ns_uri), None)

    def classifier(self, qualified: str) -> EClass | EEnum:
        """``"assembly.Component"`` -> the EClass."""
        pkg, _, name = qualified.partition(".")
        return getattr(getattr(self, pkg), name)

    def register(self, rset: ResourceSet) -> ResourceSet:
        """Make the packages known to another resource set (by nsURI)."""
        for p in self.packages():
            rset.metamodel_registry[p.nsURI] = p.epackage
        return rset


def ecore_file(package: str) -> Path:
    """The ``.ecore`` file of a package (``"assembly"`` -> ``.../metamodel/assembly.ecore``)."""
    return data_dir("metamodel") / PACKAGE_FILES[package]


@lru_cache(maxsize=1)
def metamodel() -> Metamodel:
    """Load the metamodel once per process."""
    rset = ResourceSet()
    packages: dict[str, _Package] = {}
    for name in PACKAGE_FILES:
        resource = rset.get_resource(URI(str(ecore_file(name))))
        epackage = resource.contents[0]
        rset.metamodel_registry[epackage.nsURI] = epackage
        packages[name] = _Package(epackage)
    # Resolve the cross-package proxies (andor -> assembly, task -> andor) now, so that
    # no later access pays for it or meets a half-resolved type.
    for p in packages.values():
        for classifier in p.epackage.eClassifiers:
            if isinstance(classifier, EClass):
                for feature in classifier.eStructuralFeatures:
                    etype = feature.eType
                    if hasattr(etype, "force_resolve"):
                        etype.force_resolve()
    return Metamodel(resource_set=rset, **packages)
