"""KeyframeMotion: interpolation kinds, masks, looping, speed and the edit operations."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robot.interpolation import JointTrack
from robot.motion import Keyframe, KeyframeMotion
from robot.policy import Policy

JOINTS = ["a", "b", "c"]


def motion(keys, **kwargs):
    return KeyframeMotion(JOINTS, [Keyframe(t, p, m, kind) for t, p, m, kind in keys], **kwargs)


def test_is_a_policy():
    assert isinstance(motion([(0, [0, 0, 0], None, "linear")]), Policy)


def test_linear_midpoint_and_hold_after_the_end():
    m = motion([(0, [0, 0, 0], None, "linear"), (2, [1, -2, 4], None, "linear")])
    assert m.sample(1.0) == pytest.approx([0.5, -1, 2])
    assert m.sample(5.0) == pytest.approx([1, -2, 4])
    assert m.sample(0.0) == pytest.approx([0, 0, 0])


def test_minjerk_starts_and_stops_at_rest():
    m = motion([(0, [0, 0, 0], None, "minjerk"), (1, [1, 1, 1], None, "minjerk")])
    eps = 1e-4
    assert (m.sample(eps)[0] - m.sample(0)[0]) / eps == pytest.approx(0, abs=1e-3)
    assert (m.sample(1)[0] - m.sample(1 - eps)[0]) / eps == pytest.approx(0, abs=1e-3)
    assert m.sample(0.5)[0] == pytest.approx(0.5)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-2, 2), min_size=3, max_size=8), st.lists(st.floats(0.05, 1.0), min_size=8, max_size=8))
def test_smooth_never_overshoots_the_keyframes(values, gaps):
    times = np.cumsum([0.0] + gaps[: len(values) - 1])
    track = JointTrack(times, np.array(values), ["smooth"] * len(values))
    for k in range(len(values) - 1):
        lo, hi = min(values[k], values[k + 1]), max(values[k], values[k + 1])
        for t in np.linspace(times[k], times[k + 1], 15):
            assert lo - 1e-9 <= track(t) <= hi + 1e-9


def test_smooth_is_continuous_in_velocity():
    m = motion([(0, [0, 0, 0], None, "smooth"), (1, [1, 0, 0], None, "smooth"), (2, [3, 0, 0], None, "smooth")])
    eps = 1e-5
    left = (m.sample(1) - m.sample(1 - eps))[0] / eps
    right = (m.sample(1 + eps) - m.sample(1))[0] / eps
    assert left == pytest.approx(right, rel=1e-3)


def test_segment_kind_comes_from_the_starting_keyframe():
    m = motion([(0, [0, 0, 0], None, "linear"), (1, [1, 1, 1], None, "minjerk"), (2, [0, 0, 0], None, "linear")])
    assert m.sample(0.25)[0] == pytest.approx(0.25)
    assert m.sample(1.25)[0] == pytest.approx(1 - (0.25**3 * (10 - 15 * 0.25 + 6 * 0.0625)))


def test_masked_joint_is_interpolated_through_the_keyframe():
    m = motion([
        (0, [0, 0, 0], None, "linear"),
        (1, [5, 9, 5], [True, False, True], "linear"),
        (2, [0, 2, 0], None, "linear"),
    ])
    assert m.sample(1.0) == pytest.approx([5, 1, 5])


def test_joint_no_keyframe_sets_uses_the_rest_posture():
    m = motion([(0, [1, 1, 1], [True, False, True], "linear")], rest_posture=[0, 7, 0])
    assert m.sample(3.0)[1] == 7


def test_loop_wraps_back_to_the_first_keyframe():
    m = motion([(0, [0, 0, 0], None, "linear"), (1, [2, 2, 2], None, "linear")], loop=True, duration_s=2.0)
    assert m.sample(1.5)[0] == pytest.approx(1.0)
    assert m.sample(2.0)[0] == pytest.approx(0.0)
    assert m.sample(3.0)[0] == pytest.approx(2.0)


def test_smooth_loop_is_periodic():
    m = motion([(0, [0, 0, 0], None, "smooth"), (0.5, [1, 0, 0], None, "smooth"), (1.0, [0, 1, 0], None, "smooth")],
               loop=True, duration_s=1.5)
    for t in np.linspace(0, 1.5, 11):
        assert m.sample(t) == pytest.approx(m.sample(t + 1.5))


def test_playback_time_applies_speed_and_looping():
    m = motion([(0, [0, 0, 0], None, "linear"), (1, [1, 1, 1], None, "linear")], loop=True, duration_s=2.0, speed=0.5)
    assert m.playback_time(3.0) == pytest.approx(1.5)
    assert m.playback_time(5.0) == pytest.approx(0.5)
    m.loop = False
    assert m.playback_time(100.0) == pytest.approx(2.0)


def test_add_move_remove_and_the_changed_event():
    m = motion([(0, [0, 0, 0], None, "linear"), (2, [1, 1, 1], None, "linear")])
    events = []
    m.changed.connect(lambda: events.append(1))
    index = m.add(Keyframe(1.0, [5, 5, 5]))
    assert index == 1 and m.sample(1.0) == pytest.approx([5, 5, 5])
    with pytest.raises(ValueError, match="already exists"):
        m.add(Keyframe(1.0005, [0, 0, 0]))
    assert m.move(1, 3.0) == 2
    assert m.times == pytest.approx([0, 2, 3])
    with pytest.raises(ValueError, match="already exists"):
        m.move(2, 2.0)
    m.remove(0)
    assert m.times == pytest.approx([2, 3])
    assert len(events) == 3


def test_retime_stretches_a_range_and_shifts_the_rest():
    m = motion([(t, [t, 0, 0], None, "linear") for t in (0, 1, 2, 3)])
    m.retime(1.0, 2.0, 3.0)
    assert m.times == pytest.approx([0, 1, 3, 4])
    assert m.duration_s == pytest.approx(4)
    with pytest.raises(ValueError):
        m.retime(2.0, 1.0, 3.0)


def test_copy_joints_between_keyframes():
    m = motion([(0, [1, 2, 3], None, "linear"), (1, [0, 0, 0], [True, False, False], "linear")])
    m.copy_joints(0, 1, [1])
    assert m.keyframes[1].posture == pytest.approx([0, 2, 0])
    assert list(m.keyframes[1].mask) == [True, True, False]


def test_mirror_a_keyframe_with_the_robot_map(vision4g):
    posture = vision4g.default_posture.copy()
    posture[vision4g.joint_index["RshoulderPitch"]] = -1.0
    m = KeyframeMotion(vision4g.joint_names, [Keyframe(0, posture)])
    m.mirror(0, vision4g.mirror, vision4g.mirror_mask)
    assert m.keyframes[0].posture[vision4g.joint_index["LshoulderPitch"]] == pytest.approx(-1.0)


def test_invalid_keyframes_are_refused_with_the_field_named():
    with pytest.raises(ValueError, match="posture\\[1\\]"):
        Keyframe(0, [0, float("nan"), 0])
    with pytest.raises(ValueError, match="time_s"):
        Keyframe(-1, [0, 0, 0])
    with pytest.raises(ValueError, match="interpolation"):
        Keyframe(0, [0, 0, 0], interpolation="cubic")
    with pytest.raises(ValueError, match="expected 3 angles"):
        KeyframeMotion(JOINTS, [Keyframe(0, [0, 0])])


def scalar_track_value(track, t):
    """One joint at one time, evaluated the plain scalar way (the reference for the table)."""
    from robot.interpolation import INTERPOLATIONS

    ext_t, ext_v, slopes = track._ext_t, track._ext_v, track._slopes
    kinds = [INTERPOLATIONS[code] for code in track._ext_codes]
    if track.period > 0:
        t = track.times[0] + (t - track.times[0]) % track.period
    if t <= ext_t[0] or len(ext_t) == 1:
        return float(ext_v[0])
    if t >= ext_t[-1]:
        return float(ext_v[-1])
    k = int(np.searchsorted(ext_t, t, side="right")) - 1
    t0, t1, y0, y1, m0, m1 = ext_t[k], ext_t[k + 1], ext_v[k], ext_v[k + 1], slopes[k], slopes[k + 1]
    h = t1 - t0
    s = 0.0 if h <= 0 else min(max((t - t0) / h, 0.0), 1.0)
    if kinds[k] == "linear":
        return y0 + (y1 - y0) * s
    if kinds[k] == "minjerk":
        return y0 + (y1 - y0) * (s**3 * (10 - 15 * s + 6 * s * s))
    s2, s3 = s * s, s * s * s
    return (2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * h * m0 + (-2 * s3 + 3 * s2) * y1 + (s3 - s2) * h * m1


@pytest.mark.parametrize("cells", [0, 1 << 16])  # the knots searched joint by joint, or counted at once
@pytest.mark.parametrize("loop", [True, False])
def test_sampling_all_joints_at_once_gives_the_scalar_values_exactly(loop, cells, monkeypatch):
    """The table samples all joints (and many times) in one call, with the very same numbers as
    the scalar evaluation: masks, mixed kinds, a wrapped loop, before and after the keys."""
    monkeypatch.setattr("robot.interpolation.COUNT_CELLS", cells)
    m = motion([(0.2, [0, 1, 2], [True, True, False], "smooth"), (0.9, [1, -1, 0], [True, False, True], "minjerk"),
                (1.6, [0.5, 2, -1], None, "linear"), (2.1, [-1, 0, 1], [False, True, True], "smooth")],
               loop=loop, duration_s=2.5, rest_posture=[0, 0, 0.3])
    times = np.concatenate((np.linspace(-1, 6, 701), m.times, [2.5, 5.0]))
    period = m.duration_s if loop else 0.0
    tracks = []
    for j in range(3):
        keys = [k for k in m.keyframes if k.mask[j]]
        tracks.append(JointTrack(np.array([k.time_s for k in keys]), np.array([k.posture[j] for k in keys]),
                                 [k.interpolation for k in keys], period))
    expected = np.array([[scalar_track_value(track, t) for track in tracks] for t in times])
    assert np.array_equal(m.sample_many(times), expected)
    assert np.array_equal(np.array([m.sample(t) for t in times]), expected)
    assert m.sample_many([]).shape == (0, 3)


def test_an_edit_of_one_joint_rebuilds_only_its_track_and_samples_as_a_fresh_motion():
    rng = np.random.default_rng(4)
    keys = [Keyframe(0.1 * k, rng.normal(0, 0.3, 4), interpolation="smooth") for k in range(30)]
    motion = KeyframeMotion(["a", "b", "c", "d"], keys)
    times = np.linspace(0, 3, 97)
    motion.sample_many(times)
    before = list(motion._tracks)
    posture = motion.keyframes[10].posture.copy()
    posture[2] += 0.4
    motion.set_posture(10, posture)
    got = motion.sample_many(times)
    after = motion._tracks
    assert [a is b for a, b in zip(before, after, strict=True)] == [True, True, False, True]
    fresh = KeyframeMotion(["a", "b", "c", "d"], [Keyframe(k.time_s, k.posture, k.mask, k.interpolation)
                                                  for k in motion.keyframes])
    assert np.array_equal(got, fresh.sample_many(times))
    motion.set_loop(True)  # the period changes every track
    looped = motion.sample_many(times)
    assert all(a is not b for a, b in zip(after, motion._tracks, strict=True))
    fresh.set_loop(True)
    assert np.array_equal(looped, fresh.sample_many(times))
