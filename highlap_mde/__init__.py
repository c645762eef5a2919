"""highlap-mde: from a described assembly to force-controlled robot programs.

The stages (DESIGN section 1) are plain functions from models to models:
``highlap_mde.model`` (load, validate, save), ``highlap_mde.planning``,
``highlap_mde.transform``, ``highlap_mde.codegen``, ``highlap_mde.runtime`` and
``highlap_mde.sim``. Units everywhere: metres, kilograms, seconds, newtons, radians.
:func:`data_dir` finds the data folders shipped with the package (``sim/``,
``examples/``, ...); the generated tests read the workcell through it.
"""

from highlap_mde._resources import data_dir

__version__ = "0.1.0"

__all__ = ["__version__", "data_dir"]
