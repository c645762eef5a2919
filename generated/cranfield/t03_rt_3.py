"""Robot task 3 of cranfield: RT_3, PegInHole.

RT = <PegInHole, C = {active: Spacer2; passive: Base, Sideplate1, Spacer1}, LDS = halfline, Tool =
    jaw_gripper_1>
SSR: Spacer2.Shaft1 FITS Sideplate1.Hole2
SSR: Spacer2.Face1 AGAINST Sideplate1.Face14
Frames are TCP poses in the world frame of the workcell: position x, y, z in metres, unit
quaternion qw, qx, qy, qz; a component left out is 0 (qw: 1).
"""
# Generated from cranfield.tasks.xmi by highlap-mde 0.1.0 (target python_controller).
# Do not edit outside user-code regions; regenerate with `highlap generate`.

from highlap_mde.runtime import (
    TIP,
    ComplianceFrame,
    Ef,
    Ep,
    Frame,
    HybridMove,
    Ig,
    Ip,
    LocateObject,
    Move,
    OperateTool,
    Primitive,
    Robot,
    Sa,
    Sf,
    St,
    TaskReport,
    TaskSpec,
    all_of,
    any_of,
    frame,
    param,
    run_task,
)

# region user: imports
# endregion

NAME = "RT_3"
TYPE = "PegInHole"

FRAMES = {
    "approach_grasp": Frame(x=-0.036, y=-0.168, z=0.067, qw=0.0, qx=0.707106781, qy=0.707106781),
    "grasp": Frame(x=-0.036, y=-0.168, z=0.017, qw=0.0, qx=0.707106781, qy=0.707106781),
    "init": Frame(x=-0.036, y=-0.168, z=0.117, qw=0.0, qx=0.707106781, qy=0.707106781),
    "approach_hole": Frame(
        x=0.072951468, z=0.091741829, qw=0.06161682, qx=-0.704417041, qy=-0.704417041, qz=0.06161682
    ),
    "hole": Frame(x=0.07, z=0.042, qw=0.0, qx=0.707106781, qy=0.707106781),
    "assembly": Frame(x=0.07, z=0.034, qw=0.0, qx=0.707106781, qy=0.707106781),
    "assembly_guard": Frame(x=0.07, z=0.029, qw=0.0, qx=0.707106781, qy=0.707106781),
    "depart_assembly": Frame(x=0.07, z=0.084, qw=0.0, qx=0.707106781, qy=0.707106781),
}
# frames the task binds to the pose of an earlier frame
FRAMES["depart_grasp"] = FRAMES["approach_grasp"]
FRAMES["approach_hole_tilt"] = FRAMES["approach_hole"]
FRAMES["depart_hole_tilt"] = FRAMES["approach_hole"]

#: the tip of the held part relative to the TCP (the centre of compliance Tip)
TIP_FRAME = Frame(z=0.017)

PARAMETERS = {
    # N: contact force threshold: a measured force at least this large is a contact; above the wrist sensor's
    # error in free air with a held part (measured on the workcell under feeder noise: up to 2.4 N for a
    # control step, 1.5-1.7 N for a second)
    "epsilon": 3.0,
    "force_limit": 100.0,  # N: destroy threshold: the destroy sensor fires above this contact force
    "timeout": 30.0,  # s: time bound of every primitive (the timer fires TimeOut)
    "pose_tolerance": 0.001,  # m: a pose equals a frame when its position is within this distance
    "angle_tolerance": 0.01,  # rad: ... and its orientation within this angle
    "approach_offset": 0.05,  # m: approach frames lie this far from their target along the depart direction
    "depart_offset": 0.05,  # m: depart frames lie this far from the assembled pose along the depart direction
    "tilt_angle": 0.1745,  # rad: tilt of the part in the tilted approach to a hole (10 degrees)
    "search_step": 0.0003,  # m: spiral search step: the clearance
    "searcharea_xy": 0.003,  # m: search area: search_clearances times the clearance
    "search_clearances": 10.0,  # the search area in clearances (a count) (see searcharea_xy)
    "hole_topz": 0.0,  # m: height of the hole entry in the hole frame (0 by definition; Table II names it)
    # m: tip height in the hole frame below which the tip has entered the hole at the first contact: a tip on
    # the rim beside the hole reads up to about 0.3 mm below the entry (the jaws hold the part within about
    # 0.5 mm of where the tip frame expects it; measured on Cranfield under feeder noise: 0.04-0.29 mm), and
    # from there the compliant insertion jams, while a tip in the hole meets its first contact deeper (the
    # motor's gear: 0.84 mm); a contact above this height is a miss and the search goes on
    "entered_z": -0.0006,
    "speed": 0.1,  # m/s: Cartesian speed of the TCP
    "insertion_force": 10.0,  # N: pushing force of a HybridMove that frees tz (against the depart direction)
    # N: force with which an Alignment presses the part on each face it has closed and toward the face it
    # closes
    "align_force": 10.0,
    # N: force along a face's normal that counts as contact while the part slides under align_force (above the
    # sliding friction, below align_force)
    "align_contact": 6.0,
    "screw_torque": 0.5,  # N m: tightening torque: the screwing goal
    "grasp_depth": 0.01,  # m: how far the jaws reach below the top of the part (at most half its height)
    "guard_overtravel": 0.005,  # m: guarded moves target a frame this far beyond the expected contact
    # s: how long Align pegs presses before the n-times search departs to the next hole position when the pegs
    # have not all entered (rotating back from the tilt takes about 0.2 s, and pegs over their holes drop in
    # within 0.1 s of it; pressed for longer, the plate's lateral compliance dragged pegs resting under it off
    # their holes and tilted them: Cranfield seed 9 under feeder noise)
    "align_time": 1.0,
    "clearance": 0.0003,  # m: hole radius minus shaft radius (the tightest fit of the task)
    "all_engaged_z": 0.0,  # m: tip height at which every peg of the task has entered its hole
}

PRIMITIVES = (
    # 1. Locate part
    #    Added to Table II for parts that are not fed exactly: the external position sensor (a camera)
    #    measures the part before the grasp, so approach_grasp, grasp and depart_grasp follow it where it lies
    #    (the goal: the located part is at the grasp frame so moved); the insertion search absorbs what the
    #    measurement misses. A part the camera does not see ends the task (failure).
    Primitive(
        "Locate part",
        LocateObject("Spacer2"),
        sensors=("Ip", "Ig", "Ep", "St"),
        start=all_of(
            Ip("gripper") == frame("init"),
            Ig("gripper") == "off",
        ),
        goal=any_of(
            Ep("object") == frame("grasp"),
            St("move") == "TimeOut",
        ),
    ),
    # 2. Transfer init to approach grasp
    #    Table II row 1: free motion from the home pose init to above the part; the timer, emergency and
    #    destroy sensors bound it explicitly.
    Primitive(
        "Transfer init to approach grasp",
        Move("approach_grasp", FRAMES["approach_grasp"]),
        sensors=("Ip", "Ig", "St", "Sa", "Sf"),
        start=all_of(
            Ip("gripper") == frame("init"),
            Ig("gripper") == "off",
            St("move") == "TimeOk",
            Sa("emergency") == "Off",
            Sf("destroy") == "Off",
        ),
        goal=any_of(
            Ip("gripper") == frame("approach_grasp"),
            St("move") == "TimeOut",
            Sa("emergency") == "On",
            Sf("destroy") == "On",
        ),
    ),
    # 3. Transfer approach grasp to grasp
    #    Table II row 2 (Move(Grasp_monitor)): down to the grasp pose, monitored by the light barrier between
    #    the jaws.
    Primitive(
        "Transfer approach grasp to grasp",
        Move("grasp", FRAMES["grasp"]),
        sensors=("Ip", "Ep", "Ig"),
        start=all_of(
            Ip("gripper") == frame("approach_grasp"),
            Ig("gripper") == "off",
        ),
        goal=Ep("peg") == "interrupt",
    ),
    # 4. Close gripper
    #    Table II row 3: close the jaws, compliant along and about the tool axis (tool frame) so the part
    #    pulls the gripper into line.
    Primitive(
        "Close gripper",
        OperateTool(on=True),
        sensors=("Ep", "Ig"),
        start=all_of(
            Ep("peg") == "interrupt",
            Ig("gripper") == "off",
        ),
        goal=Ig("gripper") == "on",
        cf=ComplianceFrame(free=("tz", "rx", "ry")),
    ),
    # 5. Transfer grasp to depart grasp
    #    Table II row 4: lift the part; the goal names approach_grasp as printed, so depart_grasp is bound to
    #    the pose of approach_grasp. Losing the part is a failure.
    Primitive(
        "Transfer grasp to depart grasp",
        Move("depart_grasp", FRAMES["depart_grasp"]),
        sensors=("Ep", "Ig", "Ip"),
        start=all_of(
            Ep("peg") == "interrupt",
            Ig("gripper") == "on",
        ),
        goal=any_of(
            Ep("peg") == "no_peg",
            Ip("gripper") == frame("approach_grasp"),
        ),
    ),
    # 6. Transfer depart grasp to approach hole
    #    Table II row 5 (Move(Approach_assembly)): to the tilted approach above the hole; approach_hole is
    #    bound to the pose of approach_hole_tilt, which the next row starts from.
    Primitive(
        "Transfer depart grasp to approach hole",
        Move("approach_hole", FRAMES["approach_hole"]),
        sensors=("Ip", "Ep", "Ig"),
        start=all_of(
            Ip("gripper") == frame("depart_grasp"),
            Ep("peg") == "interrupt",
            Ig("gripper") == "on",
        ),
        goal=any_of(
            Ip("gripper") == frame("approach_hole"),
            Ep("peg") == "no_peg",
        ),
    ),
    # 7. Transfer approach hole to hole (approaching)
    #    Table II row 6 (Move(hole_monitor)): the tilted part moves down toward the hole, monitored by the
    #    force sensor; the target lies guard_overtravel beyond the seat (assembly_guard) so that the contact,
    #    not the arrival, ends it, also when the part enters without touching the rim. Table II prints the
    #    free axes as 'tz, ry, ry', read as tz, rx, ry (as in Close gripper). Then: inserting when the tip is
    #    below the entry, else departing.
    Primitive(
        "Transfer approach hole to hole (approaching)",
        Move("assembly_guard", FRAMES["assembly_guard"], speed=0.02),
        sensors=("Ip", "Ep", "Ig", "Ef"),
        start=all_of(
            Ip("gripper") == frame("approach_hole_tilt"),
            Ep("peg") == "interrupt",
            Ig("gripper") == "on",
        ),
        goal=any_of(
            Ep("peg") == "no_peg",
            Ef("gripper") >= param("epsilon"),
        ),
        cf=ComplianceFrame(free=("tz", "rx", "ry")),
        successors=("Inserting peg", "Transfer hole to depart hole (departing)"),
    ),
    # 8. Transfer hole to depart hole (departing)
    #    Table II row 7: the tip met the surface beside the hole; rise back to the tilted approach height
    #    (depart_tilt).
    Primitive(
        "Transfer hole to depart hole (departing)",
        Move("depart_hole_tilt", FRAMES["depart_hole_tilt"]),
        sensors=("Ep", "Ig", "Ef", "Ip"),
        start=all_of(
            Ep("peg") == "interrupt",
            Ig("gripper") == "on",
            Ef("gripper") >= param("epsilon"),
            Ip("TCP.z") >= param("hole_topz"),
        ),
        goal=any_of(
            Ep("peg") == "no_peg",
            Ip("TCP.z") >= frame("depart_hole_tilt"),
        ),
    ),
    # 9. Transfer depart hole to approach hole-next (next_holeposition)
    #    Table II row 8: the next position of the square spiral search (computed by the runtime, step
    #    search_step) within searcharea_xy; then approaching again.
    Primitive(
        "Transfer depart hole to approach hole-next (next_holeposition)",
        Move("hole_next"),
        sensors=("Ep", "Ig", "Ip"),
        start=all_of(
            Ep("peg") == "interrupt",
            Ig("gripper") == "on",
            Ip("TCP.z") >= frame("approach_hole_tilt"),
        ),
        goal=any_of(
            Ep("peg") == "no_peg",
            Ip("TCP.xy") >= param("searcharea_xy"),
            Ip("gripper") == frame("approach_hole_tilt_next"),
        ),
        successors=("Transfer approach hole to hole (approaching)",),
    ),
    # 10. Inserting peg
    #    Table II row 9: the tip is in the hole; a hybrid motion to the assembled depth, position controlled
    #    along the axis, compliant laterally and in tilt about the tip (the centre of compliance), so the part
    #    straightens into the hole.
    Primitive(
        "Inserting peg",
        HybridMove("assembly", FRAMES["assembly"], speed=0.02),
        sensors=("Ep", "Ig", "Ef", "Ip"),
        start=all_of(
            Ep("peg") == "interrupt",
            Ig("gripper") == "on",
            Ef("TCP") >= param("epsilon"),
            Ip("peg_tip.z") < param("entered_z"),
        ),
        goal=any_of(
            Ep("peg") == "no_peg",
            Ip("peg_tip") == "in_hole",
        ),
        coc=TIP,
        coc_frame=TIP_FRAME,
        cf=ComplianceFrame(name="hole", frame=FRAMES["hole"], free=("tx", "ty", "rx", "ry")),
    ),
    # 11. Open gripper
    #    Table II row 10: release the part at the assembled depth.
    Primitive(
        "Open gripper",
        OperateTool(on=False),
        sensors=("Ep", "Ig", "Ip"),
        start=all_of(
            Ep("peg") == "interrupt",
            Ig("gripper") == "on",
            Ip("peg_tip") == "in_hole",
        ),
        goal=Ig("gripper") == "off",
    ),
    # 12. Transfer to depart assembly
    #    Table II row 11: retreat along the depart direction.
    Primitive(
        "Transfer to depart assembly",
        Move("depart_assembly", FRAMES["depart_assembly"]),
        sensors=("Ep", "Ig", "Ip"),
        start=all_of(
            Ep("peg") == "interrupt",
            Ig("gripper") == "off",
            Ip("peg_tip") == "in_hole",
        ),
        goal=Ip("TCP") == frame("depart_assembly"),
    ),
)

TOOL_KINDS = {
    "jaw_gripper_1": "jaw_gripper",
}

TASK = TaskSpec(
    name=NAME,
    type=TYPE,
    primitives=PRIMITIVES,
    frames=FRAMES,
    parameters=PARAMETERS,
    depart_direction=(0.0, 0.0, 1.0),
    active=("Spacer2",),
    passive=("Base", "Sideplate1", "Spacer1"),
    tool="jaw_gripper_1",
    tool_kinds=TOOL_KINDS,
)


def run(robot: Robot) -> TaskReport:
    """Run this task on ``robot`` from its first primitive, following successors."""
    # region user: before
    # endregion
    report = run_task(robot, TASK)
    # region user: after
    # endregion
    return report
