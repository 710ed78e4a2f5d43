"""Simulation environments (thesis 6.1.4): flat floor, floor friction scale, robot mass scale,
slope, and the rough terrain of tiles.  Built from the robot's own MJCF with MjSpec.

The slope is simulated by tilting gravity (uphill towards +x); the floor is drawn level.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from robot.errors import InputError
from robot.model import RobotModel
from sim.sensors import add_sensors

TILE_HALF_M = (0.35, 0.35, 0.07)  # 70 x 70 x 14 cm
TILE_GRID_M = 0.5
TILE_SHIFT_M = 0.30
TILE_TILT_DEG = 3.0
TILE_AREA_M = ((-1.5, 4.0), (-2.0, 2.0))


@dataclass(frozen=True)
class Environment:
    friction_scale: float = 1.0
    mass_scale: float = 1.0
    slope_deg: float = 0.0
    rough_seed: int | None = None

    def describe(self) -> str:
        parts = []
        if self.friction_scale != 1.0:
            parts.append(f"friction:{self.friction_scale:g}")
        if self.mass_scale != 1.0:
            parts.append(f"mass:{self.mass_scale:g}")
        if self.slope_deg:
            parts.append(f"slope:{self.slope_deg:g}")
        if self.rough_seed is not None:
            parts.append(f"rough:{self.rough_seed}")
        return "+".join(parts) or "flat"


def parse_environment(text: str) -> Environment:
    """``flat``, ``friction:0.1``, ``mass:0.5``, ``slope:20``, ``rough`` or ``rough:SEED``, joined by ``+``."""
    values: dict = {}
    for item in (text or "flat").split("+"):
        name, _, arg = item.strip().partition(":")
        try:
            if name == "flat" and not arg:
                continue
            if name == "friction":
                values["friction_scale"] = float(arg)
            elif name == "mass":
                values["mass_scale"] = float(arg)
            elif name == "slope":
                values["slope_deg"] = float(arg)
            elif name == "rough":
                values["rough_seed"] = int(arg) if arg else 0
            else:
                raise ValueError
        except ValueError:
            raise InputError(None, f"--env {text}", f"expected flat, friction:F, mass:M, slope:DEG or rough[:SEED] "
                                                    f"(joined by +), found {item!r}") from None
    env = Environment(**values)
    if not (env.friction_scale > 0 and env.mass_scale > 0 and -45 <= env.slope_deg <= 45):
        raise InputError(None, f"--env {text}", "expected positive scales and a slope within ±45 degrees")
    return env


def build_model(robot: RobotModel, env: Environment | None = None, fixed_base: bool = False) -> mujoco.MjModel:
    """The robot's MJCF with its sensors (``sim.sensors``) and the environment applied (and the
    base welded when ``fixed_base``)."""
    env = env or Environment()
    spec = robot.model_spec()
    if fixed_base:
        for joint in list(spec.joints):
            if joint.type == mujoco.mjtJoint.mjJNT_FREE:
                spec.delete(joint)
    add_sensors(spec, robot)
    if env.rough_seed is not None:
        _add_tiles(spec, np.random.default_rng(env.rough_seed))
    model = spec.compile()
    if env.slope_deg:
        angle = math.radians(env.slope_deg)
        model.opt.gravity[:] = (-9.81 * math.sin(angle), 0.0, -9.81 * math.cos(angle))
    if env.friction_scale != 1.0:
        model.geom_friction[:, 0] *= env.friction_scale
    if env.mass_scale != 1.0:
        model.body_mass[1:] *= env.mass_scale
        model.body_inertia[1:] *= env.mass_scale
    return model


def _add_tiles(spec: mujoco.MjSpec, rng: np.random.Generator) -> None:
    """Rough terrain: tiles on a grid, each shifted and tilted at random; tops near z = 0.  The
    tiles are ground as the floor is: they take its contact bits (those a fitted skin meets,
    ``robot.skin_fit``), so the robot touches them with what it touches the floor with."""
    contact_bits = {"contype": 1, "conaffinity": 1}
    for floor in list(spec.geoms):
        if floor.type == mujoco.mjtGeom.mjGEOM_PLANE:
            floor.pos = [floor.pos[0], floor.pos[1], -2 * TILE_HALF_M[2]]
            contact_bits = {"contype": floor.contype, "conaffinity": floor.conaffinity}
    (x0, x1), (y0, y1) = TILE_AREA_M
    for i, x in enumerate(np.arange(x0, x1 + 1e-9, TILE_GRID_M)):
        for j, y in enumerate(np.arange(y0, y1 + 1e-9, TILE_GRID_M)):
            direction = rng.uniform(0, 2 * math.pi)
            shift = rng.uniform(0, TILE_SHIFT_M)
            roll, pitch = np.radians(rng.uniform(-TILE_TILT_DEG, TILE_TILT_DEG, 2))
            quat = np.zeros(4)
            mujoco.mju_euler2Quat(quat, np.array([roll, pitch, 0.0]), "xyz")
            grey = 0.55 + 0.1 * ((i + j) % 2)
            spec.worldbody.add_geom(
                name=f"tile_{i}_{j}", type=mujoco.mjtGeom.mjGEOM_BOX, size=list(TILE_HALF_M),
                pos=[x + shift * math.cos(direction), y + shift * math.sin(direction), -TILE_HALF_M[2]],
                quat=list(quat), rgba=[grey, grey * 0.95, grey * 0.9, 1.0], **contact_bits)
