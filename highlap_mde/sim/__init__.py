"""The pybullet simulation backend: a workcell that implements the runtime's ``Robot``.

``Workcell(assembly, tasks, config, start_after=k, seed=s)`` builds the scene from
the assembly model, the task specifications and ``sim/workcell.json``; see
``docs/simulation.md`` for the physics, the controller and what was measured.
Units: metres, radians, newtons, seconds; poses in the world frame of the workcell.
"""

from highlap_mde.sim import truth
from highlap_mde.sim.config import SimulationConfigError, load_config
from highlap_mde.sim.workcell import PartPose, Workcell, supply_poses

#: Whether the generated programs are shown to assemble their products on this workcell:
#: the controllers of the shipped examples succeed on it (tests/test_sim_run.py), so
#: ``highlap run`` ends with the simulation stage and the generated per-task physics tests
#: run. Setting it false makes both skip (``highlap simulate`` still runs on request).
ASSEMBLES_PROGRAMS = True

__all__ = ["ASSEMBLES_PROGRAMS", "Workcell", "PartPose", "supply_poses", "load_config", "SimulationConfigError", "truth"]
