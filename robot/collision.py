"""Self-collision on the robot model (thesis 5.4): which parts would touch at a posture, and how
far a move can go before they do.  MuJoCo's collision detection on a private MjData; pairs that
already touch at the default posture (parts that sit against each other by design) are ignored.

A move is checked along its path, not only at its end: every backend moves linearly in joint
space, so the straight segment is sampled in steps of at most ``PATH_STEP_RAD`` on every joint
and the move stops short of the first sample in contact (refined by bisection between the last
free sample and it).  The thesis steps 3 degrees; 1 degree is stricter: at 3 degrees an arm
grazing the body over a 2 degree window was missed in 2 of 3 random moves through it, at 1 degree
in none of 9 (each check is ~15 us, so a 135 degree jump costs ~2 ms).

A move that starts in contact (a simulated arm pressed into the thigh, a robot powered on where a
hand left it) is allowed as far as the contact never gets worse along the way: no pair of parts
joins those in contact, and their penetration (the sum over the pairs of the deepest overlap of
the enlarged cuboids) never grows beyond the least seen so far by more than ``DEPTH_SLACK_M``.
So a move out of the contact, or one that leaves it as it is (another limb), always goes; one
that presses further in stops where it would.

The parts are the robot's cuboids: its box geoms, or on any other body the cuboid fitted around
its geoms (``robot.skin_fit``), enlarged by ``MARGIN_M`` on every side (thesis 5.4: "slightly
bigger cuboids").  The check runs on a private copy of the model in which only the parts collide
(a fitted cuboid, which in the simulation meets only the ground, meets the other parts here;
the body's own capsules or meshes are left out), and parts of the same body or of a parent and
its child (neighbours joined by one joint, which touch at the joint by construction) never count,
whatever the model's ``filterparent`` flag says.  Qt-free."""

from __future__ import annotations

import copy
import math
import threading
from dataclasses import dataclass

import mujoco
import numpy as np

from robot.model import RobotModel
from robot.skin_fit import SKIN_CONTYPE

MARGIN_M = 0.003  # parts count as colliding a little before they touch (slightly larger cuboids)
RECENT = 8  # postures whose collision answer is kept
PATH_STEP_RAD = math.radians(1.0)  # no joint moves further than this between two checked postures
REFINE_STEPS = 5  # bisection between the last free sample and the first contact (1 deg / 32)
DEPTH_SLACK_M = 1e-5  # a penetration this much deeper counts as no worse (rounding of the contacts)


@dataclass(frozen=True)
class Contact:
    """The collision at one posture: the pairs of part indices in contact (beyond the baseline)
    and their penetration (m: per pair the deepest overlap of the enlarged cuboids, summed)."""

    pairs: frozenset[tuple[int, int]]
    depth_m: float

    def no_worse_than(self, other: Contact) -> bool:
        return self.pairs <= other.pairs and self.depth_m <= other.depth_m + DEPTH_SLACK_M


@dataclass(frozen=True)
class Sweep:
    """What checking a move found.

    Parameters
    ----------
    posture : the furthest posture along the move where the contact is no worse (the target when
        free)
    free : whether the whole path is free
    parts : the part indices in contact where the move stops short; when it reaches its target,
        those still in contact there (empty when free)
    checks : how many postures were checked
    """

    posture: np.ndarray
    free: bool
    parts: frozenset[int]
    checks: int


def collision_model(robot: RobotModel) -> mujoco.MjModel:
    """A copy of ``robot``'s model in which only its parts collide, each ``MARGIN_M`` early."""
    model = copy.copy(robot.mj_model)
    parts = np.array([p.geom_id for p in robot.parts], dtype=int)
    others = np.setdiff1d(np.arange(model.ngeom), parts)
    model.geom_contype[others] = 0
    model.geom_conaffinity[others] = 0
    fitted = np.array([p.geom_id for p in robot.parts if p.fitted], dtype=int)
    model.geom_conaffinity[fitted] |= SKIN_CONTYPE  # fitted cuboids meet each other (and the boxes)
    model.geom_contype[fitted] |= 1
    model.geom_margin[:] = MARGIN_M
    return model


class SelfCollision:
    def __init__(self, robot: RobotModel):
        self.robot = robot
        self.model = collision_model(robot)
        self._data = mujoco.MjData(self.model)
        self._lock = threading.Lock()
        self._geom_part = np.full(self.model.ngeom, -1)
        self._geom_part[[p.geom_id for p in robot.parts]] = np.arange(len(robot.parts))
        self.neighbours = self._neighbour_pairs()
        self.baseline = set(self._depths(robot.default_posture))
        self._recent: dict[bytes, Contact] = {}

    def _neighbour_pairs(self) -> set[tuple[int, int]]:
        """Pairs of parts on one rigid body, or on a parent and its child (MuJoCo's weld bodies:
        bodies fixed to each other without a joint count as one)."""
        m = self.model
        weld = [int(m.body_weldid[p.body_id]) for p in self.robot.parts]
        parent = [int(m.body_weldid[m.body_parentid[w]]) for w in weld]
        return {(a, b) for a in range(len(weld)) for b in range(a + 1, len(weld))
                if weld[a] == weld[b] or parent[a] == weld[b] or parent[b] == weld[a]}

    def _depths(self, posture: np.ndarray) -> dict[tuple[int, int], float]:
        """Per pair of parts in contact at ``posture`` (neighbours left out), its deepest overlap (m)."""
        with self._lock:
            self._data.qpos[:] = self.robot.qpos(posture)
            mujoco.mj_kinematics(self.model, self._data)
            mujoco.mj_collision(self.model, self._data)
            contacts = self._data.contact  # all contacts as arrays
            parts = self._geom_part[contacts.geom.reshape(-1, 2)]
            keep = (parts.min(axis=1) >= 0) & (parts[:, 0] != parts[:, 1]) & (contacts.dist < MARGIN_M)
            parts, overlap = np.sort(parts[keep], axis=1), MARGIN_M - contacts.dist[keep]
        depths: dict[tuple[int, int], float] = {}
        for (a, b), depth in zip(parts.tolist(), overlap.tolist(), strict=True):
            if (a, b) not in self.neighbours:
                depths[(a, b)] = max(depth, depths.get((a, b), 0.0))
        return depths

    def contact(self, posture: np.ndarray) -> Contact:
        """The collision at ``posture`` (beyond the baseline).  The last ``RECENT`` postures'
        answers are kept, keyed by their exact values: each tick's move starts where the last
        one was checked to end."""
        key = np.asarray(posture, dtype=float).tobytes()
        with self._lock:
            found = self._recent.get(key)
        if found is None:
            depths = {pair: d for pair, d in self._depths(posture).items() if pair not in self.baseline}
            found = Contact(frozenset(depths), float(sum(depths.values())))
            with self._lock:
                self._recent[key] = found
                if len(self._recent) > RECENT:
                    del self._recent[next(iter(self._recent))]  # the oldest (dicts keep their order)
        return found

    def colliding(self, posture: np.ndarray) -> set[tuple[int, int]]:
        """Pairs of part indices that would collide at ``posture`` (beyond the baseline)."""
        return set(self.contact(posture).pairs)

    def colliding_parts(self, posture: np.ndarray) -> frozenset[int]:
        return self._parts(self.colliding(posture))

    def sweep(self, current: np.ndarray, target: np.ndarray) -> Sweep:
        """Check the straight joint-space path current -> target (see the module docstring): it
        goes as far as the contact never gets worse than the least met so far on the way (from a
        free start: as far as it stays free)."""
        current, target = np.asarray(current, float), np.asarray(target, float)
        least = self.contact(current)
        started_free = not least.pairs
        delta = target - current
        steps = max(1, math.ceil(float(np.max(np.abs(delta), initial=0.0)) / PATH_STEP_RAD))
        for k in range(1, steps + 1):
            found = self.contact(current + (k / steps) * delta)
            if found.no_worse_than(least):
                least = Contact(found.pairs, min(found.depth_m, least.depth_m))
                continue
            lo, hi, worse = (k - 1) / steps, k / steps, found
            for _ in range(REFINE_STEPS):
                mid = (lo + hi) / 2
                found = self.contact(current + mid * delta)
                if found.no_worse_than(least):
                    lo = mid
                else:
                    hi, worse = mid, found
            return Sweep(current + lo * delta, False, self._parts(worse.pairs), k + 1 + REFINE_STEPS)
        return Sweep(target, started_free and not least.pairs, self._parts(least.pairs), steps + 1)

    @staticmethod
    def _parts(pairs: set[tuple[int, int]]) -> frozenset[int]:
        return frozenset(p for pair in pairs for p in pair)

    def safe_target(self, current: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, bool]:
        """The furthest posture along current -> target with no new collision on the way, and
        whether the whole move is free."""
        found = self.sweep(current, target)
        return found.posture, found.free


@dataclass(frozen=True)
class GuardedStep:
    """One control tick through ``CollisionGuard``.

    Parameters
    ----------
    posture : what to command: the target when the path to it is free, else the furthest free
        posture along the way
    free : whether the target was reached
    parts : the parts that would collide if the target were commanded (drawn red), empty when free
    """

    posture: np.ndarray
    free: bool
    parts: frozenset[int]


class CollisionGuard:
    """Self-collision prevention for a running periodic motion (thesis 5.4): each tick, the move
    from the posture last commanded to the motion's new output is checked along its path
    (``SelfCollision.sweep``), and only the free part of it is commanded.  Not thread-safe: one
    owner (the player); the ``SelfCollision`` it holds may be shared."""

    def __init__(self, checker: SelfCollision, current: np.ndarray | None = None):
        self.checker = checker
        self.current = None if current is None else np.asarray(current, dtype=float).copy()

    def reset(self, posture: np.ndarray) -> None:
        """Start from ``posture`` (where the robot is), e.g. after a jump of the playhead."""
        self.current = np.asarray(posture, dtype=float).copy()

    def step(self, target: np.ndarray) -> GuardedStep:
        """current -> target: the safe posture reached (also the new current) and what collides."""
        target = np.asarray(target, dtype=float)
        if self.current is None:
            self.current = self.checker.robot.default_posture.copy()
        found = self.checker.sweep(self.current, target)
        parts = frozenset() if found.free else (self.checker.colliding_parts(target) or found.parts)
        self.current = np.array(found.posture, dtype=float)
        return GuardedStep(self.current.copy(), found.free, parts)
