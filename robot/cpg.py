"""Periodic motions made of coupled Hopf oscillators (thesis 5.2): a central pattern generator.

One oscillator per joint and a clock oscillator z_0 in a star, the clock driving the others
(Eqs. 5.1-5.3)::

    dz_j/dt = gamma (mu_j - |z_j|^2) z_j + i p_j omega_0 z_j + w exp(i phi_j) z_0^p_j
    m_j     = Re z_j + o_j

with mu_0 = 1, w = 0.1, gamma = 1000 and z_0 = exp(i omega_0 t).  The output of joint j settles
to o_j + r_j cos(p_j omega_0 t + phi_j), r_j the positive root of r^3 - mu_j r - w / gamma = 0
(about sqrt(mu_j); mu is the squared radius).
How an oscillator with no amplitude behaves is the motion's ``rest``.  ``"follows"`` is the
thesis's network: the clock's pull alone swings it by (w / gamma)^(1/3), 2.7 degrees either side,
so a network with every mu 0 never stands still (the experiments, and every version 1 file).
``"holds"`` (what the editor's New CPG motion makes) holds its offset: the swing fades in over
0 <= mu < ``AMPLITUDE_FADE`` (the output is o_j + g(mu_j) Re z_j, g rising linearly from 0 to 1),
and from mu >= ``AMPLITUDE_FADE`` on (every amplitude a touch gives: its step is pi/12) the output
is the thesis's.  The state z_j runs the same either way, so a joint given an amplitude later
swings from the clock's phase at once.

Integration: in the frame that turns with the forcing, y_j = z_j exp(-i p_j theta_0), the network
is autonomous, dy/dt = gamma (mu - |y|^2) y + w exp(i phi); one backward Euler step of it solves a
cubic in |y| whose positive root is unique, so the step is stable for any step length (gamma is
stiff: 2 gamma mu ~ 500 /s) and its fixed point is the exact steady state.  The rotation itself
is exact.  ``CpgState`` is the running network whose parameters may change between steps (the
editor while it runs); ``CpgMotion.sample(t)`` integrates from the resting state on a fixed grid,
so a policy's output at t is the same whatever was asked before.  Qt-free.  Format: docs/cpg-format.md.
"""

from __future__ import annotations

import dataclasses
import math
import threading
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from robot.formats.file_fields import (  # the reader's bounds
    MAX_ANGLE_RAD,
    MAX_SPEED,
    MIN_SPEED,
    number_argument,
    shown,
)

GAMMA = 1000.0  # speed of recovery after a perturbation (thesis 5.2)
COUPLING = 0.1  # w: strength of the clock's pull on every joint oscillator
CLOCK_MU = 1.0  # mu_0: the clock runs on the unit circle
AMPLITUDE_FADE = 0.01  # mu (rad^2) below which the output's swing fades to none at mu = 0
DEFAULT_BASE_FREQUENCY = 2 * math.pi / 5  # omega_0 of the resting network: a 5 s period
# (the thesis's final omega_0 values 1.256, 3.256 and 5.256 are this plus whole Delta_omega0 steps)
SAMPLE_STEP_S = 0.01  # the fixed grid ``CpgMotion.sample`` integrates on (sim/run.py's control period)
MAX_MULTIPLE = 20
MAX_BASE_FREQUENCY = 100.0  # rad/s
MAX_AMPLITUDE = 10.0  # mu (rad^2)
STARTS = ("standing", "prone")
RESTS = ("follows", "holds")  # an oscillator with no amplitude follows the clock (the thesis) or holds its offset
_NEWTON_STEPS = 100



def _finite(value: Any, where: str, low: float = -math.inf, high: float = math.inf) -> float:
    return number_argument(value, where, f"a finite number from {low:g} to {high:g}", low, high)


@dataclass(frozen=True)
class Oscillator:
    """The parameters of one joint's oscillator.

    Parameters
    ----------
    offset : o_j (rad), the angle the joint oscillates around
    amplitude : mu_j (rad^2), the squared radius: the output swings by about sqrt(mu_j) either side
    phase : phi_j (rad), the lead of this joint over the clock
    multiple : p_j, the joint oscillates at p_j times the base frequency
    """

    offset: float = 0.0
    amplitude: float = 0.0
    phase: float = 0.0
    multiple: int = 1

    def __post_init__(self) -> None:
        _finite(self.offset, "offset", -MAX_ANGLE_RAD, MAX_ANGLE_RAD)
        _finite(self.amplitude, "amplitude", 0.0, MAX_AMPLITUDE)
        _finite(self.phase, "phase", -1e6, 1e6)
        if isinstance(self.multiple, bool) or not isinstance(self.multiple, (int, np.integer)) \
                or not 1 <= self.multiple <= MAX_MULTIPLE:
            raise ValueError(f"multiple: expected a whole number from 1 to {MAX_MULTIPLE}, "
                             f"found {shown(self.multiple)}")
        object.__setattr__(self, "multiple", int(self.multiple))
        for name in ("offset", "amplitude", "phase"):
            object.__setattr__(self, name, float(getattr(self, name)))

    @property
    def radius(self) -> float:
        """The steady radius r of this oscillator driven by the clock (the output's half swing in a
        motion whose ``rest`` is "follows"; see ``CpgMotion.half_swing``)."""
        return float(steady_radius(np.array([self.amplitude]))[0])


def swing_gain(mu: np.ndarray) -> np.ndarray:
    """g(mu): how much of an oscillator's swing reaches its output (0 at mu = 0, 1 from
    ``AMPLITUDE_FADE`` on)."""
    return np.minimum(1.0, np.asarray(mu, dtype=float) / AMPLITUDE_FADE)


def steady_radius(mu: np.ndarray) -> np.ndarray:
    """The positive root r of r^3 - mu r - w / gamma = 0: the steady radius of a joint oscillator
    locked to the clock (radial growth gamma (mu - r^2) r balances the forcing w)."""
    return _cubic_root(np.ones_like(mu, dtype=float), -np.asarray(mu, dtype=float),
                       np.full(np.shape(mu), COUPLING / GAMMA))


def _cubic_root(a: np.ndarray | float, c: np.ndarray, d: np.ndarray, start: np.ndarray | None = None) -> np.ndarray:
    """The positive root of a rho^3 + c rho - d = 0 (a > 0, d >= 0), by Newton's method.

    The root is unique and lies right of s = sqrt(max(-c / a, 0)), where the cubic is convex and
    rising; from there (or from ``start``, the last step's radius, when it is further right) the
    first step lands right of the root and the next ones fall to it monotonically."""
    floor = np.sqrt(np.maximum(-c / a, 0.0))
    rho = floor + np.cbrt(d / a) if start is None else np.maximum(start, floor)
    for _ in range(_NEWTON_STEPS):
        rho2 = rho * rho
        step = ((a * rho2 + c) * rho - d) / (3 * a * rho2 + c + 1e-300)
        rho = rho - step
        if np.abs(step).max() <= 1e-13:
            break
    return np.maximum(rho, 0.0)


def _parameters(motion: CpgMotion) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    cached = motion._cache.get("parameters")
    if cached is None:
        oscillators = motion.oscillators
        cached = (np.array([o.offset for o in oscillators]), np.array([o.amplitude for o in oscillators]),
                  np.array([o.phase for o in oscillators]), np.array([o.multiple for o in oscillators], dtype=float))
        motion._cache["parameters"] = cached
    return cached


def _gain(motion: CpgMotion) -> np.ndarray | float:
    """How much of each oscillator's swing reaches its output (``rest``)."""
    cached = motion._cache.get("gain")
    if cached is None:
        cached = 1.0 if motion.rest == "follows" else swing_gain(_parameters(motion)[1])
        motion._cache["gain"] = cached
    return cached


class CpgState:
    """The running network: the clock phase and the joint oscillators' states z_j, advanced by
    ``step(motion, dt)`` with whatever parameters the motion has at that moment.

    ``dt`` is motion time (wall-clock time times the motion's speed).  Not thread-safe: one owner.
    """

    def __init__(self, motion: CpgMotion):
        n = len(motion.oscillators)
        self.time_s = 0.0
        self.clock_phase = 0.0  # theta_0, unwrapped; z_0 = exp(i theta_0)
        self.z = np.zeros(n, dtype=complex)  # the resting state
        self._joint_phase = np.zeros(n)  # unwrapped angle of each z_j

    def copy(self) -> CpgState:
        other = CpgState.__new__(CpgState)
        other.time_s, other.clock_phase = self.time_s, self.clock_phase
        other.z, other._joint_phase = self.z.copy(), self._joint_phase.copy()
        return other

    def step(self, motion: CpgMotion, dt: float) -> np.ndarray:
        """Advance by ``dt`` s (one backward Euler step in the turning frame, stable for any dt)
        and return the outputs m_j."""
        if len(motion.oscillators) != len(self.z):
            raise ValueError(f"the network has {len(self.z)} oscillators; the motion has {len(motion.oscillators)}")
        if dt < 0 or not math.isfinite(dt):
            raise ValueError(f"dt: expected a finite time step >= 0 s, found {dt!r}")
        if dt == 0:
            return self.output(motion)
        _, mu, phi, p = _parameters(motion)
        theta = self.clock_phase
        y = self.z * np.exp(-1j * p * theta)
        b = y + dt * COUPLING * np.exp(1j * phi)
        size = np.abs(b)
        rho = _cubic_root(dt * GAMMA, 1.0 - dt * GAMMA * mu, size, np.abs(y))
        y_new = np.where(size > 0, b * (rho / np.where(size > 0, size, 1.0)), 0.0)
        # the angle of z_j advances by p_j times the clock's plus its (small) turn in the turning frame,
        # both frames taken with the p_j of this step, so a changed multiple does not jump the phase
        turned = np.angle(np.where(y != 0, y_new * np.conj(y), y_new))  # from rest: the first angle
        advance = motion.base_frequency * dt
        self._joint_phase += p * advance + turned
        self.clock_phase = theta + advance
        self.z = y_new * np.exp(1j * p * self.clock_phase)
        self.time_s += dt
        return self.output(motion)

    def output(self, motion: CpgMotion) -> np.ndarray:
        """The joint targets m_j = Re z_j + o_j (rad; the swing faded as ``motion.rest`` says)."""
        return _gain(motion) * self.z.real + _parameters(motion)[0]

    def phase(self, j: int) -> float:
        """The unwrapped phase (rad) of joint oscillator ``j``, or of the clock for ``j = -1``:
        a press's duration is measured as the phase its joint advances meanwhile (thesis 5.3)."""
        if j == -1:
            return float(self.clock_phase)
        return float(self._joint_phase[j])

    def value(self, j: int) -> complex:
        """z_j, the state of joint oscillator ``j`` (complex)."""
        return complex(self.z[j])


@dataclass(frozen=True)
class CpgMotion:
    """A periodic motion: one oscillator per joint, driven by a clock at ``base_frequency``.

    A ``Policy``: ``sample(t)`` is the output after integrating from the resting network for the
    motion time t, so an open-loop run is deterministic.  Immutable: every edit returns a new
    motion (``with_oscillator``, ``with_base_frequency``).

    Parameters
    ----------
    joint_names : the joints, in the robot's order
    oscillators : one per joint
    base_frequency : omega_0 (rad/s)
    speed : playback speed factor (motion time runs ``speed`` times wall-clock time)
    robot, name : what the file says it was made for and calls it
    start : ``standing`` or ``prone`` (lying on its belly, as a crawl starts)
    rest : ``follows`` (the thesis's network) or ``holds``: whether an oscillator with no amplitude
        follows the clock by the coupling's 2.7 degrees or holds its offset
    """

    joint_names: tuple[str, ...]
    oscillators: tuple[Oscillator, ...]
    base_frequency: float = DEFAULT_BASE_FREQUENCY
    speed: float = 1.0
    robot: str = ""
    name: str = ""
    start: str = "standing"
    rest: str = "follows"
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False, hash=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "joint_names", tuple(self.joint_names))
        object.__setattr__(self, "oscillators", tuple(self.oscillators))
        if len(set(self.joint_names)) != len(self.joint_names):
            raise ValueError("joint_names: a joint is listed twice")
        if len(self.oscillators) != len(self.joint_names):
            raise ValueError(f"oscillators: expected one per joint ({len(self.joint_names)}), "
                             f"found {len(self.oscillators)}")
        if not all(isinstance(o, Oscillator) for o in self.oscillators):
            raise ValueError("oscillators: expected Oscillator objects")
        object.__setattr__(self, "base_frequency",
                           _finite(self.base_frequency, "base_frequency", 1e-6, MAX_BASE_FREQUENCY))
        object.__setattr__(self, "speed", _finite(self.speed, "speed", MIN_SPEED, MAX_SPEED))
        if self.start not in STARTS:
            raise ValueError(f"start: expected one of {', '.join(STARTS)}, found {self.start!r}")
        if self.rest not in RESTS:
            raise ValueError(f"rest: expected one of {', '.join(RESTS)}, found {self.rest!r}")
        self._cache["lock"] = threading.Lock()

    def __reduce__(self):  # the sample cache (and its lock) stays behind
        return (CpgMotion, (self.joint_names, self.oscillators, self.base_frequency, self.speed, self.robot,
                            self.name, self.start, self.rest))

    @classmethod
    def resting(cls, joint_names: Sequence[str], base_frequency: float = DEFAULT_BASE_FREQUENCY,
                **fields: Any) -> CpgMotion:
        """The network a user starts from (thesis 5.2): mu = 0, p = 1, phi = 0, o = 0 everywhere."""
        return cls(tuple(joint_names), tuple(Oscillator() for _ in joint_names), base_frequency, **fields)

    # -- the Policy protocol -------------------------------------------------------------------

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    @property
    def loop(self) -> bool:
        return True

    @property
    def period_s(self) -> float:
        """One period of the clock, 2 pi / omega_0 (s of motion time)."""
        return 2 * math.pi / self.base_frequency

    @property
    def duration_s(self) -> float:
        return self.period_s

    def playback_time(self, elapsed_s: float) -> float:
        """Motion time after ``elapsed_s`` of playback: the network runs on (no wrap-around: its
        output is periodic once it has settled, and settling is part of the motion)."""
        return max(0.0, elapsed_s) * self.speed

    def sample(self, t: float) -> np.ndarray:
        return self.sample_many([t])[0]

    def sample_many(self, times: Sequence[float]) -> np.ndarray:
        """Outputs (len(times), n_joints) at motion times ``times`` (s), integrated from rest on the
        fixed grid of ``SAMPLE_STEP_S`` steps (plus one partial step to each time)."""
        times = np.asarray(times, dtype=float).reshape(-1)
        if not np.all(np.isfinite(times)):
            raise ValueError("times: expected finite motion times")
        out = np.empty((len(times), self.n_joints))
        with self._cache["lock"]:
            for k in np.argsort(times, kind="stable"):
                out[k] = self._sample_locked(max(0.0, float(times[k])))
        return out

    def _sample_locked(self, t: float) -> np.ndarray:
        grid = math.floor(t / SAMPLE_STEP_S + 1e-9)
        cached = self._cache.get("grid")
        if cached is None or cached[0] > grid:
            cached = (0, CpgState(self))
        index, state = cached
        while index < grid:
            state.step(self, SAMPLE_STEP_S)
            index += 1
        self._cache["grid"] = (index, state)
        rest = t - grid * SAMPLE_STEP_S
        if rest <= 1e-12:
            return state.output(self)
        return state.copy().step(self, rest)

    # -- the steady state (the timeline's one period) -------------------------------------------

    def steady_output(self, clock_phases: Sequence[float] | np.ndarray) -> np.ndarray:
        """The settled outputs (len(phases), n_joints) at the given clock phases theta_0 (rad):
        o_j + r_j cos(p_j theta_0 + phi_j)."""
        theta = np.asarray(clock_phases, dtype=float).reshape(-1, 1)
        offset, mu, phi, p = _parameters(self)
        return offset + _gain(self) * steady_radius(mu) * np.cos(p * theta + phi)

    def period_samples(self, n: int) -> np.ndarray:
        """One settled period, (n, n_joints), at clock phases 2 pi k / n."""
        return self.steady_output(2 * math.pi * np.arange(n) / n)

    # -- edits (each returns a new motion) -------------------------------------------------------

    def with_oscillator(self, j: int, **changes: Any) -> CpgMotion:
        """This motion with joint ``j``'s oscillator changed (``offset``, ``amplitude``, ``phase``,
        ``multiple``)."""
        oscillators = list(self.oscillators)
        oscillators[j] = dataclasses.replace(oscillators[j], **changes)
        return dataclasses.replace(self, oscillators=tuple(oscillators))

    def with_base_frequency(self, base_frequency: float) -> CpgMotion:
        return dataclasses.replace(self, base_frequency=base_frequency)

    def with_speed(self, speed: float) -> CpgMotion:
        return dataclasses.replace(self, speed=speed)

    def index(self, joint: str) -> int:
        return self.joint_names.index(joint)
