"""Run a generated program on a robot backend and report what happened (issue: simulation).

* :mod:`~highlap_mde.simreport.program` — import a generated controller package;
* :mod:`~highlap_mde.simreport.recorder` — a Robot wrapper that records every control step;
* :mod:`~highlap_mde.simreport.scene` — what the report needs from a simulated workcell
  besides the Robot: part poses and a camera;
* :mod:`~highlap_mde.simreport.report` — ``report.json`` and ``report.html``;
* :mod:`~highlap_mde.simreport.pictures` — plots, keyframes, video;
* :mod:`~highlap_mde.simreport.simulate` — all of it for one run.

It knows the backend only through the runtime's ``Robot`` protocol and :class:`Scene`,
so it imports neither pybullet nor ``highlap_mde.sim``.
"""

from highlap_mde.simreport.program import Program, find_program_folder, load_program
from highlap_mde.simreport.recorder import Activity, Recorder, Sample, TaskTrace, primitive_spans
from highlap_mde.simreport.scene import PartState, Scene
from highlap_mde.simreport.simulate import SimulationResult, SimulationSettings, simulate

__all__ = [
    "Activity", "PartState", "Program", "Recorder", "Sample", "Scene", "SimulationResult",
    "SimulationSettings", "TaskTrace", "find_program_folder", "load_program", "primitive_spans", "simulate",
]
