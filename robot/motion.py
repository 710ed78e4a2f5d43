"""KeyframeMotion: the document the editor edits.  A Policy; Qt-free.

Keyframes hold a posture (rad, joint order of the motion) and an optional mask of the joints
they set; a joint a keyframe does not set is interpolated through it from the keyframes that do.
The segment from one keyframe to the next uses the starting keyframe's interpolation.

A looping motion of ``duration_s`` wraps: the segment after the last keyframe runs back to the
first keyframe's posture at ``duration_s`` (so a walk cycle needs no duplicated keyframe).

Events: ``changed`` is emitted with no arguments after every edit.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from robot.events import Event
from robot.formats.file_fields import MAX_SPEED, MAX_TIME_S, MIN_SPEED, index_argument, number_argument
from robot.interpolation import INTERPOLATIONS, KIND_CODES, JointTrack, TrackTable

ARRAY_PATCH_LIMIT = 16  # keyframes replaced since the last arrays: patched in; more: built again
TIME_EPS_S = 1e-3  # two keyframes closer than this are at "the same time"
STARTS = ("standing", "prone")  # how the robot is placed when the motion starts (simulation)
TIME_WHAT = f"a time from 0 to {MAX_TIME_S:g} seconds"  # the bounds the motion file reader takes
SPEED_WHAT = f"a speed factor above 0, up to {MAX_SPEED:g}"


@dataclass
class Keyframe:
    """One keyframe.  ``mask[j]`` is True where this keyframe sets joint j."""

    time_s: float
    posture: np.ndarray
    mask: np.ndarray | None = None
    interpolation: str = "smooth"
    name: str = ""

    def __post_init__(self) -> None:
        self.time_s = number_argument(self.time_s, "time_s", TIME_WHAT, 0.0, MAX_TIME_S)
        self.posture = np.array(self.posture, dtype=float)
        if self.posture.ndim != 1:
            raise ValueError(f"posture: expected a 1-D array of angles, found shape {self.posture.shape}")
        if self.mask is None:
            self.mask = np.ones(len(self.posture), dtype=bool)
        self.mask = np.array(self.mask, dtype=bool)
        if self.mask.shape != self.posture.shape:
            raise ValueError(f"mask: expected shape {self.posture.shape}, found {self.mask.shape}")
        bad = np.flatnonzero(self.mask & ~np.isfinite(self.posture))
        if len(bad):
            raise ValueError(f"posture[{bad[0]}]: expected a finite angle, found {self.posture[bad[0]]!r}")
        if self.interpolation not in INTERPOLATIONS:
            raise ValueError(f"interpolation: expected one of {INTERPOLATIONS}, found {self.interpolation!r}")

    def copy(self) -> Keyframe:
        """An independent copy (fast: no checks, the values are known good)."""
        key = object.__new__(Keyframe)
        key.time_s, key.posture, key.mask = self.time_s, self.posture.copy(), self.mask.copy()
        key.interpolation, key.name = self.interpolation, self.name
        return key


@dataclass
class KeyframeMotion:
    """A keyframe motion for the joints ``joint_names``.

    Parameters
    ----------
    joint_names : joint order of every posture in this motion
    keyframes : kept sorted by time
    rest_posture : value of a joint that no keyframe sets (default zeros)
    loop : play cyclically with period ``duration_s``
    duration_s : length of the motion; at least the last keyframe's time
    speed : playback speed factor (0.1 .. 2 in the editor)
    """

    joint_names: list[str]
    keyframes: list[Keyframe] = field(default_factory=list)
    rest_posture: np.ndarray | None = None
    loop: bool = False
    duration_s: float = 0.0
    speed: float = 1.0
    robot: str = ""
    name: str = ""
    start: str = "standing"

    def __post_init__(self) -> None:
        if self.start not in STARTS:
            raise ValueError(f"start: expected one of {STARTS}, found {self.start!r}")
        self.joint_names = list(self.joint_names)
        m = len(self.joint_names)
        if len(set(self.joint_names)) != m:
            raise ValueError("joint_names: a joint is listed twice")
        self.rest_posture = np.zeros(m) if self.rest_posture is None else np.array(self.rest_posture, float)
        if self.rest_posture.shape != (m,):
            raise ValueError(f"rest_posture: expected {m} angles, found shape {self.rest_posture.shape}")
        for k, key in enumerate(self.keyframes):
            self._check(key, f"keyframes[{k}]")
        self.keyframes.sort(key=lambda key: key.time_s)
        self.duration_s = max(float(self.duration_s), self.last_time_s)
        if not (math.isfinite(self.speed) and self.speed > 0):
            raise ValueError(f"speed: expected a positive factor, found {self.speed!r}")
        self.changed = Event()
        self._table: TrackTable | None = None
        self.revision = 0  # counts the changes made through the methods (undo snapshots use it)

    # -- queries ------------------------------------------------------------------------------

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    @property
    def last_time_s(self) -> float:
        return self.keyframes[-1].time_s if self.keyframes else 0.0

    @property
    def times(self) -> np.ndarray:
        return np.array([k.time_s for k in self.keyframes])

    def index_at(self, time_s: float, tolerance_s: float = TIME_EPS_S) -> int | None:
        """Index of the keyframe at ``time_s`` (within ``tolerance_s``), or None (the keyframes are
        sorted by time: a binary search)."""
        k = bisect.bisect_left(self.keyframes, time_s - tolerance_s, key=lambda key: key.time_s)
        if k < len(self.keyframes) and abs(self.keyframes[k].time_s - time_s) <= tolerance_s:
            return k
        return None

    def sample(self, t: float) -> np.ndarray:
        """Posture (rad) at motion time ``t``; the Policy interface."""
        return self._build_table().sample_at(float(t))

    def sample_many(self, times: Sequence[float]) -> np.ndarray:
        """Postures (len(times), n_joints) at ``times``, all joints and times in one call: for
        curves, export and the simulation's precomputed targets."""
        times = np.asarray(times, dtype=float).reshape(-1)
        return self._build_table().sample(times) if len(times) else np.zeros((0, self.n_joints))

    def playback_time(self, elapsed_s: float) -> float:
        """Motion time after ``elapsed_s`` of wall-clock playback at ``speed``."""
        t = elapsed_s * self.speed
        if self.loop and self.duration_s > 0:
            return t % self.duration_s
        return min(t, self.duration_s)

    # -- edits (each emits ``changed``) -------------------------------------------------------

    def add(self, keyframe: Keyframe) -> int:
        """Insert ``keyframe``; returns its index.  Refuses a second keyframe at the same time."""
        self._check(keyframe, "keyframe")
        existing = self.index_at(keyframe.time_s)
        if existing is not None:
            raise ValueError(f"time_s: a keyframe already exists at {self.keyframes[existing].time_s:.3f} s")
        self.keyframes.append(keyframe)
        self.keyframes.sort(key=lambda key: key.time_s)
        self.duration_s = max(self.duration_s, keyframe.time_s)
        self._touch()
        return self.keyframes.index(keyframe)

    def remove(self, index: int) -> Keyframe:
        key = self.keyframes.pop(index)
        self._touch()
        return key

    def move(self, index: int, time_s: float) -> int:
        """Retime one keyframe to ``time_s``; returns its new index.  ValueError naming the argument
        for an index that is not a keyframe's or a time the motion file reader would refuse."""
        index = index_argument(index, "index", len(self.keyframes), "a keyframe index")
        time_s = number_argument(time_s, "time_s", TIME_WHAT, 0.0, MAX_TIME_S)
        other = self.index_at(time_s)
        if other is not None and other != index:
            raise ValueError(f"time_s: a keyframe already exists at {self.keyframes[other].time_s:.3f} s")
        key = self.keyframes[index].copy()  # keyframes are replaced, never changed in place
        key.time_s = float(time_s)
        self.keyframes[index] = key
        self.keyframes.sort(key=lambda k: k.time_s)
        self.duration_s = max(self.duration_s, key.time_s)
        self._touch()
        return self.keyframes.index(key)

    def retime(self, start_s: float, end_s: float, new_end_s: float) -> None:
        """Stretch or compress the time range [start_s, end_s] to [start_s, new_end_s]; keyframes
        after the range shift by the change, so the rest of the motion keeps its timing.  ValueError
        naming the argument for a time that is not a number, or a result the file reader would refuse
        (a keyframe or the duration beyond a day); nothing is changed then."""
        start_s = number_argument(start_s, "start_s", "a finite time in seconds")
        end_s = number_argument(end_s, "end_s", "a finite time in seconds")
        new_end_s = number_argument(new_end_s, "new_end_s", TIME_WHAT, 0.0, MAX_TIME_S)
        if not end_s > start_s or not new_end_s > start_s:
            raise ValueError("retime: expected start_s < end_s and start_s < new_end_s")
        scale = (new_end_s - start_s) / (end_s - start_s)
        shift = new_end_s - end_s
        for k, key in enumerate(self.keyframes):
            if key.time_s >= start_s:
                moved = start_s + (key.time_s - start_s) * scale if key.time_s <= end_s else key.time_s + shift
                if not (math.isfinite(moved) and 0.0 <= moved <= MAX_TIME_S):
                    raise ValueError(f"new_end_s: would move keyframes[{k}] to {moved:g} s; expected {TIME_WHAT}")
        if self.duration_s >= end_s and not self.duration_s + shift <= MAX_TIME_S:
            raise ValueError(f"new_end_s: would make the duration {self.duration_s + shift:g} s; "
                             f"expected {TIME_WHAT}")
        for k, key in enumerate(self.keyframes):
            if key.time_s >= start_s:
                key = self.keyframes[k] = key.copy()
                if key.time_s <= end_s:
                    key.time_s = start_s + (key.time_s - start_s) * scale
                else:
                    key.time_s += shift
        if self.duration_s >= end_s:
            self.duration_s = max(self.duration_s + shift, self.last_time_s)
        self.keyframes.sort(key=lambda k: k.time_s)
        self._touch()

    def set_posture(self, index: int, posture: np.ndarray, mask: np.ndarray | None = None) -> None:
        """Replace a keyframe's posture (and mask, when given)."""
        key = self.keyframes[index]
        new = Keyframe(key.time_s, posture, key.mask if mask is None else mask, key.interpolation, key.name)
        self._check(new, f"keyframes[{index}]")
        self.keyframes[index] = new
        self._touch()

    def set_interpolation(self, index: int, kind: str) -> None:
        if kind not in INTERPOLATIONS:
            raise ValueError(f"interpolation: expected one of {INTERPOLATIONS}, found {kind!r}")
        key = self.keyframes[index] = self.keyframes[index].copy()
        key.interpolation = kind
        self._touch()

    def mirror(self, index: int, mirror_posture, mirror_mask) -> None:
        """Mirror one keyframe left/right with the robot's mirror map functions."""
        key = self.keyframes[index]
        self.set_posture(index, mirror_posture(key.posture), mirror_mask(key.mask))

    def copy_joints(self, source: int, target: int, joints: Sequence[int]) -> None:
        """Copy the angles (and set flags) of ``joints`` from keyframe ``source`` to ``target``."""
        src, dst = self.keyframes[source], self.keyframes[target]
        posture, mask = dst.posture.copy(), dst.mask.copy()
        idx = np.asarray(joints, dtype=int)
        posture[idx] = src.posture[idx]
        mask[idx] = src.mask[idx]
        self.set_posture(target, posture, mask)

    def set_loop(self, loop: bool, duration_s: float | None = None) -> None:
        self.loop = bool(loop)
        if duration_s is not None:
            self.duration_s = max(float(duration_s), self.last_time_s)
        self._touch()

    def set_speed(self, speed: float) -> None:
        """ValueError naming ``speed`` for a factor the motion file reader would refuse."""
        self.speed = number_argument(speed, "speed", SPEED_WHAT, MIN_SPEED, MAX_SPEED)
        self.revision += 1
        self.changed.emit()

    def shared_copy(self) -> KeyframeMotion:
        """A copy that shares the keyframe objects (they are replaced on change, never changed in
        place): what an undo snapshot holds, made in a few microseconds whatever the length."""
        new = object.__new__(KeyframeMotion)
        new.__dict__.update(self.__dict__)
        new.keyframes = list(self.keyframes)
        new.rest_posture = self.rest_posture.copy()
        new.changed = Event()
        return new

    def copy(self) -> KeyframeMotion:
        """A deep copy (without the connected callbacks)."""
        return KeyframeMotion(
            self.joint_names, [k.copy() for k in self.keyframes], self.rest_posture.copy(),
            self.loop, self.duration_s, self.speed, self.robot, self.name, self.start,
        )

    def equals(self, other: KeyframeMotion, atol: float = 1e-9) -> bool:
        """Same joints, timing and postures (within ``atol`` rad)."""
        if self.joint_names != other.joint_names or len(self.keyframes) != len(other.keyframes):
            return False
        if self.loop != other.loop or abs(self.duration_s - other.duration_s) > 1e-6:
            return False
        if not self.keyframes:
            return True
        if any(a.interpolation != b.interpolation for a, b in zip(self.keyframes, other.keyframes, strict=True)):
            return False
        times, postures, masks = self._arrays()
        other_times, other_postures, other_masks = other._arrays()
        if np.any(np.abs(times - other_times) > 1e-6) or not np.array_equal(masks, other_masks):
            return False
        mine, theirs = postures[masks], other_postures[masks]
        return bool(np.all(np.abs(mine - theirs) <= atol + 1e-5 * np.abs(theirs)))  # np.allclose's rule

    def _arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(times (K,), postures (K, J), masks (K, J)) of the keyframes, in order; read-only.  After
        an edit that replaced a few keyframes only their rows are made again."""
        keys = self.keyframes
        cache = getattr(self, "_array_cache", None)
        if cache is not None and len(cache[0]) == len(keys):
            old, times, postures, masks = cache
            changed = [k for k, (a, b) in enumerate(zip(old, keys, strict=True)) if a is not b]
            if len(changed) <= ARRAY_PATCH_LIMIT:
                if changed:
                    times, postures, masks = times.copy(), postures.copy(), masks.copy()
                    for k in changed:
                        times[k], postures[k], masks[k] = keys[k].time_s, keys[k].posture, keys[k].mask
                self._array_cache = (list(keys), times, postures, masks)
                return times, postures, masks
        times = np.fromiter((k.time_s for k in keys), float, len(keys))
        postures, masks = np.stack([k.posture for k in keys]), np.stack([k.mask for k in keys])
        self._array_cache = (list(keys), times, postures, masks)
        return times, postures, masks

    # -- internals ------------------------------------------------------------------------------

    def _changed_joints(self, source) -> np.ndarray:
        """Which joints' tracks differ from those built last (all when the times, kinds, loop or
        the number of keyframes differ)."""
        last = getattr(self, "_track_source", None)
        if source is None or last is None or len(getattr(self, "_tracks", ())) != self.n_joints:
            return np.ones(self.n_joints, dtype=bool)
        times, postures, masks, kinds, period = source
        old_times, old_postures, old_masks, old_kinds, old_period = last
        if (period != old_period or times.shape != old_times.shape or not np.array_equal(times, old_times)
                or not np.array_equal(kinds, old_kinds)):
            return np.ones(self.n_joints, dtype=bool)
        return np.any(postures != old_postures, axis=0) | np.any(masks != old_masks, axis=0)

    def _check(self, key: Keyframe, where: str) -> None:
        if key.posture.shape != (self.n_joints,):
            raise ValueError(f"{where}.posture: expected {self.n_joints} angles, found {key.posture.shape[0]}")

    def _touch(self) -> None:
        self._table = None
        self.revision += 1
        self.changed.emit()

    def _build_table(self) -> TrackTable:
        """The sampling table; after an edit only the tracks of joints whose keyframe values or
        masks changed are made again (an edit of one joint of a long motion rebuilds one track)."""
        if self._table is not None:
            return self._table
        period = self.duration_s if self.loop and self.duration_s > 0 else 0.0
        tracks: list[JointTrack | None] = []
        source = None
        if self.keyframes:
            times, postures, masks = self._arrays()
            kinds = np.fromiter((KIND_CODES[k.interpolation] for k in self.keyframes), np.int8,
                                len(self.keyframes))
            source = (times, postures, masks, kinds, period)
        changed = self._changed_joints(source)
        previous = getattr(self, "_tracks", None)
        for j in range(self.n_joints):
            if not changed[j]:
                tracks.append(previous[j])
                continue
            chosen = masks[:, j] if self.keyframes else None
            tracks.append(JointTrack(times[chosen], postures[chosen, j], kinds[chosen], period)
                          if chosen is not None and chosen.any() else None)
        self._tracks, self._track_source = tracks, source
        self._table = TrackTable(tracks, self.rest_posture)
        return self._table
