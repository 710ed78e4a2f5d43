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
