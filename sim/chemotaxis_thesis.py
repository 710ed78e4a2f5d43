"""Thesis 6.2.7 at the thesis's own tick: the chemotaxis player run every Δ_T = 3 ms of simulated
time (the physics at 1 ms steps, three per tick) with the touch-made CPG crawl as the reference
motion, ``T_q = 2^k * 3 ms``, and the distance travelled in the run.  Qt-free.

``chemotaxis_run(task)`` is one seeded run, a picklable task for ``sim.runner.run_tasks``.  The
reference motion is tabulated on the 3 ms grid before the run (``TabulatedMotion``): the player
asks for the motion at the next subsampling instant and then at now, and a CPG integrated from
rest would start again for every step back in time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from sim.chemotaxis import CONTROL_TICK_S
from sim.environment import Environment
from sim.run import FALL_TILT_DEG, tilt_deg

PHYSICS_STEP_S = 0.001
SETTLE_S = 0.5


class TabulatedMotion:
    """``motion`` sampled every ``tick_s`` from 0 to ``duration_s`` (a ``Policy`` whose
    ``sample(t)`` is the sample at the nearest grid point, the last one past the end)."""

    def __init__(self, motion, duration_s: float, tick_s: float = CONTROL_TICK_S):
        self.joint_names, self.tick_s = list(motion.joint_names), tick_s
        self.start = getattr(motion, "start", "standing")
        count = math.ceil(duration_s / tick_s) + 2
        times = [motion.playback_time(k * tick_s) for k in range(count)]
        self._table = np.asarray(motion.sample_many(times), float)
        self.duration_s = duration_s

    def playback_time(self, elapsed_s: float) -> float:
        return elapsed_s

    def sample(self, t: float) -> np.ndarray:
        return self._table[min(len(self._table) - 1, max(0, round(t / self.tick_s)))].copy()


@dataclass(frozen=True)
class ChemotaxisTask:
    """One run: ``player`` "open_loop" or "v1"/"v2" with ``k`` and ``eta``; ``motion`` a motion
    file (the CPG crawl); ``robot`` a bundled name or a path."""

    robot: str
    motion: str
    player: str
    k: int = 6
    eta: float = 0.005
    env: Environment = field(default_factory=Environment)
    duration_s: float = 300.0
    seed: int = 0
    offset_range_rad: float = 0.1


@dataclass(frozen=True)
class ChemotaxisRun:
    distance_m: float
    forward_m: float
    fell: bool


@lru_cache(maxsize=4)
def _robot(spec: str):
    from robot.model import load_robot

    return load_robot(spec)


@lru_cache(maxsize=16)
def _model(spec: str, env: Environment):
    from sim.environment import build_model

    model = build_model(_robot(spec), env)
    model.opt.timestep = PHYSICS_STEP_S
    return model


@lru_cache(maxsize=4)
def _reference(spec: str, motion_path: str, duration_s: float) -> TabulatedMotion:
    from robot.formats.motion_io import load_motion

    return TabulatedMotion(load_motion(motion_path, _robot(spec).joint_names), duration_s)


def chemotaxis_run(task: ChemotaxisTask) -> ChemotaxisRun:
    """Play ``task`` at the 3 ms tick and measure how far the base moved on the floor."""
    from sim.chemotaxis import ChemotaxisPlayer
    from sim.simulation import Simulation

    robot = _robot(task.robot)
    reference = _reference(task.robot, task.motion, task.duration_s)
    sim = Simulation(robot, task.env, seed=task.seed, model=_model(task.robot, task.env))
    steps = round(CONTROL_TICK_S / sim.timestep_s)
    player = None
    if task.player != "open_loop":
        player = ChemotaxisPlayer(reference, robot.lower_rad, robot.upper_rad, version=int(task.player[1:]),
                                  k=task.k, eta=task.eta, seed=task.seed, offset_range_rad=task.offset_range_rad)
    sim.reset(robot.clamp(reference.sample(0.0)), reference.start)
    for _ in range(round(SETTLE_S / sim.timestep_s / steps)):
        sim.step(steps)
    start_xy = sim.base_qpos()[:2].copy()
    rotation0 = sim.data.xmat[sim.torso].reshape(3, 3).copy()
    fell = False
    for k in range(round(task.duration_s / CONTROL_TICK_S)):
        t = k * CONTROL_TICK_S
        target = reference.sample(t) if player is None else player.act(t, sim.state())
        sim.set_targets(target)
        sim.step(steps)
        if not fell and k % 10 == 0:
            fell = bool(tilt_deg(rotation0.T @ sim.data.xmat[sim.torso].reshape(3, 3)) > FALL_TILT_DEG)
    moved = sim.base_qpos()[:2] - start_xy
    return ChemotaxisRun(float(np.linalg.norm(moved)), float(moved[0]), fell)
