"""Robots written by the tests themselves: a capsule humanoid with torque motors and no sidecar
(laid out like the public MuJoCo humanoid), a mesh-free arm on a table, and a URDF biped."""

from __future__ import annotations

import re
from pathlib import Path

# The humanoid's sides: values written for the right side (at -y); ``m`` is 1 there and -1 on the
# left, which negates y (and mirrors the joint axes).
_HUMANOID_LEG = """
      <body name="thigh_{s}" pos="0 {y(-.1)} -.04">
        <joint name="hip_x_{s}" axis="{m} 0 0" range="-25 5"/>
        <joint name="hip_z_{s}" axis="0 0 {m}" range="-60 35"/>
        <joint name="hip_y_{s}" axis="0 1 0" range="-110 20"/>
        <geom name="thigh_{s}" fromto="0 0 0 0 {y(.01)} -.34" size=".06"/>
        <body name="shin_{s}" pos="0 {y(.01)} -.403">
          <joint name="knee_{s}" pos="0 0 .02" axis="0 -1 0" range="-160 2"/>
          <geom name="shin_{s}" fromto="0 0 0 0 0 -.3" size=".049"/>
          <body name="foot_{s}" pos="0 0 -.39">
            <joint name="ankle_y_{s}" pos="0 0 .08" axis="0 1 0" range="-50 50"/>
            <joint name="ankle_x_{s}" pos="0 0 .04" axis="{m} 0 {.5 * m}" range="-50 50"/>
            <geom name="foot1_{s}" fromto="-.07 {y(-.02)} 0 .14 {y(-.04)} 0" size=".027"/>
            <geom name="foot2_{s}" fromto="-.07 0 0 .14 {y(.02)} 0" size=".027"/>
          </body>
        </body>
      </body>"""

_HUMANOID_ARM = """
      <body name="upper_arm_{s}" pos="0 {y(-.17)} .06">
        <joint name="shoulder1_{s}" axis="2 {m} 1" range="-85 60"/>
        <joint name="shoulder2_{s}" axis="0 {-m} 1" range="-85 60"/>
        <geom name="upper_arm_{s}" fromto="0 0 0 .16 {y(-.16)} -.16" size=".04"/>
        <body name="lower_arm_{s}" pos=".18 {y(-.18)} -.18">
          <joint name="elbow_{s}" axis="0 {-m} 1" range="-90 50"/>
          <geom name="lower_arm_{s}" fromto=".01 {y(.01)} .01 .17 {y(.17)} .17" size=".031"/>
          <body name="hand_{s}" pos=".18 {y(.18)} .18">
            <geom name="hand_{s}" type="sphere" size=".04"/>
          </body>
        </body>
      </body>"""


HUMANOID_JOINTS = [
    "abdomen_z", "abdomen_y", "abdomen_x",
    "hip_x_right", "hip_z_right", "hip_y_right", "knee_right", "ankle_y_right", "ankle_x_right",
    "hip_x_left", "hip_z_left", "hip_y_left", "knee_left", "ankle_y_left", "ankle_x_left",
    "shoulder1_right", "shoulder2_right", "elbow_right", "shoulder1_left", "shoulder2_left", "elbow_left",
]


def _side(template: str, side: str) -> str:
    m = 1 if side == "right" else -1
    text = re.sub(r"\{y\((-?[\d.]+)\)\}", lambda found: f"{m * float(found.group(1)):g}", template)
    for placeholder, value in (("{s}", side), ("{m}", str(m)), ("{-m}", str(-m)), ("{.5 * m}", f"{0.5 * m:g}")):
        text = text.replace(placeholder, value)
    return text


def capsule_humanoid_xml(with_keyframe: bool = False, scale: float = 1.0, density: float = 1000.0,
                         limb_density: float | None = None, armature: float = 0.01, damping: float = 0.5,
                         timestep: float = 0.005) -> str:
    """A 1.5 m humanoid of capsules and spheres, 21 hinges, torque motors, optionally a keyframe.

    Variants: ``scale`` multiplies every length (0.35 gives a 0.5 m robot), ``density`` (kg/m^3)
    is that of every geom, ``limb_density`` that of the arms' and legs' geoms (lighter limbs);
    ``armature`` (kg m^2) and ``damping`` (N m s/rad) are every joint's, 0 for none."""
    motors = "\n".join(
        f'    <motor name="{j}" joint="{j}" gear="{100 if j.startswith(("hip", "knee")) else 40}"/>'
        for j in HUMANOID_JOINTS
    )
    keyframe = ""
    if with_keyframe:
        qpos = ["0"] * (7 + len(HUMANOID_JOINTS))
        qpos[2], qpos[3] = "1.4", "1"
        qpos[7 + HUMANOID_JOINTS.index("knee_left")] = "-0.5"
        qpos[7 + HUMANOID_JOINTS.index("elbow_right")] = "0.4"
        keyframe = f'<keyframe><key name="crouch" qpos="{" ".join(qpos)}"/></keyframe>'
    legs = _side(_HUMANOID_LEG, "right") + _side(_HUMANOID_LEG, "left")
    arms = _side(_HUMANOID_ARM, "right") + _side(_HUMANOID_ARM, "left")
    text = f"""<mujoco model="capsule_humanoid">
  <compiler angle="degree"/>
  <option timestep="{timestep:g}"/>
  <default>
    <motor ctrlrange="-1 1" ctrllimited="true"/>
    <joint damping="{damping:g}" armature="{armature:g}" limited="true"/>
    <geom type="capsule" condim="3" friction="0.7" density="{density:g}"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 0.05"/>
    <body name="torso" pos="0 0 1.4">
      <freejoint name="root"/>
      <geom name="torso" fromto="0 -.07 0 0 .07 0" size=".07"/>
      <geom name="waist_upper" fromto="-.01 -.06 -.12 -.01 .06 -.12" size=".06"/>
      <body name="head" pos="0 0 .19">
        <geom name="head" type="sphere" size=".09"/>
      </body>
      <body name="waist_lower" pos="-.01 0 -.26">
        <geom name="waist_lower" fromto="0 -.06 0 0 .06 0" size=".06"/>
        <joint name="abdomen_z" pos="0 0 .065" axis="0 0 1" range="-45 45"/>
        <joint name="abdomen_y" pos="0 0 .065" axis="0 1 0" range="-75 30"/>
        <body name="pelvis" pos="0 0 -.165">
          <joint name="abdomen_x" pos="0 0 .1" axis="1 0 0" range="-35 35"/>
          <geom name="butt" fromto="-.02 -.07 0 -.02 .07 0" size=".09"/>{legs}
        </body>
      </body>{arms}
    </body>
  </worldbody>
  <actuator>
{motors}
  </actuator>
  {keyframe}
</mujoco>
"""
    if limb_density is not None:
        text = re.sub(r'(<geom name="(?:thigh|shin|foot\d|upper_arm|lower_arm|hand)_\w+")',
                      rf'\1 density="{limb_density:g}"', text)
    return _scaled(text, scale) if scale != 1.0 else text


def _scaled(text: str, scale: float) -> str:
    """``text`` with every length of the bodies, geoms and joints (and the keyframe's base
    height) multiplied by ``scale``."""

    def times(found: re.Match) -> str:
        values = " ".join(f"{scale * float(v):g}" for v in found.group(2).split())
        return f'{found.group(1)}="{values}"'

    body = text[text.index("<body"):text.index("</worldbody>")]
    text = text.replace(body, re.sub(r'\b(pos|fromto|size)="([^"]*)"', times, body))
    return re.sub(r'(<key name="crouch" qpos=")(\S+) (\S+) (\S+)',
                  lambda f: f"{f.group(1)}{f.group(2)} {f.group(3)} {scale * float(f.group(4)):g}", text)


ARM_JOINTS = ["base_yaw", "shoulder", "elbow", "wrist"]


def mesh_free_arm_xml() -> str:
    """A four-joint arm of cylinders, an ellipsoid and a capsule, fixed to the world, no actuators."""
    return """<mujoco model="arm">
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.05"/>
    <body name="base" pos="0 0 0.05">
      <joint name="base_yaw" axis="0 0 1" range="-3 3"/>
      <geom type="cylinder" size="0.06 0.05"/>
      <body name="upper" pos="0 0 0.05">
        <joint name="shoulder" axis="0 1 0" range="-1.5 1.5"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.3" size="0.03"/>
        <body name="fore" pos="0 0 0.3">
          <joint name="elbow" axis="0 1 0" range="-2 2"/>
          <geom type="cylinder" fromto="0 0 0 0.25 0 0" size="0.025"/>
          <body name="gripper" pos="0.25 0 0">
            <joint name="wrist" axis="1 0 0" range="-3 3"/>
            <geom type="ellipsoid" size="0.05 0.03 0.02" pos="0.05 0 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


URDF_JOINTS = ["l_hip", "l_knee", "r_hip", "r_knee"]


def urdf_biped() -> str:
    """A small URDF biped: a box pelvis and two legs of cylinders, joints named l_/r_."""

    def leg(side: str, y: float) -> str:
        return f"""
  <link name="{side}_thigh">
    <inertial><mass value="0.3"/><inertia ixx="1e-3" iyy="1e-3" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 -0.11"/><geometry><cylinder radius="0.03" length="0.18"/></geometry></collision>
  </link>
  <joint name="{side}_hip" type="revolute">
    <parent link="pelvis"/><child link="{side}_thigh"/><origin xyz="0 {y} -0.05"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="5" velocity="5"/>
  </joint>
  <link name="{side}_shin">
    <inertial><mass value="0.2"/><inertia ixx="1e-3" iyy="1e-3" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 -0.1"/><geometry><cylinder radius="0.025" length="0.18"/></geometry></collision>
  </link>
  <joint name="{side}_knee" type="revolute">
    <parent link="{side}_thigh"/><child link="{side}_shin"/><origin xyz="0 0 -0.2"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="2.0" effort="5" velocity="5"/>
  </joint>"""

    return f"""<?xml version="1.0"?>
<robot name="biped">
  <link name="pelvis">
    <inertial><mass value="1.0"/><inertia ixx="1e-2" iyy="1e-2" izz="1e-2" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><box size="0.1 0.2 0.1"/></geometry></collision>
  </link>{leg("l", 0.07)}{leg("r", -0.07)}
</robot>
"""


def write(folder: Path, name: str, text: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path
