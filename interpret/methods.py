"""Touch interpreters by name: ``make(name, n_sensors, n_joints, **options)``.  Qt-free.

Every method answers ``interpret(touch, context) -> delta`` and learns from ``teach(touch,
context, delta)`` (``teach_many`` for a batch from the meaning store), with ``touch`` (n_sensors,)
intensities in [0, 1], ``context`` (n_joints + 2,) = posture (rad) + (inclination, heading) as
built by ``context(posture, orientation)``, and ``delta`` (n_joints,) rad.  ``confidence(touch,
context)`` in [0, 1] says how well the taught examples cover the touch: 0 when nothing taught
applies, 0.63 for one taught example of the same touch in the same posture, towards 1 with
several.  The editor asks the user to show the meaning ("not sure: show me") below
``NOT_SURE_BELOW``: over the simulated teachers (13 % of the touches) 48 % of default's answers
below it were accepted by the teacher's judge, 86-92 % of those above it (benchmarks/interpreters.py
prints the table).

- ``kernel``: the thesis kernel (Eq. 3.3 with its omega), exactly (interpret.interpreter).
- ``ridge``: ridge regression L = (X^T X + alpha I)^-1 X^T Y, alpha = 0.1 (Eq. 3.4), on the raw
  input X = [touch, context], as the thesis does.
- ``nadaraya-watson``: a Gaussian kernel average over [touch, normalised context].
- ``default``: ours (interpret.local_meaning.LocalMeaning), the one the editor uses.

The methods store examples, not models, so switching a user's method means building the new one
from the same stored examples.  Options describe the body with plain arrays (see
interpret.robot_options); every method accepts them all and uses what it can.
"""

from __future__ import annotations

import numpy as np

from interpret.baselines import GaussianKernelInterpreter
from interpret.interpreter import TouchInterpreter, ridge_moments
from interpret.local_meaning import LocalMeaning

RIDGE_ALPHA = 0.1
NOT_SURE_BELOW = 0.05
OPTIONS = ("mirror", "opposite", "sensor_joints", "push_response")


class _Teachable:
    """``teach`` / ``teach_many`` / ``interpret_with_confidence`` on top of a TouchInterpreter's storage."""

    def teach(self, touch: np.ndarray, context: np.ndarray, delta: np.ndarray) -> None:
        self.add(touch, context, delta)

    def teach_many(self, touches: np.ndarray, contexts: np.ndarray, deltas: np.ndarray) -> None:
        self.add_many(touches, contexts, deltas)

    def interpret_with_confidence(self, touch: np.ndarray, context: np.ndarray) -> tuple[np.ndarray, float]:
        return self.interpret(touch, context), self.confidence(touch, context)


class KernelMethod(_Teachable, TouchInterpreter):
    """The thesis kernel, unchanged.  Confidence: 1 - exp(-sum of the kernel weights)."""

    name = "kernel"

    def confidence(self, touch: np.ndarray, context: np.ndarray) -> float:
        _, weights = self.weights(touch, context)
        return float(1 - np.exp(-np.sum(weights)))


class NadarayaWatsonMethod(_Teachable, GaussianKernelInterpreter):
    """Gaussian kernel average (bandwidth 1).  Confidence: 1 - exp(-sum of the kernel values)."""

    name = "nadaraya-watson"

    def weights(self, touch: np.ndarray, context: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """All examples and their normalised Gaussian weights."""
        if self.n_examples == 0:
            return np.zeros(0, dtype=np.int64), np.zeros(0)
        scale = self.spread()
        d2 = (np.sum((self.touches - np.asarray(touch, float)) ** 2, axis=1)
              + np.sum(((self.contexts - np.asarray(context, float)) / scale) ** 2, axis=1))
        k = np.exp(-(d2 - d2.min()) / (2 * self.bandwidth**2))
        return np.arange(self.n_examples), k / k.sum()

    def confidence(self, touch: np.ndarray, context: np.ndarray) -> float:
        if self.n_examples == 0:
            return 0.0
        scale = self.spread()
        d2 = (np.sum((self.touches - np.asarray(touch, float)) ** 2, axis=1)
              + np.sum(((self.contexts - np.asarray(context, float)) / scale) ** 2, axis=1))
        return float(1 - np.exp(-np.sum(np.exp(-d2 / (2 * self.bandwidth**2)))))


class RidgeMethod(_Teachable, TouchInterpreter):
    """Eq. 3.4 on the raw input [touch, context]; X^T X and X^T Y are accumulated as examples
    arrive, so teaching is O(d^2) and a query after teaching solves one d x d system.
    Confidence: the share of the pressed intensity on sensors pressed in some taught example."""

    name = "ridge"

    def __init__(self, n_sensors: int, n_joints: int, alpha: float = RIDGE_ALPHA):
        super().__init__(n_sensors, n_joints)
        self.alpha = alpha
        size = n_sensors + self.n_context
        self._gram = np.zeros((size, size))
        self._cross = np.zeros((size, n_joints))
        self._seen = np.zeros(n_sensors, dtype=bool)
        self._map: np.ndarray | None = None

    def add_many(self, touches, contexts, deltas) -> np.ndarray:
        touches, contexts, deltas, pressed = self._validated(touches, contexts, deltas)
        first = self.n_examples
        masks = super().add_many(touches, contexts, deltas, checked=True, pressed=pressed)
        rows = slice(first, self.n_examples)  # the stored contiguous copies multiply fastest
        gram, cross = ridge_moments(self._touches[rows], self._contexts[rows], self._deltas[rows], pressed)
        self._gram += gram
        self._cross += cross
        self._seen[pressed.sensors] = True
        self._map = None
        return masks

    def interpret(self, touch: np.ndarray, context: np.ndarray) -> np.ndarray:
        if self.n_examples == 0:
            return np.zeros(self.n_joints)
        if self._map is None:
            self._map = np.linalg.solve(self._gram + self.alpha * np.eye(len(self._gram)), self._cross)
        x = np.concatenate([np.asarray(touch, float).reshape(self.n_sensors),
                            np.asarray(context, float).reshape(self.n_context)])
        return x @ self._map

    def weights(self, touch: np.ndarray, context: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Every taught example shapes the linear map: all indices, weight 1."""
        return np.arange(self.n_examples), np.ones(self.n_examples)

    def confidence(self, touch: np.ndarray, context: np.ndarray) -> float:
        touch = np.asarray(touch, float)
        total = float(touch.sum())
        return float(touch[self._seen].sum() / total) if total > 0 else 0.0


class DefaultMethod(LocalMeaning):
    name = "default"


METHODS = {"default": DefaultMethod, "kernel": KernelMethod, "ridge": RidgeMethod,
           "nadaraya-watson": NadarayaWatsonMethod}


def make(name: str, n_sensors: int, n_joints: int, **options):
    """A new, empty interpreter of method ``name`` (one of ``METHODS``).

    Options (all optional; ``interpret.robot_options.robot_options(robot)`` builds them):
    ``mirror=(sensor_perm, joint_perm, joint_sign)``, ``opposite`` (n_sensors,) the opposite face
    of each sensor, ``sensor_joints`` (n_sensors, n_joints)
    bool, ``push_response(posture, sensors) -> (len(sensors), n_joints)``.  Methods that cannot
    use an option ignore it; an unknown option is an error.
    """
    if name not in METHODS:
        raise ValueError(f"interpreter method {name!r}: expected one of {', '.join(METHODS)}")
    unknown = sorted(set(options) - set(OPTIONS))
    if unknown:
        raise ValueError(f"interpreter option {unknown[0]!r}: expected one of {', '.join(OPTIONS)}")
    if n_sensors < 1 or n_joints < 1:
        raise ValueError(f"interpreter: expected at least one sensor and one joint, got {n_sensors} and {n_joints}")
    if name == "default":
        return DefaultMethod(n_sensors, n_joints, **options)
    return METHODS[name](n_sensors, n_joints)
