"""The speed-dependent servo noise of thesis 6.1.4.3, which gets a robot unstuck on rough ground:
Gaussian noise on the target angles whose standard deviation eta(v) falls with the robot's speed
v (6.1.4), and the open-loop player with that noise the thesis compares the graph player against
(linear transitions every t_T = 45 ms between noisy postures of the nominal motion).  Qt-free.

The speed needs the centre of mass (``RobotState.com``, given by the simulation).  Without it (a
real robot without motion capture) the speed is unknown and counts as 0: the noise is alpha.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

from robot.policy import Policy, is_reactive

SPEED_WINDOW_S = 4.0  # T of the speed v(t), thesis 6.1.4
NOISY_STEP_S = 0.045  # t_T: the graph player's mean transition time the thesis measured


@dataclass(frozen=True)
class SpeedNoise:
    """eta(v): the standard deviation (rad) of the target noise at speed v, piecewise linear
    (thesis 6.1.4.3, the constants its genetic algorithm found; speeds in cm/s).

    The thesis prints the third piece as beta + (v - v_beta) / (v_beta - v_gamma) (gamma - beta),
    which runs away from gamma; the continuous function it describes divides by (v_gamma - v_beta),
    which is what is used here.
    """

    alpha_rad: float = 0.035
    beta_rad: float = 0.014
    gamma_rad: float = 0.0064
    v_alpha_cm_s: float = 3.8
    v_beta_cm_s: float = 5.9
    v_gamma_cm_s: float = 6.4

    def std_rad(self, speed_m_s: float) -> float:
        v = 100.0 * speed_m_s
        if v <= self.v_alpha_cm_s:
            return self.alpha_rad
        if v <= self.v_beta_cm_s:
            return self.alpha_rad + (v - self.v_alpha_cm_s) / (self.v_beta_cm_s - self.v_alpha_cm_s) * (
                self.beta_rad - self.alpha_rad)
        if v <= self.v_gamma_cm_s:
            return self.beta_rad + (v - self.v_beta_cm_s) / (self.v_gamma_cm_s - self.v_beta_cm_s) * (
                self.gamma_rad - self.beta_rad)
        return self.gamma_rad


class SpeedMeter:
    """The speed v(t) of thesis 6.1.4: the distance between the mean centre of mass over the last
    ``window_s`` and over the ``window_s`` before, divided by ``window_s`` (the swings of a crawl
    average out).  Until two windows have been seen, two halves of what has been seen are used.
    (The thesis's formula divides the difference of the two integrals by T once, which gives a
    length; dividing the difference of the means by T gives the velocity it names.)"""

    def __init__(self, window_s: float = SPEED_WINDOW_S):
        self.window_s = window_s
        self.reset()

    def reset(self) -> None:
        self._times: list[float] = []
        self._sums: list[np.ndarray] = []  # running sums of the positions, for window means in O(1)

    def add(self, t_s: float, com: np.ndarray | None) -> None:
        if com is None:
            return
        com = np.asarray(com, dtype=float)
        self._times.append(t_s)
        self._sums.append(com + (self._sums[-1] if self._sums else 0.0))

    def speed_m_s(self) -> float:
        if len(self._times) < 3:
            return 0.0
        now = self._times[-1]
        half = min(self.window_s, (now - self._times[0]) / 2)
        if half <= 0:
            return 0.0
        middle = self._index(now - half)
        first = self._index(now - 2 * half)
        last = len(self._times) - 1
        if not first < middle < last:
            return 0.0
        recent = (self._sums[last] - self._sums[middle]) / (last - middle)
        before = (self._sums[middle] - self._sums[first]) / (middle - first)
        return float(np.linalg.norm(recent - before)) / half

    def _index(self, t_s: float) -> int:
        return min(len(self._times) - 1, bisect.bisect_left(self._times, t_s - 1e-9))


class NoisyOpenLoop:
    """The open-loop motion with the noise of 6.1.4.3, a ``ReactivePolicy`` (the noise follows the
    sensed speed): every ``step_s`` a posture of the nominal motion plus Gaussian noise of standard
    deviation eta(v), and linear transitions between them."""

    def __init__(self, policy: Policy, seed: int = 0, noise: SpeedNoise | None = None, step_s: float = NOISY_STEP_S):
        if is_reactive(policy):
            raise ValueError(f"NoisyOpenLoop: expected an open-loop policy, found {type(policy).__name__}")
        self.policy = policy
        self.joint_names = list(policy.joint_names)
        self.seed = seed
        self.noise = noise or SpeedNoise()
        self.step_s = step_s
        self.meter = SpeedMeter()
        self.reset()

    @property
    def start_posture(self) -> np.ndarray:
        return self.policy.sample(0.0)

    @property
    def duration_s(self) -> float:
        return self.policy.duration_s

    @property
    def loop(self) -> bool:
        return self.policy.loop

    @property
    def start(self) -> str:
        return getattr(self.policy, "start", "standing")

    def playback_time(self, elapsed_s: float) -> float:
        return self.policy.playback_time(elapsed_s)

    def reset(self) -> None:
        self._rng = np.random.default_rng(self.seed)
        self.meter.reset()
        self._segment = -1
        self._from = self._to = self.start_posture

    def act(self, t_s: float, state) -> np.ndarray:
        self.meter.add(t_s, state.com)
        segment = math.floor(t_s / self.step_s + 1e-9)
        while self._segment < segment:
            self._segment += 1
            self._from = self._to
            self._to = self._noisy((self._segment + 1) * self.step_s)
        s = (t_s - self._segment * self.step_s) / self.step_s
        return self._from + s * (self._to - self._from)

    def _noisy(self, t_s: float) -> np.ndarray:
        nominal = self.policy.sample(self.policy.playback_time(t_s))
        return nominal + self._rng.standard_normal(len(nominal)) * self.noise.std_rad(self.meter.speed_m_s())


def with_noise(policy, seed: int):
    """``policy`` played with the noise of 6.1.4.3 drawn from ``seed``: the open-loop policy as a
    ``NoisyOpenLoop``, a reactive one by its own ``with_noise(seed)`` (the graph player)."""
    if hasattr(policy, "with_noise"):
        return policy.with_noise(seed)
    if is_reactive(policy):
        raise ValueError(f"{type(policy).__name__}: this reactive policy has no noise of its own (with_noise)")
    return NoisyOpenLoop(policy, seed)
