"""Batched rollouts for experiments (robust playback, the CPG genetic algorithm): many
independent runs of an open-loop policy, one per environment, each measured as
``sim.run.run_policy`` does.  Qt-free.

The rollouts are run in C by ``mujoco.rollout`` (each whole run: settling, then the policy's
targets held for each control period), each on its own model copy, all those whose models have
one size signature (the same robot in environments of one kind) in one call on ``threads`` of
MuJoCo's own threads, without the GIL: Python prepares every run first and measures them after.  The physics is the same
as ``run_policy``'s (same model, start, targets and steps, no solver warm start carried over), so
a rollout's result depends only on its robot, policy and environment (whose seed makes the rough
terrain), never on the number of threads or on which thread ran it.  The simulated sensors are
switched off: the measurements need only the base pose.  A reactive policy (closed loop) cannot
be batched this way and is refused; ``rollout_task`` runs any policy, open or closed loop, as one
picklable task for ``sim.runner.run_tasks``.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from robot.formats.motion_io import load_motion
from robot.model import RobotModel, load_robot
from robot.motion_graph_noise import with_noise
from robot.policy import Policy, is_reactive
from sim.environment import Environment, compiled_model
from sim.run import CONTROL_PERIOD_S, RunResult, measure, run_policy, tick_targets
from sim.simulation import Simulation

STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS


def run_rollouts(robot: RobotModel, policy: Policy, envs: Sequence[Environment], duration_s: float,
                 threads: int = 1, start: str = "standing", settle_s: float = 0.5) -> list[RunResult]:
    """One rollout of ``policy`` per environment in ``envs``, each ``duration_s`` long after
    ``settle_s`` of settling, on ``threads`` threads; the results in the order of ``envs``."""
    if threads < 1:
        raise ValueError(f"threads: expected at least 1, found {threads}")
    if is_reactive(policy):
        raise ValueError(f"run_rollouts: {type(policy).__name__} is a reactive policy (it acts on the sensed "
                         f"state each tick), and a batched rollout runs open loop in C; run it with "
                         f"sim.run.run_policy, or as sim.rollouts.rollout_task tasks through sim.runner.run_tasks")

    sims = [Simulation(robot, env, model=compiled_model(robot, env)) for env in envs]
    prepared = [_prepared_rollout(sim, policy, duration_s, start, settle_s) for sim in sims]
    batches: dict[tuple[int, int], list[int]] = {}  # rollouts whose models and lengths match: one C call
    for k, rollout in enumerate(prepared):
        batches.setdefault((rollout.sim.model.signature, len(rollout.control)), []).append(k)
    results: list[RunResult | None] = [None] * len(prepared)
    for members in batches.values():
        batch = [prepared[k] for k in members]
        for k, result in zip(members, _run_batch(batch, threads), strict=True):
            results[k] = result
    return results


@dataclass
class _Prepared:
    """One rollout ready to run in C: its simulation (reset to the start), initial state, controls
    for every physics step, and how its ticks are laid out."""

    sim: Simulation
    initial: np.ndarray
    control: np.ndarray  # (physics steps, nu)
    steps: int  # physics steps per control tick
    settle_ticks: int
    tick_starts: list[float]
    tick_s: float


def _prepared_rollout(sim: Simulation, policy: Policy, duration_s: float, start: str, settle_s: float
                      ) -> _Prepared:
    if sim.fixed_base:
        raise ValueError("rollouts measure a free-moving robot: fixed_base is not supported")
    m, d = sim.model, sim.data
    sim.reset(policy.sample(0.0), start)
    steps = max(1, round(CONTROL_PERIOD_S / sim.timestep_s))
    tick_s = steps * sim.timestep_s
    settle_ticks = round(settle_s / sim.timestep_s / steps)
    tick_starts, targets = tick_targets(sim, policy, duration_s, tick_s)  # as run_policy does
    control = np.repeat(d.ctrl[None], (settle_ticks + len(targets)) * steps, axis=0)
    control[settle_ticks * steps:, sim.actuator] = np.repeat(targets, steps, axis=0)
    initial = np.empty(mujoco.mj_stateSize(m, STATE_SPEC))
    mujoco.mj_getState(m, d, initial, STATE_SPEC)
    return _Prepared(sim, initial, control, steps, settle_ticks, tick_starts, tick_s)


def _run_batch(batch: list[_Prepared], threads: int) -> list[RunResult]:
    """Run ``batch`` (models of one size signature, rollouts of one length) in one ``mujoco.rollout``
    call on ``threads`` threads (MuJoCo's own pool, without the GIL), sensors off; each result's
    wall time is its share of the batch's thread time."""
    models = [rollout.sim.model for rollout in batch]
    datas = [mujoco.MjData(models[0]) for _ in range(min(threads, len(batch)))]
    for m in models:
        m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_SENSOR
    wall = time.perf_counter()
    try:
        states, _ = mj_rollout.rollout(models, datas, np.stack([rollout.initial for rollout in batch]),
                                       np.stack([rollout.control for rollout in batch]),
                                       initial_warmstart=np.zeros((len(batch), models[0].nv)))
    finally:
        for m in models:
            m.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
    share = (time.perf_counter() - wall) * len(datas) / len(batch)
    return [_measured(rollout, trajectory, share) for rollout, trajectory in zip(batch, states, strict=True)]


def _measured(rollout: _Prepared, states: np.ndarray, wall: float) -> RunResult:
    """The ``RunResult`` of ``rollout`` from its states (physics steps, nstate) after each step."""
    steps, settle_ticks = rollout.steps, rollout.settle_ticks
    base = states[steps - 1::steps, 1:8]  # (x, y, z, quaternion) of the free base after every tick
    settled = base[settle_ticks - 1] if settle_ticks else rollout.initial[1:8]
    xy0, rotation0 = settled[:2], _rotation(settled[3:])[0]
    played = base[settle_ticks:]
    moved = played[-1, :2] - xy0 if len(played) else np.zeros(2)
    t = rollout.tick_starts[-1] + rollout.tick_s if rollout.tick_starts else 0.0
    return measure(t, wall, moved, rotation0, _rotation(played[:, 3:]) if len(played) else np.zeros((0, 3, 3)))


def _rotation(quats: np.ndarray) -> np.ndarray:
    """Rotation matrices (n, 3, 3) of unit quaternions (n, 4) (w, x, y, z), normalised first."""
    q = np.atleast_2d(quats) / np.linalg.norm(np.atleast_2d(quats), axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
    ], axis=1)


@dataclass(frozen=True)
class RolloutTask:
    """One seeded rollout for ``sim.runner.run_tasks``: picklable, and its result depends on
    nothing else (the same on any worker, process or machine).

    Parameters
    ----------
    robot : a bundled robot's name or a robot folder/file path (``robot.model.load_robot``)
    motion : a motion file path, or a picklable policy (open loop or reactive, e.g. the graph player)
    env : the environment
    duration_s : played time after the settling
    start : "standing" or "prone"; None: the motion's own (``KeyframeMotion.start``), else standing
    noise : play with the speed-dependent noise of thesis 6.1.4.3, drawn from ``seed``
    seed : the run's seed (the noise, the simulated IMU's noise)
    settle_s : settling time before the run
    """

    robot: str
    motion: Any
    env: Environment = field(default_factory=Environment)
    duration_s: float = 10.0
    start: str | None = None
    noise: bool = False
    seed: int = 0
    settle_s: float = 0.5


def rollout_task(task: RolloutTask) -> RunResult:
    """Run ``task`` (``sim.run.run_policy``, open or closed loop) and measure it."""
    sim, policy, start = prepared(task)
    return run_policy(sim, policy, task.duration_s, start, task.settle_s)


def prepared(task: RolloutTask) -> tuple[Simulation, Any, str]:
    """(the simulation, the policy to play, the start) of ``task``; the robot, its compiled model
    per environment and the motion files are loaded once per process."""
    robot = _robot(str(task.robot))
    policy = _motion(str(task.motion), robot) if isinstance(task.motion, str | Path) else task.motion
    start = task.start or getattr(policy, "start", None) or "standing"
    if task.noise:
        policy = with_noise(policy, task.seed)
    return Simulation(robot, task.env, seed=task.seed, model=compiled_model(robot, task.env)), policy, start


@lru_cache(maxsize=8)
def _robot(spec: str) -> RobotModel:
    return load_robot(spec)


@lru_cache(maxsize=32)
def _motion(path: str, robot: RobotModel):
    return load_motion(path, robot.joint_names)
