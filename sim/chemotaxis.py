"""Chemotaxis (thesis 6.2): a biased random walk in the motor command space, and its use as a
reactive player of a motion on the humanoid (6.2.7).  Qt-free.

Two update rules, each told the change of the quality of the state ``delta_quality`` (the thesis's
ΔA: positive when the robot got closer to its goal) and returning the next command ``u``:

- ``ChemotaxisV1`` (Eq. 6.1): ``u_t = u_{t-1} + alpha sgn(ΔA) u_{t-1}/|u_{t-1}| + beta eta_t``,
  ``eta_t ~ N(0, 1)`` per component;
- ``ChemotaxisV2`` (Eqs. 6.2-6.6): keep ``u`` while ``ΔA >= 0``, adding ``eta^i N(0, 1)`` to each
  component, and draw ``u`` uniformly from the command space otherwise; ``eta^i`` follows the
  variance rule: every second step it is multiplied by ``delta^i`` (``delta_0 = 1.1``), and
  ``delta^i`` is inverted when the two-sample variance ``(u_t - u_{t-1})^2 / 2`` did not decrease
  since two steps before.  ``adapt_eta=False`` keeps ``eta`` fixed, as the humanoid experiment does.

Both keep ``u`` inside the command space box ``[low, high]^m`` (the wheels' and servos' limits).
``u`` may carry leading batch axes (many robots or particles at once, ``sim.particles``), with
``delta_quality`` one value per robot; ``eta`` then is per component of each robot.

``ChemotaxisPlayer`` plays a motion ``M(t)`` this way (6.2.7): the goal is the motion subsampled
every ``T_q = 2^k * 3 ms`` (``M̄(t, T_q) = M(q T_q)`` for ``(q-1) T_q <= t < q T_q``), the distance
``A = |x(t) - M̄(t, T_q)|`` is measured on the sensed joint angles ``x(t)``, and ``ΔA`` is its
decrease between two control ticks.  The thesis does not say what the humanoid's ``u`` is.  We
tried two readings on the crawl: ``u`` = the servo targets, redrawn uniformly over the joint ranges
when ``A`` grows, thrashes (half the ticks redraw, ``A`` about 2.2 rad against 0.3 open loop); ``u``
= a joint velocity command (its particle test ``x_{t+1} = x_t + s u_t``) cannot keep up with the
crawl in 22 dimensions (``A`` grew past the distance of the held first posture).  So here ``u`` is
an offset on the motion's own targets, in the box
``[-offset_range_rad, offset_range_rad]^n``: the servos get ``M(t) + u`` (within the joint limits),
``u = 0`` is open-loop playback, and the walk bends the motion toward the subsampled goals.
"""

from __future__ import annotations

import numpy as np

from robot.backend import RobotState
from robot.policy import Policy

DELTA_0 = 1.1  # Eq. 6.3
CONTROL_TICK_S = 0.003  # Δ_T of 6.2.7: T_q = 2^k Δ_T
OFFSET_RANGE_RAD = 0.1  # the command space of the humanoid player: offsets of at most this much
ALPHA_OVER_BETA = 3.0  # v1: the best ratio for the undamaged robot (6.2.3)


class ChemotaxisV1:
    """Eq. 6.1: the next command continues (ΔA > 0) or reverses (ΔA < 0) the direction of the
    last one, plus ``beta`` times Gaussian noise; clipped to the command space ``[low, high]``."""

    def __init__(self, u0: np.ndarray, alpha: float, beta: float, rng: np.random.Generator,
                 low: float = -1.0, high: float = 1.0):
        self.u = np.clip(np.asarray(u0, dtype=float).copy(), low, high)
        if alpha < 0 or beta < 0:
            raise ValueError(f"alpha, beta: expected non-negative coefficients, found {alpha}, {beta}")
        self.alpha, self.beta, self.rng, self.low, self.high = alpha, beta, rng, low, high

    def step(self, delta_quality: float | np.ndarray) -> np.ndarray:
        norm = np.linalg.norm(self.u, axis=-1, keepdims=True)
        sign = np.sign(np.asarray(delta_quality, float))[..., None]
        bias = np.divide(sign * self.u, norm, out=np.zeros_like(self.u), where=norm > 0)
        noise = self.rng.standard_normal(self.u.shape)
        self.u = np.clip(self.u + self.alpha * bias + self.beta * noise, self.low, self.high)
        return self.u


class ChemotaxisV2:
    """Eqs. 6.2-6.6: keep the command while ΔA >= 0 (plus ``eta^i N(0, 1)`` per component), draw
    it uniformly from ``[low, high]^m`` otherwise; ``eta`` adapted by the variance rule unless
    ``adapt_eta`` is False.  ``t`` counts the steps taken (the thesis's time index of ``u_t``)."""

    def __init__(self, u0: np.ndarray, eta: float | np.ndarray, rng: np.random.Generator,
                 low: float = -1.0, high: float = 1.0, adapt_eta: bool = True, delta_0: float = DELTA_0):
        self.u = np.clip(np.asarray(u0, dtype=float).copy(), low, high)
        self.eta = np.broadcast_to(np.asarray(eta, dtype=float), self.u.shape).copy()
        if np.any(self.eta < 0) or delta_0 <= 0:
            raise ValueError(f"eta, delta_0: expected eta >= 0 and delta_0 > 0, found {eta}, {delta_0}")
        self.delta = np.full(self.u.shape, float(delta_0))
        self.rng, self.low, self.high, self.adapt_eta = rng, low, high, adapt_eta
        self.t = 0
        self._u_before = self.u.copy()  # u_{t-1}
        self._variance_before = np.full(self.u.shape, np.inf)  # sigma_{t-2}, at the last odd t

    def step(self, delta_quality: float | np.ndarray) -> np.ndarray:
        u, eta = self.u, self.eta
        better = (np.asarray(delta_quality, float) >= 0)[..., None]  # Eq. 6.2
        if better.all():
            following = u + eta * self.rng.standard_normal(u.shape)
        elif not better.any():
            following = self.rng.uniform(self.low, self.high, u.shape)
        else:
            following = np.where(better, u + eta * self.rng.standard_normal(u.shape),
                                 self.rng.uniform(self.low, self.high, u.shape))
        if self.adapt_eta and self.t % 2 == 1:
            variance = (u - self._u_before) ** 2 / 2  # Eq. 6.4, two samples
            flip = variance >= self._variance_before  # Eq. 6.5
            self.delta[flip] = 1.0 / self.delta[flip]
            self.eta = eta * self.delta  # Eq. 6.6
            self._variance_before = variance
        self._u_before = u
        self.u = np.clip(following, self.low, self.high)
        self.t += 1
        return self.u


def subsampled_goal_time(elapsed_s: float, period_s: float) -> float:
    """The time of the next sample of the motion subsampled every ``period_s``: ``q T_q`` for
    ``(q-1) T_q <= t < q T_q``."""
    return (np.floor(elapsed_s / period_s + 1e-9) + 1.0) * period_s


class ChemotaxisPlayer:
    """A reactive player (``robot.policy.ReactivePolicy``) of ``motion`` (6.2.7): each control
    tick ``act(t_s, state)`` measures ``A = |x(t) - M̄(t, T_q)|`` on the sensed posture, updates
    the offset ``u`` by the chosen rule, and returns the servo targets ``M(t) + u`` (``version`` 1
    or 2; ``k`` sets ``T_q = 2^k * 3 ms``; ``eta`` (rad) is v2's fixed or initial noise, and v1's
    ``beta`` with ``alpha = alpha_over_beta * beta``).  The walk starts at ``u = 0``.

    ``seed`` makes the random walk; ``reset()`` starts it again from the same seed.
    """

    def __init__(self, motion: Policy, lower_rad: np.ndarray, upper_rad: np.ndarray, version: int = 2,
                 k: int = 6, eta: float = 0.005, seed: int = 0, adapt_eta: bool = False,
                 offset_range_rad: float = OFFSET_RANGE_RAD, alpha_over_beta: float = ALPHA_OVER_BETA):
        if version not in (1, 2):
            raise ValueError(f"version: expected 1 or 2, found {version}")
        if not 0 <= k <= 16:
            raise ValueError(f"k: expected a whole number 0..16 (T_q = 2^k * 3 ms), found {k}")
        if not eta >= 0 or not offset_range_rad > 0:
            raise ValueError(f"eta, offset_range_rad: expected eta >= 0 and a positive range, found {eta}, "
                             f"{offset_range_rad}")
        self.motion = motion
        self.joint_names = list(motion.joint_names)
        self.lower_rad, self.upper_rad = np.asarray(lower_rad, float), np.asarray(upper_rad, float)
        self.version, self.k, self.eta, self.seed = version, k, float(eta), seed
        self.adapt_eta, self.offset_range_rad, self.alpha_over_beta = adapt_eta, offset_range_rad, alpha_over_beta
        self.period_s = (2 ** k) * CONTROL_TICK_S
        self.reset()

    @property
    def start_posture(self) -> np.ndarray:
        return np.clip(self.motion.sample(0.0), self.lower_rad, self.upper_rad)

    def reset(self) -> None:
        self._rng = np.random.default_rng(self.seed)
        u0, bound = np.zeros(len(self.joint_names)), self.offset_range_rad
        if self.version == 1:
            self.rule: ChemotaxisV1 | ChemotaxisV2 = ChemotaxisV1(
                u0, self.alpha_over_beta * self.eta, self.eta, self._rng, -bound, bound)
        else:
            self.rule = ChemotaxisV2(u0, self.eta, self._rng, -bound, bound, adapt_eta=self.adapt_eta)
        self._distance: float | None = None

    def goal(self, t_s: float) -> np.ndarray:
        """M̄(t, T_q): the motion's posture at the next subsampling instant."""
        return self.motion.sample(self.motion.playback_time(subsampled_goal_time(t_s, self.period_s)))

    def act(self, t_s: float, state: RobotState) -> np.ndarray:
        distance = float(np.linalg.norm(np.asarray(state.posture, float) - self.goal(t_s)))
        if self._distance is not None:
            self.rule.step(self._distance - distance)  # ΔA: how much closer the robot got
        self._distance = distance
        reference = self.motion.sample(self.motion.playback_time(t_s))
        return np.clip(reference + self.rule.u, self.lower_rad, self.upper_rad)
