"""One document protocol, two kinds: what broke when the CPG was handled beside the keyframes
by ``if``s (the pedal after File → New CPG, a new CPG swinging, a stale phase), and the editor
driving either kind the same way."""

import math

import numpy as np
import pytest

from app.core import Editor
from app.core.cpg_document import CpgDocument
from app.core.document_kinds import KINDS, kind_of
from app.core.documents import new_cpg_motion
from app.core.keyframe_document import KeyframeDocument, new_motion
from gui_helpers import FakeClock
from robot.cpg import AMPLITUDE_FADE, CpgState
from robot.formats.cpg_file import save_cpg


@pytest.fixture
def editor(vision4g):
    ed = Editor(vision4g, None, clock=FakeClock())
    yield ed
    ed.close()


def run(editor, seconds, step=0.02):
    for _ in range(round(seconds / step)):
        editor.clock.now += step
        editor.tick()


def test_the_pedal_after_a_touch_then_new_cpg_leaves_touches_allowed(editor):
    messages = []
    editor.message.connect(messages.append)
    editor.touch({"RarmFront": 0.6})
    editor.new_cpg()
    assert editor.pedal_down() is False  # nothing of this document to teach
    assert editor.state.touch_allowed and not editor.teaching.active
    assert "fixed protocol" in messages[-1]
    editor.new()  # back to keyframes: the touch before the CPG is not this document's either
    assert editor.pedal_down() is False and editor.state.touch_allowed
    before = editor.posture()
    editor.touch({"RarmFront": 0.6})  # touches are taken, and the pedal teaches them
    assert editor.history.labels()[-1].startswith("Touch")
    assert editor.pedal_down() is True
    assert editor.posture() == pytest.approx(before)


def test_a_new_document_while_teaching_keeps_what_was_shown(editor):
    editor.touch({"RarmFront": 0.6})
    editor.pedal_down()
    editor.set_joint("RshoulderPitch", 0.4)
    editor.new_cpg()
    assert editor.teaching.counts.taught == 1  # left provision, the meaning stored
    assert editor.state.touch_allowed and not editor.teaching.active


def test_a_new_cpg_stands_still_until_given_an_amplitude(editor):
    editor.new_cpg()
    editor.play()
    postures = []
    for _ in range(400):
        editor.clock.now += 0.02
        editor.tick()
        postures.append(editor.posture())
    assert np.ptp(np.array(postures), axis=0).max() < 1e-12
    assert editor.posture() == pytest.approx(editor.robot.default_posture)
    arm = editor.robot.joint_index["RshoulderPitch"]
    editor.set_oscillator(arm, amplitude=0.2)  # now that joint swings, about sqrt(mu) either side
    swing = []
    for _ in range(400):
        editor.clock.now += 0.02
        editor.tick()
        swing.append(editor.posture()[arm])
    assert np.ptp(swing[200:]) == pytest.approx(2 * math.sqrt(0.2), rel=0.05)


def test_an_amplitude_a_touch_gives_swings_as_the_thesis_says(vision4g):
    """Only amplitudes below the fade are changed: at mu >= AMPLITUDE_FADE the output is
    Re z + o, as in Eq. 5.3."""
    motion = new_cpg_motion(vision4g).with_oscillator(2, amplitude=AMPLITUDE_FADE)
    state = CpgState(motion)
    for _ in range(500):
        out = state.step(motion, 0.01)
    assert out[2] == pytest.approx(state.z[2].real + motion.oscillators[2].offset, abs=1e-15)


def test_opening_a_cpg_starts_at_phase_zero(editor, tmp_path):
    motion = new_cpg_motion(editor.robot).with_oscillator(2, amplitude=0.3)
    path = tmp_path / "swing.cpg.json"
    save_cpg(motion, path)
    editor.open(path)
    editor.play()
    run(editor, 1.3)
    editor.pause()
    assert editor.cursor_s > 0.5
    editor.open(path)
    assert editor.cursor_s == 0.0
    assert editor.posture() == pytest.approx(editor.document.posture_at(0.0))
    assert editor.state.running is None


def test_a_cpg_period_is_drawn_within_the_joint_limits(vision4g):
    ankle = vision4g.joint_index["LanklePitch"]
    motion = new_cpg_motion(vision4g).with_oscillator(ankle, amplitude=3.0)  # swings +-1.7 rad
    document = CpgDocument(vision4g, motion)
    _, postures = document.period_curves(240)
    assert postures[:, ankle].max() == pytest.approx(vision4g.upper_rad[ankle])
    assert postures[:, ankle].min() == pytest.approx(vision4g.lower_rad[ankle])
    assert np.all(postures >= vision4g.lower_rad - 1e-12) and np.all(postures <= vision4g.upper_rad + 1e-12)


def test_every_kind_is_found_by_its_motion(vision4g):
    assert kind_of(new_motion(vision4g)) is KeyframeDocument
    assert kind_of(new_cpg_motion(vision4g)) is CpgDocument
    assert {k.kind for k in KINDS} == {"keyframes", "cpg"}
    with pytest.raises(TypeError, match="not a motion"):
        kind_of(object())


@pytest.mark.parametrize("make", ["new", "new_cpg"])
def test_the_editor_drives_either_kind_through_one_protocol(editor, make):
    """Set a posture, undo, play, pause, stop and describe: the same calls for either kind."""
    getattr(editor, make)()
    document = editor.document
    neck = editor.robot.joint_index["neck"]
    editor.cursor_s = 1.0
    editor.set_joint("neck", -0.1)
    editor.cursor_s = 0.5
    editor.set_joint("neck", 0.25)
    assert editor.posture()[neck] == pytest.approx(0.25)
    assert editor.undo() and editor.posture()[neck] == pytest.approx(document.posture_at(0.5)[neck])
    editor.cursor_s = 0.0
    editor.play()
    run(editor, 0.5)
    assert editor.playing and 0.4 < editor.cursor_s < 0.6
    editor.pause()
    editor.stop()
    assert editor.cursor_s == 0.0
    kind, count = document.describe()
    assert kind == document.kind and count >= 1
    assert document.document()["format"]


def test_a_thesis_network_follows_the_clock_and_its_file_stays_version_1(vision4g, tmp_path):
    """The experiments' and the bundled files' networks are the thesis's: an oscillator with no
    amplitude swings by the coupling's (w / gamma)^(1/3); the editor's new CPG holds instead, and
    says so in its file (version 2); each reads back as it was written."""
    from robot.cpg import COUPLING, GAMMA, CpgMotion
    from robot.formats.cpg_file import cpg_document, load_cpg

    thesis = CpgMotion.resting(vision4g.joint_names)
    assert thesis.rest == "follows" and cpg_document(thesis)["version"] == 1 and "rest" not in cpg_document(thesis)
    swing = np.ptp(thesis.period_samples(240), axis=0)
    assert swing == pytest.approx(2 * (COUPLING / GAMMA) ** (1 / 3), rel=1e-3)
    held = new_cpg_motion(vision4g)
    assert held.rest == "holds" and np.ptp(held.period_samples(240), axis=0).max() == 0.0
    path = tmp_path / "held.cpg.json"
    save_cpg(held, path)
    assert cpg_document(held)["version"] == 2 and load_cpg(path, vision4g.joint_names).rest == "holds"
    save_cpg(thesis, path)
    assert load_cpg(path, vision4g.joint_names).rest == "follows"


def test_the_bundled_cpg_samples_are_thesis_networks(vision4g):
    from conftest import MOTIONS
    from robot.formats.cpg_file import load_cpg

    for path in sorted(MOTIONS.glob("*.cpg.json")):
        assert load_cpg(path, vision4g.joint_names).rest == "follows", path.name


def test_a_medium_press_on_a_joint_that_holds_still_always_starts_its_swing(vision4g):
    """Whatever the hidden oscillator's phase at the push, a medium press on a resting joint of
    the editor's new CPG gives it an amplitude (it has no visible swing to push against)."""
    from robot.cpg_touch import DELTA_A, THETA_A, CpgTouch, apply_cpg_touch, touched_joint

    motion = new_cpg_motion(vision4g)
    sensor = "RarmFront"
    joint, _ = touched_joint(vision4g, vision4g, sensor, vision4g.default_posture)
    state = CpgState(motion)
    grown = 0
    for _ in range(10):  # ten push times through the period
        for _ in range(50):
            state.step(motion, 0.01)
        touch = CpgTouch(sensor, 1.5 * THETA_A, None, state.copy())
        after, _ = apply_cpg_touch(motion, vision4g, vision4g, touch, vision4g.default_posture, state)
        grown += after.oscillators[joint].amplitude == pytest.approx(DELTA_A)
    assert grown == 10


def test_a_playing_cpg_goes_on_after_its_clock_went_back(vision4g):
    """A simulated robot reset puts its clock back to 0: the network runs on from there."""
    from app.core.cpg_editing import CpgRun
    from robot.collision import SelfCollision

    motion = new_cpg_motion(vision4g).with_oscillator(2, amplitude=0.3)
    run = CpgRun(vision4g, SelfCollision(vision4g))
    run.start(motion, 50.0, vision4g.default_posture)
    assert run.advance(motion, 50.5)
    phase = run.phase(None)
    assert not run.advance(motion, 0.1)  # the clock went back: followed from here
    assert run.advance(motion, 0.3)
    assert run.phase(None) - phase == pytest.approx(0.2 * motion.base_frequency)


def test_setting_a_joint_of_a_paused_cpg_moves_that_joint_s_offset_only(editor):
    editor.new_cpg()
    arm = editor.robot.joint_index["RshoulderRoll"]
    editor.set_oscillator(arm, amplitude=0.3)  # swings through the body: stopped short while it runs
    editor.play()
    run(editor, 2.0)
    editor.pause()
    before = editor.motion
    editor.set_joint("neck", 0.2)
    neck = editor.robot.joint_index["neck"]
    moved = [j for j, (a, b) in enumerate(zip(before.oscillators, editor.motion.oscillators, strict=True))
             if a != b]
    assert moved == [neck]


def test_an_emergency_stop_pauses_playback(editor):
    editor.connect("model")
    editor.cursor_s = 1.0
    editor.set_joint("neck", 0.3)
    editor.cursor_s = 0.0
    editor.play()
    run(editor, 0.2)
    assert editor.playing
    editor.emergency_stop("test")
    assert not editor.playing
    editor.robot_session.resume()
    run(editor, 0.2)
    assert not editor.playing  # Resume does not set the motion going by itself


def test_a_recorded_run_with_no_base_pose_is_drawn_standing(editor):
    from robot.backend import RobotState
    from robot.recording import Recording

    recording = Recording(editor.robot.joint_names, backend="serial")
    for t in (0.0, 0.5):
        recording.append(t, RobotState(t, editor.robot.default_posture, np.ones(editor.robot.n_joints, bool),
                                       np.zeros(editor.robot.n_sensors), np.zeros(2)))
    editor.state.set_recording(recording, show=True)
    qpos, _ = editor.state.display()
    assert qpos == pytest.approx(editor.robot.grounded_qpos(editor.robot.default_posture))
