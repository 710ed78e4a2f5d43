"""The rough tiles (thesis 6.1.4.2): the recipe of the thesis, and a start on one tile, not
straddling the step where two overlapping tiles meet."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from sim.environment import (
    START_FOOTPRINT_M,
    START_MARGIN_M,
    TILE_AREA_M,
    TILE_GRID_M,
    TILE_HALF_M,
    TILE_SHIFT_M,
    Environment,
    build_model,
    draw_tiles,
    ground_tiles,
    start_offset,
)
from sim.simulation import Simulation


def tiles(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    ids = [g for g in range(model.ngeom) if (mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or "")
           .startswith("tile_")]
    return model.geom_pos[ids].copy(), model.geom_quat[ids].copy()


def square(half_m: float, n: int = 9) -> np.ndarray:
    side = np.linspace(-half_m, half_m, n)
    return np.stack(np.meshgrid(side, side, indexing="ij"), axis=-1).reshape(-1, 2)


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 7])
def test_the_tiles_keep_the_thesis_recipe_moved_as_one_field(vision4g, seed):
    centres, quats = tiles(build_model(vision4g, Environment(rough_seed=seed)))
    drawn, drawn_quats = draw_tiles(np.random.default_rng(seed))
    assert np.allclose(quats, drawn_quats)  # the same tilts, in the same order
    moved = centres[:, :2] - drawn[:, :2]
    assert np.allclose(moved, moved[0]) and np.hypot(*moved[0]) < 1.1  # one translation for all
    assert np.allclose(centres[:, 2], -TILE_HALF_M[2])
    (x0, x1), (y0, y1) = TILE_AREA_M
    grid = np.stack(np.meshgrid(np.arange(x0, x1 + 1e-9, TILE_GRID_M), np.arange(y0, y1 + 1e-9, TILE_GRID_M),
                                indexing="ij"), axis=-1).reshape(-1, 2)
    shifts = np.hypot(*(drawn[:, :2] - grid).T)
    assert shifts.max() <= TILE_SHIFT_M and shifts.max() > 0.25  # each shifted by U[0, 30] cm
    tilt = np.degrees(2 * np.arccos(np.clip(np.abs(quats[:, 0]), 0, 1)))
    assert tilt.max() <= math.hypot(3, 3) + 1e-6 and tilt.max() > 2.0


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 7])
def test_the_start_stands_on_one_tile_inside_its_edges(vision4g, seed):
    centres, quats = tiles(build_model(vision4g, Environment(rough_seed=seed)))
    tile, inside = ground_tiles(centres, quats, square(START_FOOTPRINT_M))
    assert np.all(tile == tile[0]) and tile[0] >= 0
    assert inside.min() >= START_MARGIN_M - 1e-9


def test_where_the_origin_straddles_two_tiles_the_field_moves(vision4g):
    # find a terrain, as drawn, whose origin has two tiles under the start's footprint
    for seed in range(50):
        drawn, quats = draw_tiles(np.random.default_rng(seed))
        tile, _ = ground_tiles(drawn, quats, square(START_FOOTPRINT_M))
        if len(set(tile.tolist())) > 1:
            break
    else:
        pytest.fail("no terrain of 50 straddles two tiles at the origin")
    offset = start_offset(drawn, quats)
    assert np.hypot(*offset) > 0
    sim = Simulation(vision4g, Environment(rough_seed=seed))
    sim.reset(None, "standing")
    sim.step(round(0.5 / sim.timestep_s))
    m, d = sim.model, sim.data
    ground = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, int(g)) for c in d.contact[:d.ncon]
              for g in (c.geom1, c.geom2) if m.geom_bodyid[g] == 0}
    assert len(ground) == 1 and ground.pop().startswith("tile_")  # both feet on one tile
    up = d.xmat[sim.torso].reshape(3, 3)[:, 2]
    assert up[2] > math.cos(math.radians(10))  # standing, not tipping over a step


def test_the_ground_under_points_is_the_same_whichever_far_tiles_are_compared_too():
    """``ground_tiles`` compares only the tiles within reach of the points: adding points far
    away (so every tile is compared) changes nothing of the answer for the others."""
    for seed in range(8):
        centres, quats = draw_tiles(np.random.default_rng(seed))
        points = np.random.default_rng(seed + 100).uniform(-1.5, 1.5, (500, 2))
        near_tile, near_inside = ground_tiles(centres, quats, points)
        every_tile, every_inside = ground_tiles(centres, quats, np.vstack([points, [[-1e3, -1e3], [1e3, 1e3]]]))
        assert (near_tile >= 0).any() and (near_tile < 0).any()
        assert np.array_equal(near_tile, every_tile[:-2]) and np.array_equal(near_inside, every_inside[:-2])


def test_points_far_from_every_tile_stand_on_the_floor():
    centres, quats = draw_tiles(np.random.default_rng(0))
    tile, inside = ground_tiles(centres, quats, np.array([[100.0, 100.0], [-50.0, 3.0]]))
    assert tile.tolist() == [-1, -1] and inside.tolist() == [0.0, 0.0]
