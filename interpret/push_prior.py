"""PushPrior: the body's push response as a prior for a touch interpreter.  Qt-free.

``push(posture, sensors) -> (len(sensors), n_joints)`` says how the joints of a compliant body
would turn per unit inward push on each sensor in that posture (``RobotModel.push_responses``).
Taught examples are compared with the push response r of their touch in their posture: the
scale is the median over them of <delta, r> / |r|^2, and the response counts (``weight``) as far
as it explains the taught changes, from ``EXPLAINED[0]`` of their squared size to fully from
``EXPLAINED[1]``, times n / (n + ``EVIDENCE``) for n examples compared (docs/local-meaning.md,
item 8, has the shares the simulated teachers explain, which place the thresholds).

Before anything is taught, the response answers alone at ``PRIOR_PEAK_RAD`` per full press on the
median face (``empty_answer``): a new user's first press on the chest leans the robot back; the
first taught example then decides, as above, whether it keeps counting.  ``scaled`` gives the
response at the fitted scale (the prior's before any comparison) for the editor's alternatives.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

EXPLAINED = (0.6, 0.9)  # share of the taught changes the push response explains: from where it counts to fully
EVIDENCE = 10  # examples compared at which it counts half as much as it will
PRIOR_PEAK_RAD = 0.35  # before any example: a full press on the median face turns its most moved joint this far


class ResponseMoments(NamedTuple):
    """Sums over the taught examples compared with the push response r of their touch."""

    size: float = 0.0  # of |delta|^2
    along: float = 0.0  # of <r, delta>
    power: float = 0.0  # of |r|^2

    def add(self, size: float, along: float, power: float) -> ResponseMoments:
        return ResponseMoments(self.size + size, self.along + along, self.power + power)


class PushPrior:
    """Compares taught examples with the push response and answers touches with it."""

    def __init__(self, push, n_joints: int):
        if not callable(push):
            raise ValueError("push_response: expected a function (posture, sensors) -> responses")
        self._push = push
        self.n_joints = n_joints
        self._scales: list[float] = []  # per example compared: <delta, r> / |r|^2
        self._sums = ResponseMoments()
        self._fit: tuple[float, float] | None = None  # (scale, weight), dropped when an example is added
        self._prior_scale: float | None = None  # made at the first empty answer

    def responses(self, posture: np.ndarray, sensors: np.ndarray) -> np.ndarray | None:
        """(len(sensors), n_joints), or None when the function gives no finite answer of that shape."""
        responses = np.asarray(self._push(np.asarray(posture, float), sensors), dtype=float)
        if responses.shape != (len(sensors), self.n_joints) or not np.all(np.isfinite(responses)):
            return None
        return responses

    def compare(self, touch: np.ndarray, posture: np.ndarray, delta: np.ndarray) -> None:
        """Compare one taught example (touch (n_sensors,), its posture, its change) with the response."""
        sensors = np.flatnonzero(touch)
        responses = self.responses(posture, sensors) if len(sensors) else None
        if responses is None:
            return
        along = touch[sensors] @ responses
        power, size = float(along @ along), float(delta @ delta)
        if power <= 1e-18 or size <= 1e-18:
            return
        self._scales.append(float(along @ delta) / power)
        self._sums = self._sums.add(size, float(along @ delta), power)
        self._fit = None

    def fit(self) -> tuple[float, float]:
        """(scale, weight in [0, 1])."""
        if self._fit is None:
            scale, weight = 0.0, 0.0
            if self._scales:
                scale = max(0.0, float(np.median(self._scales)))
                size, along, power = self._sums.size, self._sums.along, self._sums.power
                explained = 1 - (size - 2 * scale * along + scale**2 * power) / size
                low, high = EXPLAINED
                count = len(self._scales)
                weight = float(np.clip((explained - low) / (high - low), 0.0, 1.0)) * count / (count + EVIDENCE)
            self._fit = (scale, weight)
        return self._fit

    def prior_scale(self, posture: np.ndarray, n_sensors: int) -> float:
        """The scale before any comparison: ``PRIOR_PEAK_RAD`` over the median, over the faces a
        push moves, of the largest joint response (in ``posture``, computed once)."""
        if self._prior_scale is None:
            responses = self.responses(posture, np.arange(n_sensors))
            peaks = np.max(np.abs(responses), axis=1) if responses is not None else np.zeros(0)
            peaks = peaks[peaks > 1e-9]
            self._prior_scale = PRIOR_PEAK_RAD / float(np.median(peaks)) if len(peaks) else 0.0
        return self._prior_scale

    def scaled(self, touch: np.ndarray, posture: np.ndarray) -> np.ndarray | None:
        """(n_joints,): the response to ``touch`` at the fitted scale (the prior's when nothing was
        compared yet), whatever its weight; None without a finite response."""
        sensors = np.flatnonzero(touch)
        responses = self.responses(posture, sensors) if len(sensors) else None
        if responses is None:
            return None
        scale = self.fit()[0] if self._scales else self.prior_scale(posture, len(touch))
        return scale * (touch[sensors] @ responses)

    def empty_answer(self, touch: np.ndarray, posture: np.ndarray) -> np.ndarray:
        """(n_joints,): the answer to ``touch`` of an interpreter taught nothing: ``scaled``, its
        largest joint change at most ``PRIOR_PEAK_RAD`` times the hardest press (a long lever,
        such as the torso over the feet, would turn the ankles far)."""
        answer = self.scaled(touch, posture)
        if answer is None:
            return np.zeros(self.n_joints)
        peak, allowed = float(np.max(np.abs(answer), initial=0.0)), PRIOR_PEAK_RAD * float(np.max(touch, initial=0.0))
        return answer * (allowed / peak) if peak > allowed else answer

    def answers(self, touch: np.ndarray, posture: np.ndarray) -> tuple[float, np.ndarray] | None:
        """(weight, (n_sensors, n_joints): the scaled response to each pressed sensor of ``touch``),
        or None when the response does not count (yet)."""
        scale, weight = self.fit()
        sensors = np.flatnonzero(touch)
        if weight <= 0 or not len(sensors):
            return None
        responses = self.responses(posture, sensors)
        if responses is None:
            return None
        out = np.zeros((len(touch), self.n_joints))
        out[sensors] = scale * touch[sensors, None] * responses
        return weight, out
