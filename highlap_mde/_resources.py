"""The one place that finds the data folders shipped with the package.

In a source checkout (and an editable install) the folders ``metamodel/``,
``generators/``, ``sim/`` and ``examples/`` sit at the top of the repository; in
a wheel they are package data under ``highlap_mde/_data/``.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["data_dir", "DATA_FOLDERS"]

DATA_FOLDERS = ("metamodel", "generators", "sim", "examples")

_PACKAGE = Path(__file__).resolve().parent


def data_dir(name: str) -> Path:
    """Return the folder ``name`` (one of :data:`DATA_FOLDERS`).

    >>> data_dir("metamodel").joinpath("assembly.ecore").is_file()
    True
    """
    if name not in DATA_FOLDERS:
        raise ValueError(f"unknown data folder {name!r}; one of {', '.join(DATA_FOLDERS)}")
    packaged = _PACKAGE / "_data" / name
    if packaged.is_dir():
        return packaged
    return _PACKAGE.parent / name
