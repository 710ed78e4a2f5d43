"""Run a policy in the simulation and measure it (thesis 5.5, 6.1): distance, speed, roll and
pitch ranges, and whether the robot fell.  Open loop (a ``Policy``: all targets sampled before
the run) or closed loop (a ``ReactivePolicy``, told the sensed state at every control tick): the
one simulated run every player uses.  Qt-free; long work is a plain function with a
progress callback, so the CLI, tests and benchmarks all call this one."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from robot.policy import Policy, ReactivePolicy, is_reactive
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
    fall_time_s: float | None = None  # when the torso first turned past FALL_TILT_DEG (None: it did not)

    def as_dict(self) -> dict:
        return {k: (round(v, 4) if isinstance(v, float) else v) for k, v in asdict(self).items()}


def tick_targets(sim: Simulation, policy: Policy, duration_s: float, tick_s: float) -> tuple[list[float], np.ndarray]:
    """(the motion clock at each control tick, accumulated tick by tick; the clamped targets of all
    ticks, sampled in one call): the open-loop run of ``policy`` for ``duration_s``."""
    tick_starts = _tick_starts(duration_s, tick_s)
    return tick_starts, sim.robot.clamp(sample_postures(policy, [policy.playback_time(x) for x in tick_starts]))


def _tick_starts(duration_s: float, tick_s: float) -> list[float]:
    """The motion clock at each control tick of a run of ``duration_s``, accumulated tick by tick."""
    tick_starts = []
    t = 0.0
    while t < duration_s - 1e-9:
        tick_starts.append(t)
        t += tick_s
    return tick_starts


def run_policy(sim: Simulation, policy: Policy | ReactivePolicy, duration_s: float, start: str = "standing",
               settle_s: float = 0.5, on_step: Callable[[Simulation, float], None] | None = None,
               frame_every_s: float = 0.0) -> RunResult:
    """Reset at the policy's first posture, let it settle, then play it for ``duration_s``.

    ``on_step(sim, t)`` is called every ``frame_every_s`` of simulated time (for video and
    progress); the run measures from the end of the settling.  An open-loop policy's targets of
    all control ticks are sampled before the run in one call; a ``ReactivePolicy`` (closed loop)
    is asked for the targets at each tick from the state the simulation senses
    (``Simulation.state()``) at the end of the previous one.  Each tick is one ``Simulation.step``
    of the physics steps of a control period.  ValueError naming ``duration_s`` for a run with no
    control tick in it (1e-9 s or less, as ``_tick_starts`` counts), or one that is not a finite
    number, before the simulation is touched.
    """
    if isinstance(duration_s, bool) or not isinstance(duration_s, (int, float, np.integer, np.floating)) \
            or not (math.isfinite(duration_s) and duration_s > 1e-9):
        raise ValueError(f"duration_s: expected a finite number of seconds with at least one control tick "
                         f"in it (above 1e-9), found {duration_s!r}")
    reactive = is_reactive(policy)
    sim.reset(policy.start_posture if reactive else policy.sample(0.0), start)
    steps_per_control = max(1, round(CONTROL_PERIOD_S / sim.timestep_s))
    for _ in range(round(settle_s / sim.timestep_s / steps_per_control)):
        sim.step(steps_per_control)
    start_xy = sim.base_qpos()[:2].copy()
    rotation0 = sim.data.xmat[sim.torso].reshape(3, 3).copy()
    tick_s = steps_per_control * sim.timestep_s
    if reactive:
        policy.reset()
        tick_starts = _tick_starts(duration_s, tick_s)
        targets = None
    else:
        tick_starts, targets = tick_targets(sim, policy, duration_s, tick_s)
    rotations = np.empty((len(tick_starts), 9))
    torso_xmat = sim.data.xmat[sim.torso]
    next_frame = 0.0
    wall = time.perf_counter()
    for k, tick_start in enumerate(tick_starts):
        if targets is None:
            sim.set_targets(policy.act(tick_start, sim.state()))
        else:
            sim.set_targets(targets[k], clamp=False)
        sim.step(steps_per_control)
        rotations[k] = torso_xmat
        if on_step is not None:
            t = tick_start + tick_s
            if t >= next_frame - 1e-9:
                on_step(sim, t)
                next_frame += frame_every_s if frame_every_s > 0 else duration_s
    wall = time.perf_counter() - wall
    t = tick_starts[-1] + tick_s if tick_starts else 0.0
    return measure(t, wall, sim.base_qpos()[:2] - start_xy, rotation0, rotations.reshape(-1, 3, 3))


def tilt_deg(relative: np.ndarray) -> np.ndarray:
    """How far (degrees) the torso's up axis has turned, from rotations (..., 3, 3) relative to
    its starting orientation: past ``FALL_TILT_DEG`` the robot fell."""
    return np.degrees(np.arccos(np.clip(relative[..., 2, 2], -1, 1)))


def measure(t: float, wall_s: float, moved_xy: np.ndarray, rotation0: np.ndarray, rotations: np.ndarray) -> RunResult:
    """The ``RunResult`` of a run of ``t`` s that moved the base by ``moved_xy`` with the torso
    orientations ``rotations`` (n, 3, 3) at its ticks: roll and pitch relative to the starting
    orientation ``rotation0`` (well defined when lying prone too), a fall past ``FALL_TILT_DEG`` and
    when it came (the end of the first tick past it; the ticks are evenly spread over ``t``)."""
    relative = rotation0.T[None] @ rotations
    rolls = np.arctan2(relative[:, 2, 1], relative[:, 2, 2])
    pitches = np.arcsin(np.clip(-relative[:, 2, 0], -1, 1))
    past = np.flatnonzero(tilt_deg(relative) > FALL_TILT_DEG)
    fell = bool(len(past))
    fall_time_s = float((past[0] + 1) * t / len(relative)) if fell else None
    distance = float(np.linalg.norm(moved_xy))
    return RunResult(t, wall_s, distance, float(moved_xy[0]), distance / t if t else 0.0,
                     math.degrees(float(np.ptp(np.unwrap(rolls)))) if len(rolls) else 0.0,
                     math.degrees(float(np.ptp(np.unwrap(pitches)))) if len(pitches) else 0.0, fell, fall_time_s)


def sample_postures(policy: Policy, times: list[float]) -> np.ndarray:
    """The policy's postures (len(times), n_joints) at motion times ``times``: one vectorised call
    when the policy has ``sample_many`` (keyframe motions), else one ``sample`` per time."""
    sample_many = getattr(policy, "sample_many", None)
    if sample_many is not None:
        return np.asarray(sample_many(times), dtype=float).reshape(len(times), -1)
    return np.array([policy.sample(x) for x in times]).reshape(len(times), -1)
