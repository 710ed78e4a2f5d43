"""Which times the timeline draws, so that drawing costs pixels, not keyframes, and the work on a
long motion done in steps (generators: each ``next`` is one step of a few milliseconds, the result
is the generator's return value), so the GUI thread that runs them answers between steps.  Qt-free.

Times are in seconds; ``times`` is a motion's keyframe times, sorted ascending (so a search is a
bisection, and pixel columns come in order too).  A view is ``(x0_s, x1_s, width_px)``.
"""

from __future__ import annotations

from collections.abc import Generator, Sequence

import numpy as np

CURVE_POINTS = 600  # samples of each curve between the keyframes (the keyframes are added)
CURVE_KEYFRAMES_MAX = 2000  # motions with more keyframes are sampled across the view only, again on zoom/pan
CURVE_VIEW_SAMPLES_PER_PX = 2  # the samples of such a motion's curves per pixel of the view
SAMPLES_PER_STEP = 400  # curve samples of all joints taken in one step
KEYFRAMES_PER_STEP = 2000  # keyframes whose angles are read in one step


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


def sampled(motion, times: np.ndarray, per_step: int = SAMPLES_PER_STEP) -> Generator[None, None, np.ndarray]:
    """The postures (len(times), n_joints) of ``motion`` at ``times``, ``per_step`` times a step."""
    parts = [motion.sample_many(times[:per_step])]
    for start in range(per_step, len(times), per_step):
        yield
        parts.append(motion.sample_many(times[start:start + per_step]))
    return np.concatenate(parts)


def joint_spread(keyframes: Sequence, per_step: int = KEYFRAMES_PER_STEP) -> Generator[None, None, np.ndarray]:
    """Each joint's range, max less min, over the postures of ``keyframes`` (not empty), ``per_step``
    keyframes a step."""
    block = np.array([key.posture for key in keyframes[:per_step]])
    low, high = block.min(axis=0), block.max(axis=0)
    for start in range(per_step, len(keyframes), per_step):
        yield
        block = np.array([key.posture for key in keyframes[start:start + per_step]])
        low, high = np.minimum(low, block.min(axis=0)), np.maximum(high, block.max(axis=0))
    return high - low


def run(steps: Generator):
    """All of ``steps`` at once; its result."""
    while True:
        try:
            next(steps)
        except StopIteration as done:
            return done.value
