"""How honest and how fast the pybullet workcell is (the simulation-backend issue).

Drives the workcell through the ``Robot`` interface on the committed Cranfield
controllers' frames and measures with pybullet's own data (``highlap_mde.sim.truth``):
the lateral error where a 0.3 mm peg-hole fit stops going in, the deepest contact,
the wrist sensor against the summed contact forces, a held 0.8 kg plate in free
motion, the guarded stop, a 10 N HybridMove sliding at 1 cm/s, grasp slip of every
part, the assembled product at rest, and the real-time factors. Prints the figures;
``--json`` prints one JSON document instead; both write it to ``--out``.

    python bench/sim_truth.py [--json] [--out bench/sim_truth.json]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from highlap_mde._resources import data_dir
from highlap_mde.model.resource import load
from highlap_mde.sim import Workcell, load_config, truth
from highlap_mde.simreport import load_program

ROOT = Path(__file__).resolve().parents[1]


def measure(log: Any) -> dict[str, Any]:
    assembly = load(data_dir("examples") / "cranfield" / "cranfield.assembly.xmi")
    tasks = load_program(ROOT / "generated" / "cranfield").tasks
    by_part = {t.active[0]: t for t in truth.supply_tasks(tasks)}
    config = load_config()
    deepest: list[float] = []
    rtf: list[tuple[float, float, float]] = []  # (sim s, wall s, stepSimulation s) of every run with the arm

    def done(cell: Workcell) -> None:
        s = cell.statistics()
        deepest.append(s["deepest_contact"])
        rtf.append((s["sim_time"], s["wall_time"], s["physics_time"]))
        cell.close()

    out: dict[str, Any] = {"clearance_mm": 0.3}
    log("clearance sweep (Spacer1 over Sideplate1.Hole1 clamped, 5 N, orientation held)")
    cell = Workcell(assembly, tasks, start_after=1, clamped=("Sideplate1",))
    truth.pick(cell, by_part["Spacer1"])
    # 0.01 mm steps through the band between the clearance and clearance + 0.05 mm and beyond it
    errors = [0.0, 0.1, 0.2, 0.25, 0.28, 0.29, *[round(0.30 + 0.01 * k, 2) for k in range(11)], 0.45]
    sweep = [truth.clearance_trial(cell, by_part["Spacer1"], e * 1e-3, "Sideplate1") for e in errors]
    done(cell)
    # the tip's actual lateral error decides: the threshold lies between the largest error that
    # went in and the smallest that stuck on the rim
    last_in = max((r["actual_error_mm"] for r in sweep if r["inserted"]), default=None)
    first_out = min((r["actual_error_mm"] for r in sweep if not r["inserted"]), default=None)
    out["clearance_sweep"] = [{k: r[k] for k in ("error_mm", "actual_error_mm", "inserted", "depth_mm")}
                              for r in sweep]
    out["clearance_threshold_mm"] = first_out
    out["clearance_last_in_mm"] = last_in

    log("sensor truth and hybrid force (Pendulum pressed on the table at 10 N, then sliding at 1 cm/s)")
    cell = Workcell(assembly, tasks)
    press = truth.press_and_slide(cell, by_part["Pendulum"])
    done(cell)
    out.update({k: press[k] for k in ("ft_error_n", "contact_force_n", "hybrid_force_error_pct",
                                      "hybrid_force_min_n", "hybrid_force_max_n", "hybrid_within_1n_pct",
                                      "hybrid_force_mean_n", "hybrid_samples", "hybrid_window_s",
                                      "slide_speed_mm_s")})

    log("free motion of the held Sideplate1 (0.8 kg)")
    cell = Workcell(assembly, tasks)
    out["ft_free_motion_n"] = truth.free_motion_force(cell, by_part["Sideplate1"])
    done(cell)

    log("guarded move onto the table")
    cell = Workcell(assembly, tasks)
    guard = truth.guarded_stop(cell, by_part["Spacer1"])
    done(cell)
    out["guarded_stop_steps"] = guard["guarded_stop_steps"]
    out["guarded_peak_force_n"] = guard["peak_force_n"]

    log("grasp: every part picked, lifted 10 cm, held 2 s")
    slips = {}
    for name, task in by_part.items():
        cell = Workcell(assembly, tasks)
        r = truth.grasp_slip(cell, task)
        slips[name] = round(r["slip_mm"], 4) if r["held"] else None
        done(cell)
    out["grasp_slip_per_part_mm"] = slips
    held = [v for v in slips.values() if v is not None]
    out["grasp_slip_mm"] = max(held) if len(held) == len(slips) else None
    cell = Workcell(assembly, tasks)
    cell.begin_task(by_part["Spacer1"])
    out["closing_on_nothing"] = truth.close_on_nothing(cell)
    done(cell)

    log("the assembled product at rest for 5 s with the arm moving")
    built = time.perf_counter()
    cell = Workcell(assembly, tasks, start_after=len(tasks))
    out["rest_build_s"] = time.perf_counter() - built
    rest = truth.rest_drift(cell, 5.0)
    done(cell)
    out["rest_drift_mm"] = rest["rest_drift_mm"]
    out["rest_assembled_error_mm"] = rest["assembled_error_mm"]
    out["rest_real_time_factor"] = rest["real_time_factor"]
    out["rest_physics_real_time_factor"] = rtf[-1][0] / rtf[-1][2] if rtf[-1][2] > 0 else None
    out["rest_contacts"] = rest["contacts"]
    out["pieces_per_part"] = rest["pieces"]
    out["pieces_total"] = sum(rest["pieces"].values())
    out["worst_penetration_mm"] = -min(deepest) * 1000.0
    sim, wall, physics = (sum(r[i] for r in rtf) for i in range(3))
    out["real_time_factor"] = sim / wall
    # the same runs' stepSimulation calls alone, and the share of the step the controller and sensing
    # add: on a machine shared with other jobs the factors move with the load, the share much less
    out["physics_real_time_factor"] = sim / physics if physics > 0 else None
    out["control_overhead_pct"] = (wall - physics) / physics * 100.0 if physics > 0 else None
    out["exact_decomposition_real_time_factor"] = 0.035  # DESIGN 7, measured before this backend
    out["settings"] = {k: config["physics"][k] for k in ("time_step", "control_substeps", "solver_iterations",
                                                          "collision_margin", "hole_tiles", "start_gap")}
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", action="store_true", help="print one JSON document")
    ap.add_argument("--out", default=str(ROOT / "bench" / "sim_truth.json"), help="where to write the JSON")
    args = ap.parse_args(argv)
    log = (lambda m: print(m, file=sys.stderr)) if args.json else print
    started = time.perf_counter()
    doc = measure(log)
    doc["bench_seconds"] = time.perf_counter() - started
    text = json.dumps(doc, indent=1, sort_keys=True)
    Path(args.out).write_text(text + "\n", encoding="utf-8")
    if args.json:
        print(text)
    else:
        for k, v in doc.items():
            print(f"{k}: {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
