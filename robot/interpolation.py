"""Per-joint interpolation between keyframes.

Three kinds, chosen per segment (by the keyframe that starts it):

- ``linear``: straight lines; velocity jumps at keyframes.
- ``smooth``: monotone cubic Hermite (Fritsch-Carlson); C1, never overshoots the keyframe values,
  so a joint held at a limit stays inside it.
- ``minjerk``: minimum-jerk profile 10s^3 - 15s^4 + 6s^5 between consecutive keyframes; starts
  and stops at rest at every keyframe (the classic point-to-point robot move).
"""

from __future__ import annotations

import math

import numpy as np

INTERPOLATIONS = ("linear", "smooth", "minjerk")
COUNT_CELLS = 1 << 16  # times x joints x knots up to which a sample counts the knots before t at once


def pchip_slopes(times: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Fritsch-Carlson slopes at the knots: zero at local extrema, so no overshoot."""
    n = len(times)
    slopes = np.zeros(n)
    if n < 2:
        return slopes
    h = times[1:] - times[:-1]
    delta = (values[1:] - values[:-1]) / h
    if n == 2:
        return np.array([delta[0], delta[0]])
    d0, d1, h0, h1 = delta[:-1], delta[1:], h[:-1], h[1:]
    w1 = 2 * h1 + h0
    w2 = h1 + 2 * h0
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        interior = (w1 + w2) / (w1 / d0 + w2 / d1)
    slopes[1:-1] = np.where(d0 * d1 <= 0, 0.0, interior)
    ends = h[[0, -1, 1, -2]].tolist(), delta[[0, -1, 1, -2]].tolist()
    slopes[0] = _end_slope(ends[0][0], ends[0][2], ends[1][0], ends[1][2])
    slopes[-1] = _end_slope(ends[0][1], ends[0][3], ends[1][1], ends[1][3])
    return slopes


def _sign(x: float) -> int:
    return (x > 0) - (x < 0)


def _end_slope(h0: float, h1: float, d0: float, d1: float) -> float:
    slope = ((2 * h0 + h1) * d0 - h0 * d1) / (h0 + h1)
    if _sign(slope) != _sign(d0):
        return 0.0
    if _sign(d0) != _sign(d1) and abs(slope) > abs(3 * d0):
        return 3 * d0
    return slope


KIND_CODES = {kind: code for code, kind in enumerate(INTERPOLATIONS)}


def segment_values(kind: np.ndarray, t0: np.ndarray, t1: np.ndarray, y0: np.ndarray, y1: np.ndarray,
                   m0: np.ndarray, m1: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Values at ``t`` in [t0, t1] of segments from (t0, y0) to (t1, y1), element-wise; ``kind``
    holds ``KIND_CODES``; m0, m1 are the knot slopes used by ``smooth``."""
    h = t1 - t0
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        s = np.where(h > 0, np.clip((t - t0) / np.where(h > 0, h, 1.0), 0.0, 1.0), 0.0)
        linear = y0 + (y1 - y0) * s
        # float_power computes s**3 as Python's float power does (np.power differs in the last bit)
        minjerk = y0 + (y1 - y0) * (np.float_power(s, 3) * (10 - 15 * s + 6 * s * s))
        s2, s3 = s * s, s * s * s
        hermite = ((2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * h * m0
                   + (-2 * s3 + 3 * s2) * y1 + (s3 - s2) * h * m1)
    return np.where(kind == KIND_CODES["linear"], linear, np.where(kind == KIND_CODES["minjerk"], minjerk, hermite))


class JointTrack:
    """The knots of one joint (the keyframes that set it) with their segment kinds and slopes.

    ``period`` > 0 makes the track cyclic: the knot list wraps to its first knot at ``period``.
    """

    def __init__(self, times: np.ndarray, values: np.ndarray, kinds, period: float = 0.0):
        """``kinds``: the interpolation of each knot's segment, names or ``KIND_CODES`` values."""
        self.times = np.asarray(times, dtype=float)
        self.values = np.asarray(values, dtype=float)
        codes = np.asarray(kinds)
        if codes.dtype.kind not in "iu":
            codes = np.fromiter((KIND_CODES[kind] for kind in kinds), np.int8, len(codes))
        self.codes = codes.astype(np.int8, copy=False)
        self.period = period
        if len(self.times) == 0:
            raise ValueError("a joint track needs at least one knot")
        if period > 0 and self.times[-1] < self.times[0] + period - 1e-9:
            # One knot either side, wrapped, so slopes and the closing segment are cyclic.
            ext_t = np.concatenate(([self.times[-1] - period], self.times, [self.times[0] + period]))
            ext_v = np.concatenate(([self.values[-1]], self.values, [self.values[0]]))
            self._ext_codes = np.concatenate((self.codes[-1:], self.codes, self.codes[:1]))
        else:
            ext_t, ext_v, self._ext_codes = self.times, self.values, self.codes
        self._ext_t = ext_t
        self._ext_v = ext_v
        self._slopes = pchip_slopes(ext_t, ext_v) if len(ext_t) >= 2 else np.zeros(len(ext_t))
        self._table: TrackTable | None = None

    def __call__(self, t: float) -> float:
        if self._table is None:
            self._table = TrackTable([self], np.zeros(1))
        return float(self._table.sample(np.array([t], dtype=float))[0, 0])


class TrackTable:
    """All joints' tracks as padded arrays, so one call samples every joint at many times.

    ``tracks[j]`` None means joint j is held at ``rest[j]``.  The segments (knot times, values,
    slopes, kinds) are computed once, when the table is built.
    """

    def __init__(self, tracks: list[JointTrack | None], rest: np.ndarray):
        n = len(tracks)
        width = max([2] + [len(tr._ext_t) for tr in tracks if tr is not None])
        self.knot_t = np.full((n, width), np.inf)
        self.knot_v = np.zeros((n, width))
        self.slope = np.zeros((n, width))
        self.kind = np.zeros((n, width), dtype=np.int8)
        self.count = np.ones(n, dtype=int)
        self.origin = np.zeros(n)  # the first keyframe time, where the cyclic wrap starts
        self.period = np.zeros(n)
        for j, track in enumerate(tracks):
            if track is None:
                self.knot_t[j, 0], self.knot_v[j, :] = 0.0, rest[j]
                continue
            k = len(track._ext_t)
            self.knot_t[j, :k] = track._ext_t
            self.knot_v[j, :k], self.knot_v[j, k:] = track._ext_v, track._ext_v[-1]
            self.slope[j, :k] = track._slopes
            self.kind[j, :k] = track._ext_codes
            self.count[j], self.origin[j] = k, track.times[0]
            self.period[j] = track.period if track.period > 0 else 0.0
        self._rows = np.arange(n)
        self._first_v = self.knot_v[:, 0].copy()
        self._last_t = self.knot_t[self._rows, self.count - 1]
        self._last_v = self.knot_v[self._rows, self.count - 1]
        self._cyclic = self.period > 0
        self._safe_period = np.where(self._cyclic, self.period, 1.0)
        self._last_time, self._last_value = math.nan, np.zeros(n)

    def sample_at(self, t: float) -> np.ndarray:
        """``sample([t])[0]``, kept for the last ``t``: one tick of the editor samples the same moment
        for the robot and for the view."""
        if t != self._last_time:  # a NaN is never equal: sampled again
            self._last_value = self.sample(np.array([t], dtype=float))[0]
            self._last_time = t
        return self._last_value.copy()

    def sample(self, times: np.ndarray) -> np.ndarray:
        """Values (len(times), n_joints) at the motion times ``times`` (s)."""
        t = np.asarray(times, dtype=float)[:, None]
        if self._cyclic.any():
            t = np.where(self._cyclic, self.origin + (t - self.origin) % self._safe_period, t)
        # k = the segment's starting knot: the number of knots at or before t, less one (each row of
        # knot_t is sorted, padded with inf)
        t = np.broadcast_to(t, (t.shape[0], len(self._rows)))
        if t.size * self.knot_t.shape[1] <= COUNT_CELLS:  # a few times (the editor's tick): count at once
            k = np.count_nonzero(self.knot_t[None, :, :] <= t[:, :, None], axis=2) - 1
        else:
            k = np.empty(t.shape, dtype=np.intp)
            for j in self._rows:
                k[:, j] = np.searchsorted(self.knot_t[j], t[:, j], side="right") - 1
        k = np.clip(k, 0, np.maximum(self.count - 2, 0))
        rows = self._rows
        value = segment_values(self.kind[rows, k], self.knot_t[rows, k], self.knot_t[rows, k + 1],
                               self.knot_v[rows, k], self.knot_v[rows, k + 1], self.slope[rows, k],
                               self.slope[rows, k + 1], t)
        value = np.where(t >= self._last_t, self._last_v, value)
        return np.where((t <= self.knot_t[:, 0]) | (self.count == 1), self._first_v, value)
