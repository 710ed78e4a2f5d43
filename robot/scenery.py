"""The editor's own stage for a robot file that brings none: a floor, lights and a sky.  Qt-free.

A robot file written for another program (MuJoCo Menagerie's robots without their scene.xml, a
URDF) often has no floor, no light and no skybox, and the view is then a dark robot on black.
What the file lacks is added to the compiled model only, never to the user's file: the same
floor, key and fill lights, headlight and gradient sky as the bundled robots.  What the file has
is kept (a spotlight of its own stays the only light).

- floor: an unbounded plane at z = 0 (the height the editor puts the lowest point of the robot
  at), for a robot with a free base only (a robot fixed to the world stands on what its file gives
  it); checkered at 2 squares per metre.  Unbounded, as Menagerie's scenes make theirs, so it does
  not count in the model's extent and the camera frames the robot alone;
- lights: key and fill, placed for the robot's size, and the bundled robots' headlight;
- sky: the bundled robots' gradient skybox.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

PREFIX = "touchmotion_"  # the names added, apart from anything the user's file may call its own
GRID_PER_M = 2.0
_GROUND = (int(mujoco.mjtGeom.mjGEOM_PLANE), int(mujoco.mjtGeom.mjGEOM_HFIELD))


@dataclass(frozen=True)
class Scenery:
    """What to add to a robot's model: each flag true where its file lacks that."""

    floor: bool = False
    lights: bool = False
    sky: bool = False
    extent_m: float = 0.5  # the robot's size (MuJoCo's stat.extent), to place the lights

    def __bool__(self) -> bool:
        return self.floor or self.lights or self.sky


def plan_scenery(m: mujoco.MjModel, floating: bool) -> Scenery:
    """What the compiled model ``m`` lacks of a stage: a ground (a plane or height field on the
    world) when the robot has a free base, any light, a skybox."""
    has_ground = any(m.geom_bodyid[g] == 0 and int(m.geom_type[g]) in _GROUND for g in range(m.ngeom))
    has_sky = any(int(m.tex_type[t]) == int(mujoco.mjtTexture.mjTEXTURE_SKYBOX) for t in range(m.ntex))
    return Scenery(floor=floating and not has_ground, lights=m.nlight == 0, sky=not has_sky,
                   extent_m=float(m.stat.extent) if m.stat.extent > 0 else 0.5)


def add_scenery(spec: mujoco.MjSpec, scenery: Scenery) -> None:
    """Add ``scenery``'s floor, lights and sky to ``spec``."""
    if scenery.sky:
        spec.add_texture(name=PREFIX + "sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
                         builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, rgb1=[0.86, 0.9, 0.96],
                         rgb2=[0.55, 0.62, 0.72], width=64, height=64)
    if scenery.floor:
        spec.add_texture(name=PREFIX + "grid", type=mujoco.mjtTexture.mjTEXTURE_2D,
                         builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, width=256, height=256,
                         rgb1=[0.92, 0.92, 0.92], rgb2=[0.84, 0.86, 0.89], mark=mujoco.mjtMark.mjMARK_EDGE,
                         markrgb=[0.6, 0.6, 0.65])
        material = spec.add_material(name=PREFIX + "grid", texrepeat=[GRID_PER_M, GRID_PER_M], texuniform=True,
                                     reflectance=0.0)
        material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = PREFIX + "grid"
        spec.worldbody.add_geom(name=PREFIX + "floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.0, 0.0, 0.05],
                                material=PREFIX + "grid")
    if scenery.lights:
        reach = 2.0 * max(scenery.extent_m, 0.3)
        spec.worldbody.add_light(name=PREFIX + "key", pos=list(reach * np.array([0.4, -0.4, 1.0])),
                                 dir=[-0.4, 0.4, -1.0], diffuse=[0.75, 0.75, 0.75])
        spec.worldbody.add_light(name=PREFIX + "fill", pos=list(reach * np.array([-0.5, 0.4, 0.75])),
                                 dir=[0.5, -0.3, -1.0], diffuse=[0.35, 0.35, 0.35], castshadow=False)
        headlight = spec.visual.headlight
        headlight.ambient = [0.45, 0.45, 0.45]
        headlight.diffuse = [0.45, 0.45, 0.45]
        headlight.specular = [0.1, 0.1, 0.1]
