"""Run a policy in the simulation and measure it (thesis 5.5, 6.1): distance, speed, roll and
pitch ranges, and whether the robot fell.  Qt-free; long work is a plain function with a
progress callback, so the CLI, tests and benchmarks all call this one."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from robot.policy import Policy
from sim.simulation import Simulation

FALL_TILT_DEG = 60.0
CONTROL_PERIOD_S = 0.01  # targets are updated at 100 Hz, as a servo bus would


@dataclass(frozen=True)
class RunResult:
    sim_time_s: float
    wall_time_s: float
    distance_m: float
    forward_m: float
    mean_speed_m_s: float
    roll_range_deg: float
    pitch_range_deg: float
    fell: bool

    def as_dict(self) -> dict:
        return {k: (round(v, 4) if isinstance(v, float) else v) for k, v in asdict(self).items()}


def tick_targets(sim: Simulation, policy: Policy, duration_s: float, tick_s: float) -> tuple[list[float], np.ndarray]:
    """(the motion clock at each control tick, accumulated tick by tick; the clamped targets of all
    ticks, sampled in one call): the open-loop run of ``policy`` for ``duration_s``."""
    tick_starts = []
    t = 0.0
    while t < duration_s - 1e-9:
        tick_starts.append(t)
        t += tick_s
    return tick_starts, sim.robot.clamp(sample_postures(policy, [policy.playback_time(x) for x in tick_starts]))


def run_policy(sim: Simulation, policy: Policy, duration_s: float, start: str = "standing",
               settle_s: float = 0.5, on_step: Callable[[Simulation, float], None] | None = None,
               frame_every_s: float = 0.0) -> RunResult:
    """Reset at the policy's first posture, let it settle, then play it for ``duration_s``.

    ``on_step(sim, t)`` is called every ``frame_every_s`` of simulated time (for video and
    progress); the run measures from the end of the settling.  The targets of all control ticks
    are sampled before the run in one call (the policy is open loop), and each tick is one
    ``Simulation.step`` of the physics steps of a control period.
    """
    sim.reset(policy.sample(0.0), start)
    steps_per_control = max(1, round(CONTROL_PERIOD_S / sim.timestep_s))
    for _ in range(round(settle_s / sim.timestep_s / steps_per_control)):
        sim.step(steps_per_control)
    start_xy = sim.base_qpos()[:2].copy()
    rotation0 = sim.data.xmat[sim.torso].reshape(3, 3).copy()
    tick_s = steps_per_control * sim.timestep_s
    tick_starts, targets = tick_targets(sim, policy, duration_s, tick_s)
    rotations = np.empty((len(targets), 9))
    torso_xmat = sim.data.xmat[sim.torso]
    next_frame = 0.0
    wall = time.perf_counter()
    for k, target in enumerate(targets):
        sim.set_targets(target, clamp=False)
        sim.step(steps_per_control)
        rotations[k] = torso_xmat
        if on_step is not None:
            t = tick_starts[k] + tick_s
            if t >= next_frame - 1e-9:
                on_step(sim, t)
                next_frame += frame_every_s if frame_every_s > 0 else duration_s
    wall = time.perf_counter() - wall
    t = tick_starts[-1] + tick_s if tick_starts else 0.0
    # roll and pitch relative to the starting orientation (well defined when lying prone too)
    relative = rotation0.T[None] @ rotations.reshape(-1, 3, 3)
    rolls = np.arctan2(relative[:, 2, 1], relative[:, 2, 2])
    pitches = np.arcsin(np.clip(-relative[:, 2, 0], -1, 1))
    fell = bool(np.any(np.degrees(np.arccos(np.clip(relative[:, 2, 2], -1, 1))) > FALL_TILT_DEG))
    moved = sim.base_qpos()[:2] - start_xy
    distance = float(np.linalg.norm(moved))
    return RunResult(t, wall, distance, float(moved[0]), distance / t if t else 0.0,
                     math.degrees(float(np.ptp(np.unwrap(rolls)))) if len(rolls) else 0.0,
                     math.degrees(float(np.ptp(np.unwrap(pitches)))) if len(pitches) else 0.0, fell)


def sample_postures(policy: Policy, times: list[float]) -> np.ndarray:
    """The policy's postures (len(times), n_joints) at motion times ``times``: one vectorised call
    when the policy has ``sample_many`` (keyframe motions), else one ``sample`` per time."""
    sample_many = getattr(policy, "sample_many", None)
    if sample_many is not None:
        return np.asarray(sample_many(times), dtype=float).reshape(len(times), -1)
    return np.array([policy.sample(x) for x in times]).reshape(len(times), -1)
