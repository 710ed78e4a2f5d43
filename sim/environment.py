"""Simulation environments (thesis 6.1.4): flat floor, floor friction scale, robot mass scale,
slope, and the rough terrain of tiles.  Built from the robot's own MJCF with MjSpec.

The slope is simulated by tilting gravity (uphill towards +x); the floor is drawn level.
"""

from __future__ import annotations

import math
import threading
import weakref
from dataclasses import dataclass, field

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

# The thesis's environments (6.1.4) as (spec, label): the editor's Robot → Simulate menu offers
# these, and the README lists the same specs.
ENVIRONMENTS: tuple[tuple[str, str], ...] = (
    ("flat", "Flat floor"),
    ("friction:0.1", "Slippery floor (friction × 0.1)"),
    ("mass:0.5", "Half mass"),
    ("slope:20", "20° slope (uphill ahead)"),
    ("rough", "Rough tiles"),
)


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
    if values.get("rough_seed", 0) < 0:
        raise InputError(None, f"--env {text}", "rough:SEED: expected a whole number from 0 (the tiles' seed), "
                                                f"found {values['rough_seed']}")
    env = Environment(**values)
    if not (0 < env.friction_scale < math.inf and 0 < env.mass_scale < math.inf and -45 <= env.slope_deg <= 45):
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


COMPILED_PER_ROBOT = 32  # the builds ``compiled_model`` keeps per robot, the latest used


@dataclass
class _Build:
    lock: threading.Lock = field(default_factory=threading.Lock)
    model: mujoco.MjModel | None = None


_compiled: weakref.WeakKeyDictionary[RobotModel, dict[tuple[Environment, bool], _Build]] = weakref.WeakKeyDictionary()
_compiled_lock = threading.Lock()


def compiled_model(robot: RobotModel, env: Environment | None = None, fixed_base: bool = False) -> mujoco.MjModel:
    """``build_model(robot, env, fixed_base)``, built once per process for as long as ``robot``
    lives (its latest ``COMPILED_PER_ROBOT`` builds kept): batches of runs in the same
    environments (the generations of an experiment, the tasks of a worker) compile each once.
    The model is shared: simulate a copy (``Simulation(model=...)`` takes one).  Threads asking
    for the same build wait for one; different builds go on at the same time."""
    key = (env or Environment(), fixed_base)
    with _compiled_lock:
        builds = _compiled.setdefault(robot, {})
        build = builds.pop(key, None) or _Build()
        builds[key] = build  # the latest used last
        while len(builds) > COMPILED_PER_ROBOT:
            del builds[next(iter(builds))]
    with build.lock:
        if build.model is None:
            build.model = build_model(robot, *key)
        return build.model


def forget_compiled() -> None:
    """Drop every build ``compiled_model`` keeps."""
    with _compiled_lock:
        _compiled.clear()


def _add_tiles(spec: mujoco.MjSpec, rng: np.random.Generator) -> None:
    """Rough terrain (thesis 6.1.4.2): a tile of 70 x 70 x 14 cm on each point of a 50 cm grid,
    shifted by U[0, 30] cm in a random direction and tilted by U[0, 3] degrees in roll and pitch
    (each of either sign); tops near z = 0.  The tiles are ground as the floor is: they take its
    contact bits (those a fitted skin meets, ``robot.skin_fit``), so the robot touches them with
    what it touches the floor with.

    The tiles overlap, and where two meet the higher one is up to a few centimetres above the
    other.  The robot starts at the origin, as an experimenter puts it down: on one tile, not
    straddling such a step (``start_offset``); so the whole field of tiles is moved, as drawn, to
    put the nearest spot where one tile alone is the ground under the start's footprint at the
    origin."""
    contact_bits = {"contype": 1, "conaffinity": 1}
    for floor in list(spec.geoms):
        if floor.type == mujoco.mjtGeom.mjGEOM_PLANE:
            floor.pos = [floor.pos[0], floor.pos[1], -2 * TILE_HALF_M[2]]
            contact_bits = {"contype": floor.contype, "conaffinity": floor.conaffinity}
    centres, quats = draw_tiles(rng)
    centres[:, :2] -= start_offset(centres, quats)
    _, (y0, y1) = TILE_AREA_M
    columns = len(np.arange(y0, y1 + 1e-9, TILE_GRID_M))
    for k, (centre, quat) in enumerate(zip(centres, quats, strict=True)):
        i, j = divmod(k, columns)
        grey = 0.55 + 0.1 * ((i + j) % 2)
        spec.worldbody.add_geom(
            name=f"tile_{i}_{j}", type=mujoco.mjtGeom.mjGEOM_BOX, size=list(TILE_HALF_M), pos=list(centre),
            quat=list(quat), rgba=[grey, grey * 0.95, grey * 0.9, 1.0], **contact_bits)


def draw_tiles(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """The centres (k, 3) and orientations (k, 4; w x y z) of the tiles of the rough terrain, row
    by row of the grid (x, then y), as drawn from ``rng``."""
    (x0, x1), (y0, y1) = TILE_AREA_M
    centres, quats = [], []
    for x in np.arange(x0, x1 + 1e-9, TILE_GRID_M):
        for y in np.arange(y0, y1 + 1e-9, TILE_GRID_M):
            direction = rng.uniform(0, 2 * math.pi)
            shift = rng.uniform(0, TILE_SHIFT_M)
            roll, pitch = np.radians(rng.uniform(-TILE_TILT_DEG, TILE_TILT_DEG, 2))
            quat = np.zeros(4)
            mujoco.mju_euler2Quat(quat, np.array([roll, pitch, 0.0]), "xyz")
            centres.append([x + shift * math.cos(direction), y + shift * math.sin(direction), -TILE_HALF_M[2]])
            quats.append(quat)
    return np.array(centres), np.array(quats)


def ground_tiles(centres: np.ndarray, quats: np.ndarray, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Which tile is the ground at each point ``xy`` (n, 2) (-1: none, the floor) and how far (m)
    that point is inside the tile's top face from its nearest edge: the highest top face over
    the point.  Only the tiles that can reach the points are compared (a point of a tile lies
    within its half size's length of its centre, however it is turned): the same answer, at a
    fraction of the work over a whole field of tiles."""
    xy = np.asarray(xy, float).reshape(-1, 2)
    reach = math.hypot(*TILE_HALF_M) + 1e-9
    if len(xy) and len(centres):
        low, high = xy.min(axis=0) - reach, xy.max(axis=0) + reach
        near = np.flatnonzero(np.all((centres[:, :2] >= low) & (centres[:, :2] <= high), axis=1))
        if len(near) == 0:  # no tile under any of the points: the floor everywhere
            return np.full(len(xy), -1), np.zeros(len(xy))
        if len(near) < len(centres):
            tile, inside = ground_tiles(centres[near], quats[near], xy)
            return np.where(tile >= 0, near[np.maximum(tile, 0)], -1), inside
    rotations = np.empty((len(quats), 9))
    for k, quat in enumerate(quats):
        mujoco.mju_quat2Mat(rotations[k], quat)
    rotations = rotations.reshape(-1, 3, 3)
    normal = rotations[:, :, 2]  # the top face's normal (k, 3)
    dxy = np.asarray(xy, float)[:, None, :] - centres[None, :, :2]  # (n, k, 2)
    # the height of each tile's top plane over each point, then that point in the tile's frame
    z = centres[None, :, 2] + (TILE_HALF_M[2] - np.einsum("nkj,kj->nk", dxy, normal[:, :2])) / normal[None, :, 2]
    offset = np.concatenate((dxy, (z - centres[None, :, 2])[..., None]), axis=2)
    local = np.einsum("kji,nkj->nki", rotations, offset)
    inside = np.minimum(TILE_HALF_M[0] - np.abs(local[..., 0]), TILE_HALF_M[1] - np.abs(local[..., 1]))
    height = np.where(inside >= 0, z, -np.inf)
    top = np.argmax(height, axis=1)
    rows = np.arange(len(top))
    found = np.isfinite(height[rows, top])
    return np.where(found, top, -1), np.where(found, inside[rows, top], 0.0)


START_FOOTPRINT_M = 0.15  # half the side of the square under the start that stands on one tile
START_MARGIN_M = 0.03  # and how far the square stays inside that tile's edges
START_SEARCH_M = 0.75  # the farthest the start moves from the origin of the grid
START_SEARCH_STEP_M = 0.025


def start_offset(centres: np.ndarray, quats: np.ndarray) -> np.ndarray:
    """The point (x, y) nearest the origin around which one tile alone is the ground over a
    square of half side ``START_FOOTPRINT_M``, at least ``START_MARGIN_M`` inside its edges: where
    the robot is put down (the origin itself when that holds there, or when no point within
    ``START_SEARCH_M`` along x and y does).  Checked on a grid of ``START_SEARCH_STEP_M``."""
    reach = round(START_SEARCH_M / START_SEARCH_STEP_M)
    half = round(START_FOOTPRINT_M / START_SEARCH_STEP_M)
    steps = np.arange(-(reach + half), reach + half + 1) * START_SEARCH_STEP_M
    grid = np.stack(np.meshgrid(steps, steps, indexing="ij"), axis=-1)
    tile, inside = ground_tiles(centres, quats, grid.reshape(-1, 2))
    tile = np.where(inside >= START_MARGIN_M, tile, -1).reshape(grid.shape[:2])
    # the candidates (index offsets from the origin), nearest first; the square's samples
    index = np.arange(-reach, reach + 1)
    candidates = np.stack(np.meshgrid(index, index, indexing="ij"), axis=-1).reshape(-1, 2)
    candidates = candidates[np.argsort(np.hypot(*candidates.T), kind="stable")]
    side = np.linspace(-half, half, 7).round().astype(int)
    square = np.stack(np.meshgrid(side, side, indexing="ij"), axis=-1).reshape(-1, 2)
    under = tile[tuple((candidates[:, None, :] + square[None] + reach + half).transpose(2, 0, 1))]
    good = np.all(under == under[:, :1], axis=1) & (under[:, 0] >= 0)
    if not good.any():
        return np.zeros(2)
    return candidates[int(np.argmax(good))] * START_SEARCH_STEP_M
