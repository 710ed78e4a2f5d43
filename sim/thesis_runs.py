"""Thesis 6.1.4 as the thesis measured it: a run's speed is the mean over the run of
v(t) = |mean of X over (t - T, t] - mean of X over (t - 2T, t - T]| / T, X the robot's centre of
mass and T = 4 s (so a run must last more than 2T), and the roll's variance (rad^2, 6.1.4.1).
Qt-free.

``thesis_rollout(task)`` plays a ``sim.rollouts.RolloutTask`` with ``sim.run.run_policy`` and
records the centre of mass (MuJoCo's subtree centre of mass of the root body) and the torso's
roll (from its orientation after the first tick) at every control tick; a picklable task for
``sim.runner.run_tasks``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.rollouts import RolloutTask, prepared
from sim.run import CONTROL_PERIOD_S, RunResult, run_policy

SPEED_WINDOW_S = 4.0  # T of v(t), 6.1.4


@dataclass(frozen=True)
class ThesisRun:
    """One run: ``result`` as ``run_policy`` measures it, ``speed_m_s`` the mean of v(t) (NaN: the
    run was not longer than 2T) and ``roll_variance_rad2``."""

    result: RunResult
    speed_m_s: float
    roll_variance_rad2: float


def windowed_speed(com: np.ndarray, tick_s: float, window_s: float = SPEED_WINDOW_S) -> float:
    """The mean over t of v(t) (m/s) from centre-of-mass positions ``com`` (n, 3) one per tick."""
    n = round(window_s / tick_s)
    com = np.asarray(com, float).reshape(-1, 3)
    if n < 1 or len(com) < 2 * n + 1:
        return float("nan")
    sums = np.vstack((np.zeros(3), np.cumsum(com, axis=0)))
    last = (sums[2 * n:] - sums[n:-n]) / n  # the mean over the last window, for every t from 2T on
    before = (sums[n:-n] - sums[:-2 * n]) / n
    return float(np.mean(np.linalg.norm(last - before, axis=1)) / window_s)


def thesis_rollout(task: RolloutTask) -> ThesisRun:
    """Run ``task`` and measure it as 6.1.4 does (module docstring)."""
    sim, policy, start = prepared(task)
    com, rolls = [], []
    reference: np.ndarray | None = None  # the torso's orientation after the first tick

    def record(simulation, _t):
        nonlocal reference
        com.append(simulation.data.subtree_com[simulation.torso].copy())
        rotation = simulation.data.xmat[simulation.torso].reshape(3, 3)
        if reference is None:
            reference = rotation.copy()
        relative = reference.T @ rotation
        rolls.append(np.arctan2(relative[2, 1], relative[2, 2]))

    steps = max(1, round(CONTROL_PERIOD_S / sim.timestep_s))
    tick_s = steps * sim.timestep_s
    result = run_policy(sim, policy, task.duration_s, start, task.settle_s, on_step=record, frame_every_s=tick_s)
    roll = np.unwrap(np.array(rolls)) if rolls else np.zeros(1)
    return ThesisRun(result, windowed_speed(np.array(com), tick_s), float(np.var(roll)))
