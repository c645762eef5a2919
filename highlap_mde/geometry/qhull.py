"""scipy's Qhull classes (``ConvexHull``, ``HalfspaceIntersection``) without the rest of scipy.spatial.

The sweep tests (:mod:`highlap_mde.geometry.collision`) need Qhull only, but
``import scipy.spatial`` also imports its k-d trees, distances and rotations, and with
them scipy.sparse, scipy.linalg and scipy.special: about 0.3 s of a command's start for
the 0.05 s that the Qhull extension and the LAPACK table it links to take. So, while
``scipy.spatial`` has not been imported yet, :func:`classes` loads scipy's own compiled
``scipy.spatial._qhull`` (and the ``scipy.linalg.cython_lapack`` it needs) from their
files under their own names, without running the two packages' ``__init__``: the same
code as ``scipy.spatial.ConvexHull``, the same results bit for bit. A later
``import scipy.spatial`` (trimesh does) finds the two modules loaded and uses them.

Where that does not work (another scipy layout, a module missing), or where
scipy.spatial is already imported, the classes come from ``scipy.spatial`` as usual.
"""

from __future__ import annotations

import importlib.machinery
import importlib.util
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

__all__ = ["classes"]

_loaded: tuple[Any, Any] | None = None


def classes() -> tuple[Any, Any]:
    """``(ConvexHull, HalfspaceIntersection)`` of scipy, loaded on first use (see the module notes)."""
    global _loaded
    if _loaded is None:
        qhull = None if "scipy.spatial" in sys.modules else _extension_alone()
        if qhull is None:
            from scipy.spatial import ConvexHull, HalfspaceIntersection

            _loaded = (ConvexHull, HalfspaceIntersection)
        else:
            _loaded = (qhull.ConvexHull, qhull.HalfspaceIntersection)
    return _loaded


def _extension_alone() -> ModuleType | None:
    """``scipy.spatial._qhull`` loaded from its file without its packages' ``__init__``, or None."""
    try:
        import scipy

        root = Path(scipy.__file__).parent
        for name in ("scipy.linalg.cython_lapack", "scipy.spatial._qhull"):
            if name not in sys.modules:
                _load_extension(name, root)
        module = sys.modules["scipy.spatial._qhull"]
        if not (hasattr(module, "ConvexHull") and hasattr(module, "HalfspaceIntersection")):
            return None
        return module
    except Exception:  # any other layout: the ordinary import
        return None


def _load_extension(name: str, root: Path) -> None:
    folder = root.joinpath(*name.split(".")[1:-1])
    stem = name.rsplit(".", 1)[1]
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        path = folder / (stem + suffix)
        if path.is_file():
            break
    else:
        raise ImportError(f"no compiled {name} under {folder}")
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise ImportError(f"cannot load {path}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
