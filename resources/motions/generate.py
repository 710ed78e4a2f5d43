"""Write the sample motions for vision4g (stand, walk, kick, squat-and-stand, crawl).

Postures are built from a few gait parameters (sway, step, leg lift) with the feet kept parallel
to the floor: along each leg the pitch angles (hip + knees + ankle) and the roll angles
(hip + ankle) sum to zero.  Run ``python resources/motions/generate.py``; a test checks that the
committed files match.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent.parent))
sys.path.insert(0, str(HERE.parent))

from generated_files import write_or_check  # noqa: E402

from robot.formats.motion_io import format_json  # noqa: E402
from robot.model import load_robot  # noqa: E402
from robot.motion import Keyframe, KeyframeMotion  # noqa: E402

ROBOT = load_robot("vision4g")


def posture(sway=0.0, legs=(0.0, 0.0), lift_r=0.0, lift_l=0.0, crouch=12.0, arms=None, **extra):
    """A standing posture in degrees -> radians.

    sway > 0 moves the torso over the left foot; legs = (right, left) foot-forward angles of each
    leg (both negative = the torso leans forward over the feet); lift_* bends that leg's knees to
    raise the foot; crouch is the knee bend of both legs; extra sets joints directly.
    """
    deg = {}
    for side, angle, lift in (("R", legs[0], lift_r), ("L", legs[1], lift_l)):
        hip = -crouch - angle - lift
        knee = crouch + lift
        deg[f"{side}hipPitch"] = hip
        deg[f"{side}kneePitch1"] = knee
        deg[f"{side}kneePitch2"] = knee
        deg[f"{side}anklePitch"] = -(hip + 2 * knee)
        deg[f"{side}hipRoll"] = -sway
        deg[f"{side}ankleRoll"] = sway
    deg.update({"RshoulderRoll": -8, "LshoulderRoll": 8, "RelbowRoll": 10, "LelbowRoll": -10})
    if arms:
        deg.update(arms)
    deg.update(extra)
    out = ROBOT.default_posture.copy()
    for name, value in deg.items():
        out[ROBOT.joint_index[name]] = math.radians(value)
    clamped = ROBOT.clamp(out)
    if not np.allclose(clamped, out):
        bad = [ROBOT.joint_names[k] for k in np.flatnonzero(~np.isclose(clamped, out))]
        raise ValueError(f"posture outside the joint limits: {bad}")
    return out


def motion(name, keys, loop=False, duration=0.0, interpolation="smooth"):
    keyframes = [Keyframe(t, p, None, interpolation, label) for t, label, p in keys]
    return KeyframeMotion(ROBOT.joint_names, keyframes, ROBOT.default_posture.copy(), loop, duration,
                          robot="vision4g", name=name)


def stand():
    return motion("stand", [(0.0, "stand", posture()), (1.0, "stand", posture())])


def walk():
    """A 1.0 s cycle, tuned in simulation (about 2 cm/s on the flat floor): shift the torso forward
    and sideways over the front foot, lift the rear foot and swing it past, set it down in front."""
    s, a, lift, arm = 7.0, 3.0, 10.0, 10.0
    back = {"RshoulderPitch": arm, "LshoulderPitch": -arm}  # arms swing against the legs
    fore = {"RshoulderPitch": -arm, "LshoulderPitch": arm}
    keys = [
        (0.0, "double support R front", posture(0, (a, -a), arms=back)),
        (0.125, "weight on R", posture(-s, (0, -2 * a), arms=back)),
        (0.25, "L passing", posture(-s, (-a / 2, -a / 2), lift_l=lift)),
        (0.375, "L forward", posture(-s / 2, (-a, a), lift_l=0.3 * lift, arms=fore)),
        (0.5, "double support L front", posture(0, (-a, a), arms=fore)),
        (0.625, "weight on L", posture(s, (-2 * a, 0), arms=fore)),
        (0.75, "R passing", posture(s, (-a / 2, -a / 2), lift_r=lift)),
        (0.875, "R forward", posture(s / 2, (a, -a), lift_r=0.3 * lift, arms=back)),
    ]
    return motion("walk", keys, loop=True, duration=1.0)


def kick():
    """Weight onto the left foot, chamber, kick, recover.  Tuned in simulation: 15 degrees of sway
    puts the CoM over the left foot with the right leg lifted, and the stance leg leans the torso
    back a little while the leg swings forward (a faster or higher kick topples the robot)."""
    s, back, t, out = 15.0, 4.0, 2.0, 4.0  # out: the kicking leg swings clear of the stance foot
    keys = [
        (0.0, "stand", posture()),
        (0.6 * t, "weight left", posture(s)),
        (1.0 * t, "chamber", posture(s, legs=(0, back), lift_r=30, arms={"RshoulderPitch": -15, "LshoulderPitch": 15},
                                     RhipRoll=-s - out)),
        # The kicking leg is in the air: thigh up, knee extended, toes forward (no flat-foot rule).
        (1.3 * t, "kick", posture(s, legs=(0, back), arms={"RshoulderPitch": 15, "LshoulderPitch": -15},
                                  RhipPitch=-30, RkneePitch1=8, RkneePitch2=8, RanklePitch=10, RhipRoll=-s - out)),
        (1.7 * t, "recoil", posture(s, legs=(0, back), lift_r=24, RhipRoll=-s - out)),
        (2.2 * t, "weight left", posture(s)),
        (2.8 * t, "stand", posture()),
    ]
    return motion("kick", keys, interpolation="minjerk")


def squat_and_stand():
    """Jump-like: a deep squat with the arms back, a fast extension with the arms up, recover."""
    t = 1.0
    down = {"RshoulderPitch": -30, "LshoulderPitch": -30}
    keys = [
        (0.0, "stand", posture()),
        (0.8 * t, "squat", posture(crouch=40, arms=down)),
        (1.1 * t, "squat hold", posture(crouch=40, arms=down)),
        (1.4 * t, "extend", posture(crouch=6, arms={"RshoulderPitch": -90, "LshoulderPitch": -90})),
        (2.0 * t, "land", posture(crouch=20, arms={"RshoulderPitch": -30, "LshoulderPitch": -30})),
        (2.8 * t, "stand", posture()),
    ]
    return motion("squat_and_stand", keys, interpolation="minjerk")


def _crawl_posture(reach_r, reach_l, push_r, push_l):
    """Lying prone (the torso is put on the floor by the simulator): arms reach and pull."""
    deg = {
        "neck": -20,  # head up, clear of the torso
        "RshoulderPitch": -90 - reach_r, "LshoulderPitch": -90 - reach_l,
        "RshoulderRoll": -15, "LshoulderRoll": 15,
        "RelbowRoll": 20 + reach_r * 0.5, "LelbowRoll": -20 - reach_l * 0.5,
        "RhipPitch": 10 - push_r, "LhipPitch": 10 - push_l,
        "RkneePitch1": 20 + push_r, "RkneePitch2": 20 + push_r,
        "LkneePitch1": 20 + push_l, "LkneePitch2": 20 + push_l,
        "RanklePitch": 30, "LanklePitch": 30,
    }
    out = ROBOT.default_posture.copy() * 0
    for name, value in deg.items():
        out[ROBOT.joint_index[name]] = math.radians(value)
    return ROBOT.clamp(out)


def crawl():
    """A prone crawl cycle (thesis ch. 5-6): alternate arm reach and pull with leg pushes."""
    keys = [
        (0.0, "right reach", _crawl_posture(35, -10, 0, 25)),
        (0.4, "right pull", _crawl_posture(0, 10, 15, 10)),
        (0.8, "left reach", _crawl_posture(-10, 35, 25, 0)),
        (1.2, "left pull", _crawl_posture(10, 0, 10, 15)),
    ]
    m = motion("crawl", keys, loop=True, duration=1.6)
    m.rest_posture = keys[0][2].copy()
    m.start = "prone"
    return m


MOTIONS = {"stand": stand, "walk": walk, "kick": kick, "squat_and_stand": squat_and_stand, "crawl": crawl}


def outputs():
    return {HERE / f"{name}.json": format_json(build()) for name, build in MOTIONS.items()}


def main(argv):
    return write_or_check(outputs(), "--check" in argv)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
