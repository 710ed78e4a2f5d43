"""Write robot.xml and robot.toml of the ROBOTIS OP3 preset: 20 DYNAMIXEL XM430-W350 joints, ids
1-20 as ROBOTIS numbers them, every link one cuboid.  UNTESTED ON HARDWARE.

The joint positions and axes are the OP3's published kinematics (ROBOTIS's op3_description);
the cuboids and their masses are rough stand-ins for the real links (total ~3.0 kg, the OP3 is
3.5 kg), and the joint ranges are conservative, symmetric guesses, not the robot's own limits.
The zero posture is the OP3's: arms stretched out sideways, legs straight.  Before a real OP3
moves, run ``main.py setup-servos dynamixel:/dev/ttyUSB0 --robot resources/robots/op3`` to check
ids, zeros and directions (a direction guessed wrong here turns a joint the wrong way).

    python resources/robots/op3/generate.py
"""

from __future__ import annotations

from pathlib import Path

HERE = Path(__file__).resolve().parent
STALL_TORQUE_NM = 4.1  # XM430-W350 at 12 V
NO_LOAD_SPEED_RAD_S = 4.8  # 46 rev/min
KP = 20.0


def box(name, half, pos, mass, rgba="0.2 0.2 0.22 1"):
    h = " ".join(f"{v:g}" for v in half)
    p = " ".join(f"{v:g}" for v in pos)
    return f'<geom name="{name}" type="box" size="{h}" pos="{p}" mass="{mass:g}" rgba="{rgba}"/>'


def body(name, pos, axis, limit_deg, geom, children=(), indent=3):
    pad = "  " * indent
    p = " ".join(f"{v:g}" for v in pos)
    lines = [f'{pad}<body name="{name}_link" pos="{p}">',
             f'{pad}  <joint name="{name}" axis="{axis}" range="{-limit_deg:g} {limit_deg:g}"/>',
             f"{pad}  {geom}"]
    for child in children:
        lines += child(indent + 1)
    lines.append(f"{pad}</body>")
    return lines


def arm(side):
    s = 1 if side == "l" else -1
    accent = "0.85 0.35 0.25 1" if side == "l" else "0.25 0.45 0.85 1"
    pitch_axis = "0 1 0" if side == "l" else "0 -1 0"

    def elbow(indent):
        return body(f"{side}_el", (0, s * 0.0904, -0.0001), "1 0 0", 100,
                    box(f"{side}_forearm", (0.013, 0.065, 0.013), (-0.019, s * 0.07, 0.004), 0.05), indent=indent)

    def roll(indent):
        return body(f"{side}_sho_roll", (0.019, s * 0.0285, -0.01), "-1 0 0", 100,
                    box(f"{side}_upper_arm", (0.015, 0.045, 0.018), (-0.019, s * 0.045, 0), 0.18, accent),
                    [elbow], indent)

    return lambda indent: body(f"{side}_sho_pitch", (-0.001, s * 0.06, 0.111), pitch_axis, 170,
                               box(f"{side}_shoulder", (0.012, 0.012, 0.012), (0, s * 0.008, 0), 0.012),
                               [roll], indent)


def leg(side):
    s = 1 if side == "l" else -1
    accent = "0.85 0.35 0.25 1" if side == "l" else "0.25 0.45 0.85 1"
    pitch = "0 1 0" if side == "l" else "0 -1 0"
    ankle = "0 -1 0" if side == "l" else "0 1 0"

    def foot(indent):
        return body(f"{side}_ank_roll", (-0.0241, -s * 0.019, 0), "1 0 0", 45,
                    box(f"{side}_foot", (0.06, 0.035, 0.004), (0.024, s * 0.0125, -0.0265), 0.07, accent),
                    indent=indent)

    def ank_pitch(indent):
        return body(f"{side}_ank_pitch", (0, 0, -0.11), ankle, 80,
                    box(f"{side}_ankle", (0.02, 0.018, 0.015), (-0.02, -s * 0.019, 0.012), 0.18), [foot], indent)

    def knee(indent):
        return body(f"{side}_knee", (0, 0, -0.11015), pitch, 150,
                    box(f"{side}_shin", (0.016, 0.018, 0.045), (0, -s * 0.0215, -0.055), 0.05, accent),
                    [ank_pitch], indent)

    def hip_pitch(indent):
        return body(f"{side}_hip_pitch", (0.0241, s * 0.019, 0), pitch, 100,
                    box(f"{side}_thigh", (0.018, 0.02, 0.045), (0, -s * 0.019, -0.06), 0.12, accent), [knee], indent)

    def hip_roll(indent):
        return body(f"{side}_hip_roll", (-0.024, 0, -0.0285), "-1 0 0", 45,
                    box(f"{side}_hip", (0.02, 0.018, 0.012), (0.004, 0, -0.012), 0.18), [hip_pitch], indent)

    return lambda indent: body(f"{side}_hip_yaw", (0, s * 0.035, 0), "0 0 -1", 45,
                               box(f"{side}_pelvis", (0.012, 0.012, 0.006), (-0.002, 0, -0.008), 0.012),
                               [hip_roll], indent)


def head(indent):
    tilt = lambda i: body("head_tilt", (0.01, 0.019, 0.0285), "0 -1 0", 60,  # noqa: E731
                          box("head", (0.04, 0.045, 0.04), (0.005, -0.019, 0.035), 0.14, "0.9 0.9 0.92 1"), indent=i)
    return body("head_pan", (-0.001, 0, 0.1365), "0 0 1", 90,
                box("neck", (0.012, 0.012, 0.012), (0, 0, 0.01), 0.012), [tilt], indent)


JOINTS = ["head_pan", "head_tilt",
          "r_sho_pitch", "r_sho_roll", "r_el", "l_sho_pitch", "l_sho_roll", "l_el",
          "r_hip_yaw", "r_hip_roll", "r_hip_pitch", "r_knee", "r_ank_pitch", "r_ank_roll",
          "l_hip_yaw", "l_hip_roll", "l_hip_pitch", "l_knee", "l_ank_pitch", "l_ank_roll"]
# ROBOTIS's ids: right before left, arms before legs, the head last
IDS = {"r_sho_pitch": 1, "l_sho_pitch": 2, "r_sho_roll": 3, "l_sho_roll": 4, "r_el": 5, "l_el": 6,
       "r_hip_yaw": 7, "l_hip_yaw": 8, "r_hip_roll": 9, "l_hip_roll": 10, "r_hip_pitch": 11, "l_hip_pitch": 12,
       "r_knee": 13, "l_knee": 14, "r_ank_pitch": 15, "l_ank_pitch": 16, "r_ank_roll": 17, "l_ank_roll": 18,
       "head_pan": 19, "head_tilt": 20}
CROUCH_DEG = 15
DEFAULT_POSTURE_DEG = {"l_sho_roll": 75, "r_sho_roll": -75, "l_el": -30, "r_el": 30,
                       "l_hip_pitch": -CROUCH_DEG, "l_knee": 2 * CROUCH_DEG, "l_ank_pitch": CROUCH_DEG,
                       "r_hip_pitch": CROUCH_DEG, "r_knee": -2 * CROUCH_DEG, "r_ank_pitch": -CROUCH_DEG}
TITLE = "ROBOTIS OP3 (20 DYNAMIXEL XM430, cuboid links; UNTESTED ON HARDWARE)"


def robot_xml() -> str:
    damping = round(STALL_TORQUE_NM / NO_LOAD_SPEED_RAD_S, 3)
    lines = [f"<!-- {TITLE}. Generated by generate.py beside this file: edit that, not this. -->",
             '<mujoco model="op3">',
             '  <compiler angle="degree" autolimits="true"/>',
             '  <option timestep="0.002" integrator="implicitfast"/>',
             '  <visual>', '    <quality shadowsize="0"/>', '  </visual>',
             '  <default>',
             f'    <joint damping="{damping}" armature="0.0045" frictionloss="0.03"/>',
             '    <geom friction="0.9 0.02 0.001" condim="3"/>',
             '  </default>',
             '  <worldbody>',
             '    <geom name="floor" type="plane" size="2.5 2.5 0.05" rgba="0.88 0.89 0.91 1"/>',
             '    <body name="torso" pos="0 0 0.272">',  # the soles on the floor in the default posture
             '      <freejoint name="root"/>',
             '      ' + box("body", (0.045, 0.065, 0.055), (-0.01, 0, 0.07), 1.35, "0.82 0.84 0.88 1")]
    for part in (head, arm("r"), arm("l"), leg("r"), leg("l")):
        lines += part(3)
    lines += ['    </body>', '  </worldbody>', '  <contact>']
    for side in "rl":
        lines += [f'    <exclude body1="{side}_hip_yaw_link" body2="{side}_hip_pitch_link"/>',
                  f'    <exclude body1="torso" body2="{side}_hip_roll_link"/>',
                  f'    <exclude body1="{side}_knee_link" body2="{side}_ank_roll_link"/>']
    lines += ['  </contact>', '  <actuator>']
    lines += [f'    <position name="{j}" joint="{j}" kp="{KP:g}" forcerange="-{STALL_TORQUE_NM:g} {STALL_TORQUE_NM:g}" '
              'inheritrange="1"/>' for j in JOINTS]
    lines += ['  </actuator>', '</mujoco>']
    return "\n".join(lines) + "\n"


def robot_toml() -> str:
    pairs = [(f"r_{j}", f"l_{j}") for j in ("sho_pitch", "sho_roll", "el", "hip_yaw", "hip_roll", "hip_pitch",
                                             "knee", "ank_pitch", "ank_roll")]
    out = [f"# {TITLE}. Generated by generate.py beside this file: edit that, not this.",
           "# UNTESTED ON HARDWARE: check ids, zeros and directions with `main.py setup-servos` first.",
           "", "[robot]", 'name = "op3"', f'title = "{TITLE}"', "format_version = 1", "", "[groups]",
           'head = ["head_pan", "head_tilt"]',
           'right_arm = ["r_sho_pitch", "r_sho_roll", "r_el"]', 'left_arm = ["l_sho_pitch", "l_sho_roll", "l_el"]',
           'right_leg = ["r_hip_yaw", "r_hip_roll", "r_hip_pitch", "r_knee", "r_ank_pitch", "r_ank_roll"]',
           'left_leg = ["l_hip_yaw", "l_hip_roll", "l_hip_pitch", "l_knee", "l_ank_pitch", "l_ank_roll"]', "",
           "# The OP3's left and right axes are each other's mirror images, so every pair maps with -1.",
           "[mirror]", "pairs = ["]
    out += [f'  ["{r}", "{left}", -1],' for r, left in pairs]
    out += ["]", 'negate = ["head_pan"]', "", "[default_posture_deg]"]
    out += [f"{j} = {v}" for j, v in DEFAULT_POSTURE_DEG.items()]
    out += ["", "# Every face of every cuboid is a touch sensor (the OP3 has no skin: these are on-screen).",
            "[sensors]", 'kind = "faces"', "", "[hardware]", 'protocol = "dynamixel"', "baud = 1000000",
            "ticks_per_turn = 4096  # XM430-W350", "",
            "# ids as ROBOTIS numbers them; offsets 0 and directions 1 until `main.py setup-servos` says otherwise",
            "[hardware.servos]"]
    out += [f"{j} = {{ id = {IDS[j]}, offset_rad = 0.0, direction = 1 }}" for j in JOINTS]
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    (HERE / "robot.xml").write_text(robot_xml())
    (HERE / "robot.toml").write_text(robot_toml())
