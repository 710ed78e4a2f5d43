"""The CPG network (robot/cpg.py): stable integration at every step length, convergence to the
closed-form steady state, the Policy protocol, the .cpg.json format and its errors."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from robot.cpg import COUPLING, GAMMA, SAMPLE_STEP_S, CpgMotion, CpgState, Oscillator, steady_radius
from robot.errors import MotionFileError
from robot.formats.cpg_file import load_cpg, save_cpg
from robot.formats.motion_io import load_motion, save_motion

NAMES = ("a", "b", "c", "d")


def example() -> CpgMotion:
    motion = CpgMotion.resting(NAMES, base_frequency=3.0)
    motion = motion.with_oscillator(1, amplitude=0.52, phase=0.66, offset=0.78)
    return motion.with_oscillator(2, amplitude=0.26, phase=2.0, multiple=2).with_oscillator(3, offset=-0.3)


def test_steady_radius_solves_the_cubic():
    mu = np.array([0.0, 0.1, 0.26, 1.0])
    r = steady_radius(mu)
    assert np.allclose(GAMMA * (mu - r**2) * r + COUPLING, 0.0, atol=1e-9)
    assert r[0] == pytest.approx((COUPLING / GAMMA) ** (1 / 3))
    assert np.all(np.abs(r[1:] - np.sqrt(mu[1:])) < 1e-3)


@pytest.mark.parametrize("dt", [0.001, 0.01, 0.05, 0.1])
def test_integrator_is_stable_and_converges_to_the_closed_form(dt):
    motion = example()
    state = CpgState(motion)
    outputs = np.array([state.step(motion, dt) for _ in range(round(20.0 / dt))])
    assert np.all(np.isfinite(outputs))
    assert np.abs(outputs).max() < 2.0  # never more than offset + radius (0.78 + 0.72)
    settled = motion.steady_output([state.clock_phase])[0]
    assert np.allclose(outputs[-1], settled, atol=1e-6)
    assert state.phase(-1) == pytest.approx(3.0 * 20.0)
    # joint c runs at twice the clock: its unwrapped phase advanced twice as far (plus its lead)
    assert state.phase(2) == pytest.approx(2 * state.phase(-1) + 2.0, abs=1e-6)


def test_parameters_change_while_it_runs():
    motion = example()
    state = CpgState(motion)
    for _ in range(1000):
        state.step(motion, 0.01)
    edited = motion.with_oscillator(1, amplitude=0.0, offset=0.0).with_base_frequency(5.0)
    doubled = motion.with_oscillator(1, multiple=3)
    before = state.phase(1)
    state.step(doubled, 0.01)
    assert 0 < state.phase(1) - before < 0.2  # a changed multiple does not jump the measured phase
    for _ in range(3000):
        out = state.step(edited, 0.01)
    assert np.allclose(out, edited.steady_output([state.clock_phase])[0], atol=1e-6)
    assert abs(out[1]) < 0.05  # amplitude 0: only the small swing the clock's pull keeps up


def test_sample_is_deterministic_whatever_was_asked_before():
    motion = example()
    times = np.arange(0.0, 6.0, 0.1)
    forward = motion.sample_many(times)
    other = example()
    backward = np.array([other.sample(t) for t in times[::-1]])[::-1]
    assert np.array_equal(forward, backward)
    assert np.allclose(motion.sample(0.0), [0.0, 0.78, 0.0, -0.3])  # the resting state plus the offsets
    off_grid = motion.sample(1.234)
    state = CpgState(motion)
    for _ in range(round(1.23 / SAMPLE_STEP_S)):
        state.step(motion, SAMPLE_STEP_S)
    assert np.allclose(off_grid, state.step(motion, 0.004), atol=1e-12)


def test_policy_protocol_and_period():
    from robot.policy import Policy

    motion = example()
    assert isinstance(motion, Policy)
    assert motion.loop and motion.duration_s == pytest.approx(2 * math.pi / 3.0)
    assert motion.with_speed(2.0).playback_time(1.5) == pytest.approx(3.0)
    period = motion.period_samples(8)
    assert period.shape == (8, 4)
    assert period[0, 1] == pytest.approx(0.78 + steady_radius(np.array([0.52]))[0] * math.cos(0.66))


def test_edits_make_new_objects_and_validate():
    motion = example()
    edited = motion.with_oscillator(0, offset=0.2)
    assert edited is not motion and motion.oscillators[0].offset == 0.0 and edited.oscillators[0].offset == 0.2
    assert edited != motion and example() == motion
    with pytest.raises(ValueError, match="multiple"):
        motion.with_oscillator(0, multiple=0)
    with pytest.raises(ValueError, match="amplitude"):
        Oscillator(amplitude=-0.1)
    with pytest.raises(ValueError, match="base_frequency"):
        motion.with_base_frequency(0.0)


def test_json_round_trip_and_the_keyframe_loader_dispatch(tmp_path):
    motion = CpgMotion(example().joint_names, example().oscillators, 3.0, 1.5, "vision4g", "crawl", "prone")
    path = tmp_path / "x.cpg.json"
    save_cpg(motion, path)
    doc = json.loads(path.read_text())
    assert doc["format"] == "touchmotion-cpg" and doc["version"] == 1
    assert doc["oscillators"]["b"] == {"offset_rad": 0.78, "amplitude": 0.52, "phase_rad": 0.66, "multiple": 1}
    assert load_cpg(path) == motion
    reordered = load_motion(path, ["d", "c", "b", "a"])
    assert reordered.joint_names == ("d", "c", "b", "a") and reordered.oscillators[2].offset == 0.78
    save_motion(motion, tmp_path / "y.cpg.json")
    assert load_motion(tmp_path / "y.cpg.json") == motion
    with pytest.raises(MotionFileError, match=r"\.cpg\.json"):
        save_motion(motion, tmp_path / "y.json")


def _doc() -> dict:
    return {"format": "touchmotion-cpg", "version": 1, "joints": ["a", "b"], "base_frequency_rad_s": 1.0,
            "oscillators": {"a": {"offset_rad": 0.1, "amplitude": 0.2, "phase_rad": 0.3, "multiple": 2}}}


@pytest.mark.parametrize(("change", "where"), [
    (lambda d: d.update(format="touchmotion.keyframes"), "format"),
    (lambda d: d.update(version=3), "version"),
    (lambda d: d.update(version=2, rest="sways"), "rest"),
    (lambda d: d.pop("base_frequency_rad_s"), "base_frequency_rad_s"),
    (lambda d: d.update(base_frequency_rad_s=-1), "base_frequency_rad_s"),
    (lambda d: d.update(joints=["a", "a"]), "joints"),
    (lambda d: d.update(start="sitting"), "start"),
    (lambda d: d["oscillators"].update(z={}), "oscillators.z"),
    (lambda d: d["oscillators"]["a"].update(multiple=1.5), "oscillators.a.multiple"),
    (lambda d: d["oscillators"]["a"].update(multiple=0), "oscillators.a.multiple"),
    (lambda d: d["oscillators"]["a"].update(amplitude=-1), "oscillators.a.amplitude"),
    (lambda d: d["oscillators"]["a"].update(offset_rad="up"), "oscillators.a.offset_rad"),
    (lambda d: d["oscillators"]["a"].update(phase_rad=None), "oscillators.a.phase_rad"),
    (lambda d: d["oscillators"]["a"].update(speed=1), "oscillators.a.speed"),
    (lambda d: d["oscillators"].update(b=[1]), "oscillators.b"),
])
def test_bad_fields_name_the_file_and_field(tmp_path, change, where):
    doc = _doc()
    change(doc)
    path = tmp_path / "bad.cpg.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(MotionFileError) as error:
        load_cpg(path)
    assert error.value.where == where and str(path) in str(error.value)


def test_bad_files(tmp_path):
    path = tmp_path / "t.cpg.json"
    path.write_text('{"format": "touchmotion-cpg", ')
    with pytest.raises(MotionFileError, match="truncated"):
        load_cpg(path)
    path.write_bytes(b'{"name": "\xff"}')
    with pytest.raises(MotionFileError, match="byte 10"):
        load_cpg(path)
    with pytest.raises(MotionFileError, match="not found"):
        load_cpg(tmp_path / "missing.cpg.json")
    path.write_text(json.dumps(_doc()))
    with pytest.raises(MotionFileError, match="missing: c"):
        load_cpg(path, ["a", "b", "c"])
    missing = load_cpg(path)
    assert missing.oscillators[1] == Oscillator()  # a joint the table leaves out rests
