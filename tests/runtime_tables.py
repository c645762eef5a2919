"""A Table II Peg-In-Hole task written directly against the runtime (shared by runtime tests).

World: the hole entry at (0.5, 0, 0.1), depart direction +z, the TCP pointing
down (rotation of pi about x), the peg tip 0.05 m along the TCP's z axis, the
assembled depth 0.02 m.
"""

from __future__ import annotations

from highlap_mde.runtime import (
    TIP,
    ComplianceFrame,
    Ef,
    Ep,
    Frame,
    HybridMove,
    Ig,
    Ip,
    Move,
    OperateTool,
    Primitive,
    Sa,
    Sf,
    St,
    TaskSpec,
    all_of,
    any_of,
    frame,
    param,
)

DOWN = (0.0, 1.0, 0.0, 0.0)  # qw, qx, qy, qz: the TCP's z axis points down
TIP_OFFSET = Frame(0.0, 0.0, 0.05)


def tcp(x: float, y: float, z: float) -> Frame:
    return Frame(x, y, z, *DOWN)


FRAMES = {
    "init": tcp(0.4, 0.0, 0.30),
    "approach_grasp": tcp(0.3, 0.2, 0.10),
    "grasp": tcp(0.3, 0.2, 0.05),
    "depart_grasp": tcp(0.3, 0.2, 0.12),
    "approach_hole_tilt": tcp(0.5, 0.0, 0.20),
    "hole": tcp(0.5, 0.0, 0.15),
    "assembly": tcp(0.5, 0.0, 0.13),
    "depart_hole_tilt": tcp(0.5, 0.0, 0.17),
    "depart_assembly": tcp(0.5, 0.0, 0.20),
}
PARAMETERS = {"epsilon": 2.0, "force_limit": 100.0, "timeout": 10.0, "pose_tolerance": 1e-3,
              "angle_tolerance": 1e-2, "search_step": 1e-3, "searcharea_xy": 5e-3, "hole_topz": 0.0,
              "speed": 0.1}
HELD = (Ep("peg") == "interrupt", Ig("gripper") == "on")


def peg_in_hole(**overrides: object) -> TaskSpec:
    prims = (
        Primitive("Transfer init to approach grasp", Move("approach_grasp", FRAMES["approach_grasp"]),
                  ("Ip", "Ig", "St", "Sa", "Sf"),
                  start=all_of(Ip("gripper") == frame("init"), Ig("gripper") == "off", St("move") == "TimeOk",
                               Sa("emergency") == "Off", Sf("destroy") == "Off"),
                  goal=any_of(Ip("gripper") == frame("approach_grasp"), St("move") == "TimeOut",
                              Sa("emergency") == "On", Sf("destroy") == "On")),
        Primitive("Transfer approach grasp to grasp", Move("grasp", FRAMES["grasp"], 0.02), ("Ip", "Ep", "Ig"),
                  start=all_of(Ip("gripper") == frame("approach_grasp"), Ig("gripper") == "off"),
                  goal=Ep("peg") == "interrupt"),
        Primitive("Close gripper", OperateTool(True), ("Ep", "Ig"),
                  start=all_of(Ep("peg") == "interrupt", Ig("gripper") == "off"), goal=Ig("gripper") == "on",
                  cf=ComplianceFrame("", None, ("tz", "rx", "ry"))),
        Primitive("Transfer grasp to depart grasp", Move("depart_grasp", FRAMES["depart_grasp"]), ("Ep", "Ig", "Ip"),
                  start=all_of(*HELD), goal=any_of(Ep("peg") == "no_peg", Ip("gripper") == frame("depart_grasp"))),
        Primitive("Transfer depart grasp to approach hole", Move("approach_hole_tilt", FRAMES["approach_hole_tilt"]),
                  ("Ip", "Ep", "Ig"),
                  start=all_of(Ip("gripper") == frame("depart_grasp"), *HELD),
                  goal=any_of(Ip("gripper") == frame("approach_hole_tilt"), Ep("peg") == "no_peg")),
        Primitive("Transfer approach hole to hole", Move("assembly", FRAMES["assembly"], 0.01), ("Ip", "Ep", "Ig", "Ef"),
                  start=all_of(Ip("gripper") == frame("approach_hole_tilt"), *HELD),
                  goal=any_of(Ep("peg") == "no_peg", Ef("gripper") >= param("epsilon")),
                  cf=ComplianceFrame("hole", FRAMES["hole"], ("tz", "rx", "ry")),
                  successors=("Inserting peg", "Transfer hole to depart hole")),
        Primitive("Transfer hole to depart hole", Move("depart_hole_tilt", FRAMES["depart_hole_tilt"]),
                  ("Ep", "Ig", "Ef", "Ip"),
                  start=all_of(*HELD, Ef("gripper") >= param("epsilon"), Ip("peg_tip.z") >= param("hole_topz")),
                  goal=any_of(Ep("peg") == "no_peg", Ip("TCP.z") >= frame("depart_hole_tilt"))),
        Primitive("Transfer depart hole to next hole position", Move("hole_next"), ("Ep", "Ig", "Ip"),
                  start=all_of(*HELD, Ip("TCP.z") >= frame("depart_hole_tilt")),
                  goal=any_of(Ep("peg") == "no_peg", Ip("TCP.xy") >= param("searcharea_xy"),
                              Ip("gripper") == frame("hole_next")),
                  successors=("Transfer approach hole to hole",)),
        Primitive("Inserting peg", HybridMove("assembly", FRAMES["assembly"], 0.01), ("Ep", "Ig", "Ef", "Ip"),
                  start=all_of(*HELD, Ef("TCP") >= param("epsilon"), Ip("peg_tip.z") < param("hole_topz")),
                  goal=any_of(Ep("peg") == "no_peg", Ip("peg_tip") == "in_hole"),
                  coc=TIP, coc_frame=TIP_OFFSET,
                  cf=ComplianceFrame("hole", FRAMES["hole"], ("tx", "ty", "rx", "ry"))),
        Primitive("Open gripper", OperateTool(False), ("Ep", "Ig", "Ip"),
                  start=all_of(*HELD, Ip("peg_tip") == "in_hole"), goal=Ig("gripper") == "off"),
        Primitive("Transfer to depart assembly", Move("depart_assembly", FRAMES["depart_assembly"]), ("Ep", "Ig", "Ip"),
                  start=all_of(Ep("peg") == "interrupt", Ig("gripper") == "off", Ip("peg_tip") == "in_hole"),
                  goal=Ip("TCP") == frame("depart_assembly")),
    )
    fields: dict[str, object] = {"name": "RT_2", "type": "PegInHole", "primitives": prims, "frames": dict(FRAMES),
                                 "parameters": dict(PARAMETERS), "depart_direction": (0.0, 0.0, 1.0),
                                 "active": ("Spacer1",), "passive": ("Sideplate1",), "tool": "jaw_gripper_1"}
    fields.update(overrides)
    return TaskSpec(**fields)  # type: ignore[arg-type]
