"""The next most likely meanings of a touch when the interpreter's answer is wrong.  Qt-free.

An interpreter offers its answer and, when the user says it is wrong, a few others from
hypotheses about this user (``Candidate.source`` names the hypothesis: another taught example of
the same faces, the reverse of the opposite face, a neighbouring face of the same part, the
body's push response, ridge regression, the answer larger or smaller).  Which hypotheses come
first is learnt: every time a meaning is taught right after an offer for the same touch, each
offered hypothesis counts as tried, and as a hit when its candidate points the way of the taught
change (cosine at least ``HIT_COSINE``) at about its size (``HIT_SIZE``); hypotheses are ranked
by (hits + 1) / (tried + 2) (Laplace's rule), ties in the order offered, and only those scoring
at least ``OFFER_FROM`` are shown (each one shown costs the user a tap): the others are still
computed and credited, so a hypothesis that starts to fit this user comes back.  Candidates within
``DISTINCT_RAD`` (largest joint) of the answer or of a better ranked candidate are left out.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

HIT_COSINE = 0.9
HIT_SIZE = (0.7, 1.4)  # taught size over candidate size
DISTINCT_RAD = np.radians(2.0)
OFFER_FROM = 1 / 3  # a hypothesis right this often saves more slider drags than its taps cost


@dataclass(frozen=True)
class Candidate:
    """One alternative answer (rad, n_joints) and the hypothesis that gave it."""

    source: str
    delta: np.ndarray


@dataclass
class SourceRecord:
    """How often a hypothesis was offered before a teaching, and how often it was what was taught."""

    tried: int = 0
    hits: int = 0

    def score(self) -> float:
        return (self.hits + 1) / (self.tried + 2)


class Offer(NamedTuple):
    """The candidates offered for a touch (``touch`` and ``context`` as bytes, to recognise it)."""

    touch: bytes
    context: bytes
    candidates: list[Candidate]


class AlternativeRanks:
    """The learnt ranking of hypotheses, and the last offer (to credit the teaching after it)."""

    def __init__(self):
        self.records: dict[str, SourceRecord] = {}
        self._offer: Offer | None = None

    def ranked(self, answer: np.ndarray, candidates: list[Candidate], touch: np.ndarray, context: np.ndarray,
               count: int) -> list[np.ndarray]:
        """The ``count`` best distinct candidates (their changes), best first; remembered as the
        offer for ``touch`` in ``context``."""
        finite = [c for c in candidates if c.delta.shape == answer.shape and np.all(np.isfinite(c.delta))]
        self._offer = Offer(_key(touch), _key(context), finite)
        order = sorted(range(len(finite)), key=lambda k: (-self.record(finite[k].source).score(), k))
        chosen: list[np.ndarray] = []
        for k in order:
            if self.record(finite[k].source).score() < OFFER_FROM:
                break
            delta = finite[k].delta
            if np.max(np.abs(delta), initial=0.0) < DISTINCT_RAD:
                continue
            if any(np.max(np.abs(delta - other)) < DISTINCT_RAD for other in [answer, *chosen]):
                continue
            chosen.append(delta)
            if len(chosen) == count:
                break
        return chosen

    def record(self, source: str) -> SourceRecord:
        return self.records.setdefault(source, SourceRecord())

    def credit(self, touch: np.ndarray, context: np.ndarray, taught: np.ndarray) -> None:
        """A meaning ``taught`` for ``touch`` in ``context``: credit the hypotheses of the offer made
        for that touch there (if the last offer was)."""
        offer = self._offer
        if offer is None or (offer.touch, offer.context) != (_key(touch), _key(context)):
            return
        candidates, self._offer = offer.candidates, None
        size = float(np.linalg.norm(taught))
        for source in {c.source for c in candidates}:
            record = self.record(source)
            record.tried += 1
            if any(_hit(c.delta, taught, size) for c in candidates if c.source == source):
                record.hits += 1


def _hit(candidate: np.ndarray, taught: np.ndarray, taught_size: float) -> bool:
    size = float(np.linalg.norm(candidate))
    if size <= 1e-12 or taught_size <= 1e-12:
        return False
    cosine = float(candidate @ taught) / (size * taught_size)
    return cosine >= HIT_COSINE and HIT_SIZE[0] <= taught_size / size <= HIT_SIZE[1]


def _key(values: np.ndarray) -> bytes:
    return np.ascontiguousarray(values, dtype=float).tobytes()
