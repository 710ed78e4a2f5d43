"""Faces pressed lightly beside a firmer face of the same part: a hand spilling onto an edge, or a
meaning of their own?  Qt-free.

The thesis's interpreter adds up what every pressed face means (Eq. 3.3, criterion 2), and so does
``LocalMeaning`` (item 2).  A palm that covers an edge of the part it presses also presses the
neighbouring face, lighter: a user who means nothing by that contact gets a change they never
wanted, since that face alone means something else.  Whether this user's light side contacts
mean anything is a hypothesis tested on their own examples: each taught example pressing a face
(or faces) at most ``LIGHT_SHARE`` of the firmest face of its part beside it, where the firm faces
were taught alone before, measures how much of the light faces' own meaning its change holds
(``share_meant``, in [0, 1]: the least-squares share of what the light faces were taught to mean
alone, or, never taught alone, how much of the change lies across what the firm faces mean).  Their mean, with
``PRIOR`` pseudo-examples of 1 (the thesis: a light face adds its whole meaning), is the share a
light face's own answer keeps in a touch (``SpillEvidence.weight``).  A set taught with the light
face in it (the touch seen before) answers as taught, whatever the weight.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

LIGHT_SHARE = 0.5  # a face pressed at most this share of the firmest face of its part beside it is light
PRIOR = (1.0, 1)  # (share meant, count) of the pseudo-examples: the thesis's superposition
MIN_MEANING_RAD = math.radians(1)  # changes smaller than this tell nothing either way
UNEXPLAINED_FULL = 0.5  # a change this far from what its firm faces mean alone: the light ones meant theirs


class SpillEvidence(NamedTuple):
    """The shares of their own meaning that light side faces kept in the user's examples: sum, count."""

    total: float = 0.0
    count: int = 0

    def add(self, share: float) -> SpillEvidence:
        return SpillEvidence(self.total + share, self.count + 1)

    def weight(self) -> float:
        """In [0, 1]: how much of a light side face's own answer a touch keeps."""
        share, count = PRIOR
        return (self.total + share * count) / (self.count + count)


def light_faces(touch: np.ndarray, neighbours: Sequence[Sequence[int]]) -> np.ndarray:
    """(n_sensors,) bool: the pressed faces at most ``LIGHT_SHARE`` of a firmer face pressed on the
    same part (``neighbours[s]``: the other faces of sensor s's part)."""
    light = np.zeros(len(touch), dtype=bool)
    levels = touch.tolist()  # a few faces of a few pressed: Python floats cost less than numpy's calls
    for sensor in np.flatnonzero(touch > 0).tolist():
        others = neighbours[sensor]
        if others and LIGHT_SHARE * max(levels[other] for other in others) >= levels[sensor]:
            light[sensor] = True
    return light


def share_meant(delta: np.ndarray, firm_answer: np.ndarray, light_answer: np.ndarray | None) -> float | None:
    """How much of what the light faces mean the taught change ``delta`` holds beyond
    ``firm_answer`` (what the firm faces mean alone), in [0, 1]: with ``light_answer`` (what the light
    faces mean alone), the least-squares share of it; without (they were never taught alone), the
    change left unexplained by the firm faces over ``UNEXPLAINED_FULL`` of the change (a light face
    adding a meaning of its own leaves that much or more).  None when there is nothing to tell by."""
    size = float(np.linalg.norm(delta))
    if not np.isfinite(size) or size < MIN_MEANING_RAD:
        return None
    rest = delta - firm_answer
    if light_answer is None:  # what the firm faces' direction does not explain (a press harder or
        firm = float(firm_answer @ firm_answer)  # lighter than theirs scales it, nothing more)
        across = rest - (rest @ firm_answer / firm) * firm_answer if firm > 1e-18 else rest
        return float(np.clip(np.linalg.norm(across) / (UNEXPLAINED_FULL * size), 0.0, 1.0))
    power = float(light_answer @ light_answer)
    if not np.isfinite(power) or power < MIN_MEANING_RAD**2:
        return None
    return float(np.clip(rest @ light_answer / power, 0.0, 1.0))
