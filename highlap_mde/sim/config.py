"""The workcell description (``sim/workcell.json``) as the simulator reads it.

Plain data: robot choice and mounting, gripper options, camera, physics settings
and controller gains (units in the file's ``description`` keys; metres, seconds,
newtons, radians unless a key says otherwise).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from highlap_mde._resources import data_dir
from highlap_mde.errors import SimulationError

__all__ = ["load_config", "default_config_path", "SimulationConfigError"]


class SimulationConfigError(SimulationError):
    """The workcell description is missing a key or holds a bad value."""


REQUIRED = {
    "robot": ("urdf", "base", "rest_pose"),
    "table": ("top", "x", "y"),
    "gripper": ("open_margin", "close_speed", "grasp", "light_barrier_height"),
    "camera": ("eye", "target", "up", "fov", "width", "height", "noise_position", "noise_angle"),
    "physics": ("time_step", "control_substeps", "solver_iterations", "erp", "collision_margin",
                "contact_breaking_threshold", "hole_tiles", "start_gap", "sleeping", "settle_time", "ft_cutoff_hz"),
    "control": ("force_gain", "torque_gain", "max_force_speed", "angular_speed", "reach_tolerance"),
}


def default_config_path() -> Path:
    return data_dir("sim") / "workcell.json"


def load_config(config: Mapping[str, Any] | str | Path | None = None) -> dict[str, Any]:
    """The workcell description: a mapping as given, or read from a JSON file
    (default: the shipped ``sim/workcell.json``), checked for every key the
    simulator reads."""
    source = "<mapping>"
    if config is None or isinstance(config, str | Path):
        path = Path(config) if config is not None else default_config_path()
        source = str(path)
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except OSError as exc:
            raise SimulationConfigError(f"cannot read the workcell description: {exc.strerror}", file=source) from None
        except json.JSONDecodeError as exc:
            raise SimulationConfigError(f"not JSON: {exc.msg}", file=source, line=exc.lineno) from None
    else:
        data = json.loads(json.dumps(dict(config)))
    for block, keys in REQUIRED.items():
        if not isinstance(data.get(block), dict):
            raise SimulationConfigError(f"the workcell description has no '{block}' block", file=source)
        missing = [k for k in keys if k not in data[block]]
        if missing:
            raise SimulationConfigError(f"'{block}' lacks {', '.join(missing)}", file=source)
    if data["gripper"]["grasp"] not in ("constraint", "friction"):
        raise SimulationConfigError("gripper.grasp must be 'constraint' or 'friction'", file=source)
    physics = data["physics"]
    if not 0.0 < physics["time_step"] <= 0.001:
        raise SimulationConfigError("physics.time_step must be in (0, 0.001] s: coarser steps let tight fits "
                                    "pass through", file=source)
    return dict(data)
