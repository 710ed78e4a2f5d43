"""Starting from other users' meanings: a prior that steps aside for the user's own.  Qt-free.

``PriorMeanings`` has the interface of the interpreters of interpret.methods and holds two of
them, of the same method: the user's own, and the prior, built from other users' examples of the
same robot.  A touch is answered from the user's own examples where they cover it (their
confidence is at least ``OWN_COVERS``: the same pressed sensors in a similar context), and from
the prior only where it is surer than they are (touches the user has not taught), or when the user
has taught nothing yet.  Teaching adds to
the user's own interpreter only, so the prior's examples are never the user's: not stored for
them, not exported, not counted (``n_examples`` is the user's own).  Where the user's own examples
of a pressed-sensor set disagree with the prior's answer (most of the latest ``CHECKED`` of them
differ from it by more than ``DISAGREE_RAD`` or ``DISAGREE_SHARE`` of the taught change, largest
joint), the prior's examples of that set are dropped and the prior is built again without them;
from then on the user's own examples answer that set everywhere.

``NearestRanking`` says which other users' interpreters best predict the user's own examples
(mean over the examples of the largest joint error, degrees; the examples are not in the other
users' interpreters), beside the user's own interpreter with each example left out and an
interpreter that answers nothing.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from interpret.alternatives import DISTINCT_RAD

OWN_COVERS = 0.3  # the user's own confidence from which their examples answer, whatever the prior says
CHECKED = 5  # the latest examples of a set compared with the prior's answer
DISAGREE_RAD = math.radians(4.0)
DISAGREE_SHARE = 0.5
NEAREST_MIN_EXAMPLES = 5  # taught examples before the users nearest to one can be told
NEAREST_MAX = 3
NEAREST_WITHIN = 1.5  # users within this factor of the nearest one's error join it
NEAREST_EXAMPLES = 200  # the user's latest examples the other users are scored on
LEAVE_ONE_OUT_EXAMPLES = 30  # the user's latest examples left out one at a time
LEAVE_ONE_OUT_MAX_EXAMPLES = 2000  # beyond, the user's own leave-one-out error is not measured (30 builds)
HOW = ("user", "nearest")


@dataclass(frozen=True)
class PriorChoice:
    """Whose meanings a user starts from: one user they picked (``how`` "user") or the users
    nearest to them (``how`` "nearest", with each one's error on the user's examples, degrees)."""

    how: str
    users: tuple[str, ...]
    errors_deg: tuple[float, ...] = ()

    def __post_init__(self):
        if self.how not in HOW:
            raise ValueError(f"how: expected one of {', '.join(HOW)}, found {self.how!r}")
        if not self.users or not all(isinstance(u, str) and u for u in self.users):
            raise ValueError("users: expected one or more user names")
        if len(set(self.users)) != len(self.users):
            raise ValueError(f"users: expected each user once, found {', '.join(self.users)}")
        if self.errors_deg and len(self.errors_deg) != len(self.users):
            raise ValueError(f"errors_deg: expected one error per user ({len(self.users)}), "
                             f"found {len(self.errors_deg)}")

    def describe(self) -> str:
        """"ann's meanings", "the nearest users' meanings: ann (3.1°), bob (4.0°)"."""
        if self.how == "user":
            return f"{self.users[0]}'s meanings"
        named = [f"{user} ({error:.1f}°)" if self.errors_deg else user
                 for user, error in zip(self.users, self.errors_deg or self.users, strict=True)]
        return f"the nearest users' meanings: {', '.join(named)}"


def set_keys(touches: np.ndarray) -> list[bytes]:
    """Each touch's pressed-sensor set (intensity above 0) as bytes, one per row of ``touches`` (E, n)."""
    return [row.tobytes() for row in np.packbits(np.asarray(touches, float) > 0, axis=1)]


def disagrees(answer: np.ndarray, taught: np.ndarray) -> bool:
    """Whether ``answer`` is not what ``taught`` (rad) meant: off by more than ``DISAGREE_RAD`` and
    ``DISAGREE_SHARE`` of the taught change at the largest joint (an answer that is not finite too)."""
    answer, taught = np.asarray(answer, float), np.asarray(taught, float)
    if not np.all(np.isfinite(answer)):
        return True
    allowed = max(DISAGREE_RAD, DISAGREE_SHARE * float(np.max(np.abs(taught), initial=0.0)))
    return float(np.max(np.abs(answer - taught), initial=0.0)) > allowed


class PriorMeanings:
    """The user's own interpreter ``own``, with other users' examples as a prior that steps aside.

    Parameters
    ----------
    own : the user's interpreter, with their examples taught (``own_examples``)
    build : a new empty interpreter of the same method (the prior is built with it)
    own_examples, prior_examples : (touches, contexts, deltas) arrays, one row an example
    choice : whose meanings the prior holds
    """

    def __init__(self, own, build: Callable[[], object], own_examples: tuple[np.ndarray, np.ndarray, np.ndarray],
                 prior_examples: tuple[np.ndarray, np.ndarray, np.ndarray], choice: PriorChoice):
        self.own = own
        self.choice = choice
        self.name = getattr(own, "name", "")
        self.n_sensors, self.n_joints, self.n_context = own.n_sensors, own.n_joints, own.n_context
        self._build = build
        touches, contexts, deltas = (np.asarray(a, float) for a in prior_examples)
        self._prior_rows = (touches.reshape(-1, self.n_sensors), contexts.reshape(-1, self.n_context),
                            deltas.reshape(-1, self.n_joints))
        self._prior_keys = set_keys(self._prior_rows[0])
        self._prior_sets = set(self._prior_keys)
        self.dropped: set[bytes] = set()  # the sets the user's own examples disagreed with the prior on
        self._latest: dict[bytes, deque] = {}  # set -> its latest CHECKED own examples (touch, context, delta)
        self.prior = self._built(np.ones(len(self._prior_keys), dtype=bool))
        touched = self._note(*own_examples)
        self._check(touched)

    # -- what the editor reads -------------------------------------------------------------

    @property
    def n_examples(self) -> int:
        """The user's own taught examples (the prior's are not the user's)."""
        return self.own.n_examples

    @property
    def n_prior_examples(self) -> int:
        """The other users' examples the prior answers from (those of dropped sets left out)."""
        return self.prior.n_examples

    def context(self, *args, **kwargs) -> np.ndarray:
        return self.own.context(*args, **kwargs)

    def interpret(self, touch: np.ndarray, context: np.ndarray) -> np.ndarray:
        return self.interpret_with_confidence(touch, context)[0]

    def confidence(self, touch: np.ndarray, context: np.ndarray) -> float:
        return self.interpret_with_confidence(touch, context)[1]

    def interpret_with_confidence(self, touch: np.ndarray, context: np.ndarray) -> tuple[np.ndarray, float]:
        """The user's own answer where their examples cover the touch, else the surer of the two."""
        answer = self._answer(touch, context)
        return answer.delta, answer.confidence

    def from_prior(self, touch: np.ndarray, context: np.ndarray) -> bool:
        """Whether the prior, not the user's own examples, answers ``touch`` in ``context``."""
        return self._answer(touch, context).side is self.prior

    def weights(self, touch: np.ndarray, context: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(indices, weights) of the user's own examples that answer; none when the prior answers."""
        if self._answer(touch, context).side is self.prior:
            return np.zeros(0, dtype=np.int64), np.zeros(0)
        return self.own.weights(touch, context)

    def alternatives(self, touch: np.ndarray, context: np.ndarray, count: int = 3) -> list[np.ndarray]:
        """The other side's answer first (the prior's when the user's own examples answered, and the
        other way round), then the answering side's alternatives; each distinct from those before."""
        answer = self._answer(touch, context)
        offered: list[np.ndarray] = []

        def offer(delta) -> None:
            delta = np.asarray(delta, float)
            if (len(offered) < count and np.all(np.isfinite(delta))
                    and all(np.max(np.abs(delta - d)) > DISTINCT_RAD for d in [answer.delta, *offered])):
                offered.append(delta)

        if answer.other_confidence > 0:
            offer(answer.other_delta)
        more = getattr(answer.side, "alternatives", None)
        for delta in [] if more is None else more(touch, context, count):
            offer(delta)
        return offered

    # -- teaching ----------------------------------------------------------------------------

    def teach(self, touch: np.ndarray, context: np.ndarray, delta: np.ndarray) -> None:
        """Teach the user's own interpreter; the prior's examples of the set go if they disagree."""
        self.own.teach(touch, context, delta)
        self._check(self._note(np.asarray(touch, float)[None], np.asarray(context, float)[None],
                               np.asarray(delta, float)[None]))

    def teach_many(self, touches: np.ndarray, contexts: np.ndarray, deltas: np.ndarray) -> None:
        self.own.teach_many(touches, contexts, deltas)
        self._check(self._note(touches, contexts, deltas))

    # -- inside ------------------------------------------------------------------------------

    def _answer(self, touch: np.ndarray, context: np.ndarray) -> _Answer:
        own_delta, own_confidence = self.own.interpret_with_confidence(touch, context)
        own_delta, own_confidence = np.asarray(own_delta, float), float(own_confidence)
        if self.prior.n_examples == 0:
            return _Answer(self.own, own_delta, own_confidence, own_delta, 0.0)
        prior_delta, prior_confidence = self.prior.interpret_with_confidence(touch, context)
        prior_delta, prior_confidence = np.asarray(prior_delta, float), float(prior_confidence)
        if self.own.n_examples and (own_confidence >= OWN_COVERS or prior_confidence <= own_confidence
                                    or set_keys(np.asarray(touch, float)[None])[0] in self.dropped):
            return _Answer(self.own, own_delta, own_confidence, prior_delta, prior_confidence)
        return _Answer(self.prior, prior_delta, prior_confidence, own_delta, own_confidence)

    def _note(self, touches, contexts, deltas) -> set[bytes]:
        """Keep the latest own examples of each set; returns the sets of these examples."""
        touches = np.asarray(touches, float).reshape(-1, self.n_sensors)
        contexts = np.asarray(contexts, float).reshape(-1, self.n_context)
        deltas = np.asarray(deltas, float).reshape(-1, self.n_joints)
        keys = set_keys(touches)
        for row, key in enumerate(keys):
            self._latest.setdefault(key, deque(maxlen=CHECKED)).append((touches[row], contexts[row], deltas[row]))
        return set(keys)

    def _check(self, keys: set[bytes]) -> None:
        """Drop the prior's examples of each set in ``keys`` that the user's own examples disagree
        with (most of the latest ``CHECKED``), and build the prior again once without them."""
        newly = set()
        for key in keys & self._prior_sets - self.dropped:
            latest = self._latest[key]
            wrong = sum(disagrees(self.prior.interpret(t, c), d) for t, c, d in latest)
            if 2 * wrong > len(latest):
                newly.add(key)
        if newly:
            self.dropped |= newly
            self.prior = self._built(np.array([key not in self.dropped for key in self._prior_keys], dtype=bool))

    def _built(self, keep: np.ndarray):
        prior = self._build()
        touches, contexts, deltas = (rows[keep] for rows in self._prior_rows)
        if len(touches):
            prior.teach_many(touches, contexts, deltas)
        return prior


@dataclass(frozen=True)
class _Answer:
    """Which interpreter answers a touch and what it says, and what the other one says."""

    side: object
    delta: np.ndarray
    confidence: float
    other_delta: np.ndarray
    other_confidence: float


def prediction_error_deg(interpreter, touches: np.ndarray, contexts: np.ndarray, deltas: np.ndarray) -> float:
    """Mean over the examples of the largest joint error (degrees) of ``interpreter``'s answers; an
    answer that is not finite counts as answering nothing."""
    errors = []
    for touch, context, delta in zip(touches, contexts, deltas, strict=True):
        answer = np.asarray(interpreter.interpret(touch, context), float)
        if not np.all(np.isfinite(answer)):
            answer = np.zeros_like(delta)
        errors.append(np.max(np.abs(answer - delta), initial=0.0))
    return float(np.degrees(np.mean(errors))) if errors else float("nan")


def leave_one_out_error_deg(build: Callable[[], object], touches: np.ndarray, contexts: np.ndarray,
                            deltas: np.ndarray, latest: int = LEAVE_ONE_OUT_EXAMPLES) -> float:
    """``prediction_error_deg`` of the user's own examples, each of the ``latest`` predicted by an
    interpreter (``build``) taught all the others."""
    count = len(touches)
    errors = []
    for left in range(max(0, count - latest), count):
        keep = np.arange(count) != left
        interpreter = build()
        if keep.any():
            interpreter.teach_many(touches[keep], contexts[keep], deltas[keep])
        errors.append(prediction_error_deg(interpreter, touches[left:left + 1], contexts[left:left + 1],
                                           deltas[left:left + 1]))
    return float(np.mean(errors)) if errors else float("nan")


@dataclass(frozen=True)
class Nearness:
    """Another user, their examples for the robot, and their interpreter's error on the user's."""

    user: str
    examples: int
    error_deg: float


@dataclass(frozen=True)
class NearestRanking:
    """Other users ranked by their error on the user's ``scored`` latest examples (nearest first)."""

    ranked: tuple[Nearness, ...]
    scored: int
    nothing_error_deg: float  # an interpreter that answers nothing
    own_error_deg: float  # the user's own, each example left out (of the latest LEAVE_ONE_OUT_EXAMPLES)

    @classmethod
    def of(cls, found: list[Nearness], scored: int, nothing_error_deg: float, own_error_deg: float) -> NearestRanking:
        return cls(tuple(sorted(found, key=lambda n: (n.error_deg, n.user))), scored, nothing_error_deg,
                   own_error_deg)

    def chosen(self) -> tuple[Nearness, ...]:
        """Up to ``NEAREST_MAX`` users that predict better than answering nothing, within
        ``NEAREST_WITHIN`` of the nearest one's error."""
        useful = [n for n in self.ranked if n.error_deg < self.nothing_error_deg]
        if not useful:
            return ()
        limit = NEAREST_WITHIN * useful[0].error_deg
        return tuple(n for n in useful[:NEAREST_MAX] if n.error_deg <= limit)

    def choice(self) -> PriorChoice | None:
        chosen = self.chosen()
        if not chosen:
            return None
        return PriorChoice("nearest", tuple(n.user for n in chosen), tuple(round(n.error_deg, 2) for n in chosen))

    def describe(self) -> str:
        """What was found and chosen, with the errors that decided it, for the user."""
        if not self.ranked:
            return "No other user has meanings for this robot: nothing to start from"
        named = ", ".join(f"{n.user} {n.error_deg:.1f}°" for n in self.ranked[:NEAREST_MAX + 2])
        baseline = (f"answering nothing: {self.nothing_error_deg:.1f}°"
                    + ("" if math.isnan(self.own_error_deg)
                       else f"; your own meanings, each left out: {self.own_error_deg:.1f}°"))
        chosen = self.chosen()
        head = f"Errors on your latest {self.scored} taught meanings (largest joint, mean): {named} ({baseline})"
        if not chosen:
            return f"{head}. No other user predicts them better than answering nothing: none chosen"
        return (f"{head}. Starting from {', '.join(n.user for n in chosen)}: their meanings answer the touches "
                "you have not taught, and yours take over where you teach otherwise")


def rank_nearest(store, user: str, robot: str, sizes: tuple[int, int, int], build: Callable[[], object],
                 progress: Callable[[int, int], None] | None = None) -> NearestRanking:
    """The other users of ``robot`` in ``store`` (an interpret.store.MeaningStore) ranked by how
    well an interpreter (``build``) of their examples predicts ``user``'s latest
    ``NEAREST_EXAMPLES``.  Slow (it builds every other user's interpreter): call it on a worker
    thread.  Raises MeaningStoreError when the store cannot be read."""
    own = store.arrays(user, robot, sizes)
    touches, contexts, deltas = (rows[-NEAREST_EXAMPLES:] for rows in (own.touch, own.context, own.delta))
    others = [name for name, count in store.users_with_counts(robot) if name != user and count]
    found = []
    for done, name in enumerate(others):
        if progress is not None:
            progress(done, len(others) + 1)
        theirs = store.arrays(name, robot, sizes)
        if not len(theirs.touch):
            continue
        interpreter = build()
        interpreter.teach_many(theirs.touch, theirs.context, theirs.delta)
        found.append(Nearness(name, len(theirs.touch), prediction_error_deg(interpreter, touches, contexts, deltas)))
    nothing = float(np.degrees(np.mean(np.max(np.abs(deltas), axis=1)))) if len(deltas) else float("nan")
    own_error = (leave_one_out_error_deg(build, own.touch, own.context, own.delta)
                 if len(own.touch) <= LEAVE_ONE_OUT_MAX_EXAMPLES else float("nan"))
    if progress is not None:
        progress(len(others) + 1, len(others) + 1)
    return NearestRanking.of(found, len(touches), nothing, own_error)
