"""A third-party-style humanoid written by the tests: dark mesh links (binary STL prisms made
here), position actuators named ``<joint>_act`` as MuJoCo Menagerie's ROBOTIS OP3 has them (kp
21.1, force range +-5 N m), no floor, no light, no sky, no sidecar; and a Menagerie-style
``scene.xml`` that includes it and brings its own floor, light and sky.

``python tests/mesh_humanoid.py FOLDER`` writes the files (for a walkthrough by hand)."""

from __future__ import annotations

import math
import struct
import sys
from pathlib import Path

import numpy as np

KP = 21.1
FORCE_NM = 5.0
DARK = "0.12 0.12 0.13 1"

# link -> (radius m, length m) of its prism, hanging down from the body origin along -z
LINKS = {"torso": (0.055, 0.12), "head": (0.04, 0.07), "upper_arm": (0.018, 0.08), "lower_arm": (0.016, 0.08),
         "thigh": (0.022, 0.09), "shin": (0.02, 0.09), "foot": (0.03, 0.02)}


def prism_stl(radius_m: float, length_m: float, sides: int = 8) -> bytes:
    """A binary STL of a closed prism of ``sides`` faces around z, from z = 0 down to -length."""
    angles = np.arange(sides) * 2 * math.pi / sides
    ring = np.stack([radius_m * np.cos(angles), radius_m * np.sin(angles)], axis=1)
    top = [np.array([x, y, 0.0]) for x, y in ring]
    bottom = [np.array([x, y, -length_m]) for x, y in ring]
    triangles = []
    for k in range(sides):
        n = (k + 1) % sides
        triangles += [(top[k], bottom[k], bottom[n]), (top[k], bottom[n], top[n])]
        triangles += [(np.array([0, 0, 0.0]), top[k], top[n]), (np.array([0, 0, -length_m]), bottom[n], bottom[k])]
    out = bytearray(b"touchmotion test prism".ljust(80, b" "))
    out += struct.pack("<I", len(triangles))
    for a, b, c in triangles:
        normal = np.cross(b - a, c - a)
        normal = normal / (np.linalg.norm(normal) or 1.0)
        out += struct.pack("<12fH", *normal, *a, *b, *c, 0)
    return bytes(out)


def _leg(side: str, y: float) -> str:
    s = side[0]
    return f"""
      <body name="{s}_hip" pos="0 {y} -0.12">
        <joint name="{s}_hip_yaw" axis="0 0 1" range="-45 45"/>
        <joint name="{s}_hip_roll" axis="1 0 0" range="-30 30"/>
        <joint name="{s}_hip_pitch" axis="0 1 0" range="-90 45"/>
        <geom mesh="thigh" material="dark"/>
        <body name="{s}_shin" pos="0 0 -0.09">
          <joint name="{s}_knee" axis="0 1 0" range="0 130"/>
          <geom mesh="shin" material="dark"/>
          <body name="{s}_foot" pos="0 0 -0.09">
            <joint name="{s}_ank_pitch" axis="0 1 0" range="-60 60"/>
            <joint name="{s}_ank_roll" axis="1 0 0" range="-30 30"/>
            <geom mesh="foot" material="dark" pos="0.01 0 0"/>
          </body>
        </body>
      </body>"""


def _arm(side: str, y: float) -> str:
    s = side[0]
    return f"""
      <body name="{s}_sho" pos="0 {y} -0.01">
        <joint name="{s}_sho_pitch" axis="0 1 0" range="-180 180"/>
        <joint name="{s}_sho_roll" axis="1 0 0" range="-90 90"/>
        <geom mesh="upper_arm" material="dark"/>
        <body name="{s}_el_link" pos="0 0 -0.08">
          <joint name="{s}_el" axis="0 1 0" range="-130 0"/>
          <geom mesh="lower_arm" material="dark"/>
        </body>
      </body>"""


JOINTS = ["head_pan", "head_tilt",
          *(f"{s}_{j}" for s in "rl" for j in ("sho_pitch", "sho_roll", "el")),
          *(f"{s}_{j}" for s in "rl" for j in ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ank_pitch", "ank_roll"))]


def robot_xml() -> str:
    """The robot alone: meshes in ``assets/``, ``*_act`` position servos, nothing else around it."""
    meshes = "\n".join(f'    <mesh name="{link}" file="{link}.stl"/>' for link in LINKS)
    actuators = "\n".join(f'    <position name="{j}_act" joint="{j}" class="servo"/>' for j in JOINTS)
    return f"""<mujoco model="mesh_op3">
  <compiler angle="degree" meshdir="assets" autolimits="true"/>
  <default>
    <default class="servo">
      <position kp="{KP}" forcerange="{-FORCE_NM} {FORCE_NM}" ctrlrange="-3.14 3.14"/>
    </default>
    <joint damping="0.3" armature="0.005" frictionloss="0.03"/>
    <geom type="mesh" density="800"/>
  </default>
  <asset>
{meshes}
    <material name="dark" rgba="{DARK}"/>
  </asset>
  <worldbody>
    <body name="body_link" pos="0 0 0.33">
      <freejoint/>
      <geom mesh="torso" material="dark" pos="0 0 0.02"/>
      <body name="head_pan_link" pos="0 0 0.03">
        <joint name="head_pan" axis="0 0 1" range="-90 90"/>
        <inertial pos="0 0 0.005" mass="0.01" diaginertia="2e-6 2e-6 2e-6"/>
        <body name="head_tilt_link" pos="0 0 0.01">
          <joint name="head_tilt" axis="0 1 0" range="-60 60"/>
          <geom mesh="head" material="dark" pos="0 0 0.07"/>
        </body>
      </body>{_arm("right", -0.075)}{_arm("left", 0.075)}{_leg("right", -0.035)}{_leg("left", 0.035)}
    </body>
  </worldbody>
  <actuator>
{actuators}
  </actuator>
  <sensor>
    <actuatorfrc name="r_knee_torque" actuator="r_knee_act"/>
  </sensor>
</mujoco>
"""


SCENE_XML = """<mujoco model="mesh_op3 scene">
  <include file="mesh_op3.xml"/>
  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
  </visual>
  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3"
      markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5" reflectance="0.2"/>
  </asset>
  <worldbody>
    <light name="scene_light" pos="0 0 1.5" dir="0 0 -1" directional="true"/>
    <geom name="floor" size="0 0 0.05" type="plane" material="groundplane"/>
  </worldbody>
</mujoco>
"""


def write_mesh_humanoid(folder: Path) -> tuple[Path, Path]:
    """Write ``mesh_op3.xml``, its meshes and ``scene.xml`` into ``folder``; (robot file, scene file)."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "assets").mkdir(exist_ok=True)
    for link, (radius, length) in LINKS.items():
        (folder / "assets" / f"{link}.stl").write_bytes(prism_stl(radius, length))
    robot = folder / "mesh_op3.xml"
    robot.write_text(robot_xml())
    scene = folder / "scene.xml"
    scene.write_text(SCENE_XML)
    return robot, scene


if __name__ == "__main__":
    for path in write_mesh_humanoid(Path(sys.argv[1] if len(sys.argv) > 1 else "mesh_op3")):
        print(path)
