"""Which times the timeline draws, so that drawing costs pixels, not keyframes.  Qt-free.

Times are in seconds; ``times`` is a motion's keyframe times, sorted ascending (so a search is a
bisection, and pixel columns come in order too).  A view is ``(x0_s, x1_s, width_px)``.
"""

from __future__ import annotations

import numpy as np

CURVE_POINTS = 600  # samples of each curve between the keyframes (the keyframes are added)
CURVE_KEYFRAMES_MAX = 2000  # motions with more keyframes are sampled across the view only, again on zoom/pan
CURVE_VIEW_SAMPLES_PER_PX = 2  # the samples of such a motion's curves per pixel of the view


def in_view(times: np.ndarray, x0_s: float, x1_s: float) -> np.ndarray:
    """The keyframe times from ``x0_s`` to ``x1_s``, both included."""
    return times[np.searchsorted(times, x0_s, side="left"):np.searchsorted(times, x1_s, side="right")]


def first_per_column(shown: np.ndarray, x0_s: float, pixel_s: float) -> np.ndarray:
    """Of the sorted times ``shown``, the first in each pixel column of ``pixel_s`` seconds from
    ``x0_s`` (so never more than the view is pixels wide)."""
    if len(shown) <= 1:
        return shown
    column = np.floor((shown - x0_s) / pixel_s)
    return shown[np.r_[True, column[1:] != column[:-1]]]


def curve_times(keys: np.ndarray, end_s: float, view: tuple[float, float, float] | None) -> np.ndarray:
    """Where the curves are sampled.  ``view`` None: CURVE_POINTS across the motion (0 to
    ``end_s``) and every keyframe ``keys``; else CURVE_VIEW_SAMPLES_PER_PX per pixel across the
    part of the motion in ``view``, with the keyframes there while there are no more than
    CURVE_KEYFRAMES_MAX, so the cost follows pixels, not keyframes."""
    if view is None:
        return np.union1d(np.linspace(0.0, end_s, CURVE_POINTS), keys)
    x0_s, x1_s, width_px = view
    start, stop = max(0.0, x0_s), min(end_s, x1_s)
    if stop <= start:
        return np.array([start])
    shown = keys[(keys >= start) & (keys <= stop)]
    uniform = np.linspace(start, stop, max(2, int(CURVE_VIEW_SAMPLES_PER_PX * width_px)))
    return np.union1d(uniform, shown) if len(shown) <= CURVE_KEYFRAMES_MAX else uniform


def nearest(times: np.ndarray, t_s: float) -> int:
    """The index of the keyframe time nearest ``t_s`` (``times`` not empty)."""
    right = int(np.searchsorted(times, t_s))
    return min((k for k in (right - 1, right) if 0 <= k < len(times)), key=lambda k: abs(times[k] - t_s))
