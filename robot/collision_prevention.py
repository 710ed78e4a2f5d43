"""Self-collision prevention as thesis 5.4 does it: each joint in turn, in ID order (here the
robot model's joint order), is turned from the current posture toward its target in steps of
3 degrees as far as no step makes the parts collide, so a joint that is not in the way gets its
whole move; whether a posture collides is remembered in a direct-mapped cache of ``S = 27077``
entries addressed by the posture in whole degrees, at index f(Y) = (sum_j Y_j rho_j) mod S with
rho_j the j-th prime.  Qt-free.

The collision test is ``robot.collision.SelfCollision`` (the slightly larger cuboids of 5.4) on
the posture rounded to the cache's 1 degree.  A start that already collides cannot be judged by a
yes/no cache (every step from it collides too), so from such a start a joint moves freely: the
robot can leave a collision it is in.  ``PreventedPolicy`` plays any policy through it, one
prevention per control tick from the posture the last tick sent (the thesis's Y_current).
"""

from __future__ import annotations

import math

import numpy as np

STEP_RAD = math.radians(3.0)
CACHE_SIZE = 27077


def primes(count: int) -> np.ndarray:
    """The first ``count`` primes."""
    found: list[int] = []
    candidate = 2
    while len(found) < count:
        if all(candidate % p for p in found if p * p <= candidate):
            found.append(candidate)
        candidate += 1
    return np.array(found, dtype=np.int64)


class CollisionCache:
    """The direct-mapped cache of 5.4: a posture in whole degrees -> whether it collides."""

    def __init__(self, n_joints: int, size: int = CACHE_SIZE):
        self.size = size
        self.primes = primes(n_joints)
        self._address = np.zeros((size, n_joints), dtype=np.int64)
        self._filled = np.zeros(size, dtype=bool)
        self._value = np.zeros(size, dtype=bool)
        self.hits = self.misses = 0

    def index(self, degrees: np.ndarray) -> int:
        return int(np.dot(degrees, self.primes) % self.size)

    def lookup(self, degrees: np.ndarray) -> bool | None:
        """The cached answer for the posture ``degrees`` (whole degrees), None on a miss."""
        i = self.index(degrees)
        if self._filled[i] and np.array_equal(self._address[i], degrees):
            self.hits += 1
            return bool(self._value[i])
        self.misses += 1
        return None

    def store(self, degrees: np.ndarray, colliding: bool) -> None:
        i = self.index(degrees)
        self._address[i], self._filled[i], self._value[i] = degrees, True, colliding


class CollisionPrevention:
    """``prevent(current, target)``: the posture sent instead of ``target`` (module docstring);
    ``checker`` a ``robot.collision.SelfCollision`` of the robot."""

    def __init__(self, checker, step_rad: float = STEP_RAD, cache_size: int = CACHE_SIZE):
        self.checker, self.step_rad = checker, step_rad
        self.cache = CollisionCache(len(checker.robot.joint_names), cache_size)
        self.limited = 0  # joints stopped short of their target, over all calls

    def colliding(self, posture: np.ndarray) -> bool:
        degrees = np.rint(np.degrees(posture)).astype(np.int64)
        found = self.cache.lookup(degrees)
        if found is None:
            found = bool(self.checker.colliding(np.radians(degrees.astype(float))))
            self.cache.store(degrees, found)
        return found

    def prevent(self, current: np.ndarray, target: np.ndarray) -> np.ndarray:
        posture = np.array(current, dtype=float)
        target = np.asarray(target, dtype=float)
        free = not self.colliding(posture)
        for j in range(len(posture)):
            move = target[j] - posture[j]
            if move == 0.0:
                continue
            if not free:  # no yes/no answer can say which way out is better: the joint moves
                posture[j] = target[j]
                continue
            steps = math.ceil(abs(move) / self.step_rad - 1e-9)
            reached = posture[j]
            for k in range(1, steps + 1):
                trial = posture.copy()
                trial[j] = posture[j] + math.copysign(min(k * self.step_rad, abs(move)), move)
                if self.colliding(trial):
                    break
                reached = trial[j]
            if reached != target[j]:
                self.limited += 1
            posture[j] = reached
        return posture


class PreventedPolicy:
    """``policy`` (open loop) played through ``CollisionPrevention``: a ``ReactivePolicy`` whose
    targets at each tick are the policy's, turned joint by joint from the last tick's as far as no
    collision occurs.  ``checker``: the robot's ``SelfCollision`` (None: one is made at the first
    ``reset()``); made where it plays (``sim.cpg_trials`` makes one per worker process)."""

    def __init__(self, policy, robot, checker=None):
        self.policy, self.robot = policy, robot
        self.joint_names = list(policy.joint_names)
        self.start = getattr(policy, "start", "standing")
        self._checker = checker
        self.prevention: CollisionPrevention | None = None
        self._last: np.ndarray | None = None

    @property
    def start_posture(self) -> np.ndarray:
        return self.robot.clamp(self.policy.sample(0.0))

    @property
    def duration_s(self) -> float:
        return self.policy.duration_s

    def reset(self) -> None:
        if self.prevention is None:
            if self._checker is None:
                from robot.collision import SelfCollision

                self._checker = SelfCollision(self.robot)
            self.prevention = CollisionPrevention(self._checker)
        self._last = None

    def act(self, t_s: float, _state) -> np.ndarray:
        target = self.robot.clamp(self.policy.sample(self.policy.playback_time(t_s)))
        if self._last is None:
            self._last = self.start_posture
        self._last = self.prevention.prevent(self._last, target)
        return self._last
