"""CPG documents in the editor core, without Qt: new, open and save; the network played told the
time on the model and on the simulated robot; touches read by the thesis's protocol while it runs,
each one undo step; the slider view's edits; the session log and its replay; self-collision
prevention while it runs."""

import math
import time

import numpy as np
import pytest

from app.core import Editor
from app.core.documents import new_cpg_motion, same_motion
from app.core.session_log import Replayer, SessionRecorder, read_session
from conftest import MOTIONS
from robot.backend import ModelOnlyBackend, RobotState
from robot.cpg import CpgMotion
from robot.cpg_touch import DELTA_A, DELTA_O, DELTA_OMEGA0
from robot.formats.motion_io import load_motion, save_motion

TICK_S = 0.02


class Clock:
    def __init__(self):
        self.now = 50.0

    def __call__(self):
        return self.now


def sample_cpg(robot) -> CpgMotion:
    """The crawl sample when it is there, else a CPG with two swinging arms made here."""
    path = MOTIONS / "crawl.cpg.json"
    if path.exists():
        return load_motion(path, robot.joint_names, robot)
    motion = new_cpg_motion(robot)
    motion = motion.with_oscillator(robot.joint_index["RshoulderPitch"], amplitude=0.3)
    return motion.with_oscillator(robot.joint_index["LshoulderPitch"], amplitude=0.3, phase=math.pi)


@pytest.fixture
def editor(vision4g, tmp_path):
    clock = Clock()
    ed = Editor(vision4g, None, clock=clock)
    path = tmp_path / "arms.cpg.json"
    save_motion(sample_cpg(vision4g), path)
    ed.open(path)
    yield ed
    ed.close()


def run_for(editor, seconds):
    """``seconds`` of the motion clock: the test's wall clock, or a simulated robot's own time (the
    network runs on it), waited for in real time."""
    _, start = editor.robot_session.motion_clock(editor.clock.now)
    for k in range(1, round(seconds / TICK_S) + 1):
        editor.clock.now += TICK_S
        deadline = time.monotonic() + 5
        while editor.robot_session.motion_clock(editor.clock.now)[1] < start + k * TICK_S - 1e-9:
            assert time.monotonic() < deadline, "the simulation stopped"
            time.sleep(0.002)
        editor.tick()


def hold(editor, sensor, seconds, after_s=0.0):
    """Press ``sensor`` for ``seconds`` of the running network, then let it run ``after_s``."""
    index = [editor.robot.sensor_index[sensor]]
    editor.press(index)
    run_for(editor, seconds)
    editor.release(sensors=index)
    run_for(editor, after_s)


def oscillator(editor, joint):
    return editor.motion.oscillators[editor.robot.joint_index[joint]]


def changed(before, after):
    """{(joint, field): (old, new)} of the oscillator parameters that differ."""
    return {(j, field): (getattr(a, field), getattr(b, field))
            for j, (a, b) in enumerate(zip(before.oscillators, after.oscillators, strict=True))
            for field in ("offset", "amplitude", "phase", "multiple") if getattr(a, field) != getattr(b, field)}


def touch_each_parameter(editor):
    """Long, medium, tap, double tap on the right arm and a double tap on the torso: offset,
    amplitude, phase, multiple and base frequency each change (one undo step each)."""
    period = editor.motion.period_s  # a press's length is the phase its joint advances: s * 2 pi / period
    before = editor.motion
    hold(editor, "RarmFront", 0.6 * period)  # > pi: the offset
    ((_, field), (old, new)), = changed(before, editor.motion).items()
    assert field == "offset" and abs(new - old) == pytest.approx(DELTA_O)
    before = editor.motion
    hold(editor, "RarmFront", 0.25 * period)  # pi/6 .. pi: the amplitude (mu stays >= 0)
    ((_, field), (old, new)), = changed(before, editor.motion).items()
    assert field == "amplitude" and (abs(new - old) == pytest.approx(DELTA_A) or new == 0)
    before = editor.motion
    hold(editor, "RarmFront", 0.04 * period, after_s=0.4 * period)  # a tap, then no second: the phase
    assert [field for _, field in changed(before, editor.motion)] == ["phase"]
    before = editor.motion
    hold(editor, "RarmFront", 0.04 * period, after_s=0.1 * period)  # two taps, the second longer: multiple + 1
    hold(editor, "RarmFront", 0.2 * period, after_s=0.05 * period)
    ((_, field), (old, new)), = changed(before, editor.motion).items()
    assert field == "multiple" and new == old + 1
    base = editor.motion.base_frequency
    hold(editor, "bodyFront", 0.04 * period, after_s=0.1 * period)  # two taps on the torso: base frequency
    hold(editor, "bodyFront", 0.2 * period, after_s=0.05 * period)
    assert editor.motion.base_frequency == pytest.approx(base + DELTA_OMEGA0)


@pytest.mark.parametrize("backend", ["model", "sim:flat"])
def test_touches_while_it_runs_change_each_parameter_undo_save_reopen(editor, backend, tmp_path):
    editor.connect(backend)
    if backend.startswith("sim"):
        deadline = time.monotonic() + 10
        while (editor.state.live is None or editor.state.live.time_s < 0.1) and time.monotonic() < deadline:
            time.sleep(0.02)
            editor.tick()
    editor.play()
    run_for(editor, 1.0)
    assert editor.state.running is not None and 0 <= editor.cursor_s < editor.motion.period_s
    touch_each_parameter(editor)
    labels = editor.history.labels()
    assert len(labels) == 5 and "offset" in labels[0] and "amplitude" in labels[1] and "phase" in labels[2]
    assert "multiple" in labels[3] and "base frequency" in labels[4]
    assert editor.dirty
    edited = editor.motion
    assert editor.undo()  # the base frequency back
    assert editor.motion.base_frequency == pytest.approx(edited.base_frequency - DELTA_OMEGA0)
    assert editor.motion.oscillators == edited.oscillators
    run_for(editor, 0.2)  # the network runs on with the motion as it is now: no restart
    assert editor.playing
    editor.pause()
    if backend.startswith("sim"):
        assert editor.state.recording is not None and len(editor.state.recording) > 100  # the run on the robot
    kept = editor.motion
    editor.save(tmp_path / "touched.cpg.json")
    assert not editor.dirty
    editor.new()
    editor.open(tmp_path / "touched.cpg.json")
    assert same_motion(editor.motion, kept, atol=1e-6)


def test_the_cursor_is_the_running_network_s_phase_and_edits_do_not_restart_it(editor):
    editor.play()
    run_for(editor, 0.5)
    network = editor.document.run.network
    clock_phase = network.phase(-1)
    assert editor.cursor_s == pytest.approx((clock_phase % (2 * math.pi)) / editor.motion.base_frequency)
    editor.set_oscillator("neck", amplitude=0.05)
    run_for(editor, 0.1)
    assert editor.document.run.network is network  # the same network, new parameters
    assert network.phase(-1) == pytest.approx(clock_phase + 0.1 * editor.motion.base_frequency, rel=1e-6)


def test_slider_view_edits_are_undo_steps_and_bad_values_are_told(editor):
    messages = []
    editor.message.connect(messages.append)
    editor.set_oscillator("RkneePitch1", offset=0.3, multiple=2)
    editor.set_base_frequency(2.0)
    assert editor.history.labels() == ["Set RkneePitch1 offset, multiple", "Base frequency 2.000 rad/s"]
    assert oscillator(editor, "RkneePitch1").multiple == 2
    editor.set_oscillator("RkneePitch1", amplitude=-1.0)
    assert "amplitude" in messages[-1] and len(editor.history.labels()) == 2
    editor.undo()
    editor.undo()
    assert same_motion(editor.motion, sample_cpg(editor.robot))
    with pytest.raises(ValueError, match="speed"):
        editor.set_oscillator("neck", speed=2)
    editor.set_speed(1.5)  # the transport's speed: the network runs 1.5 times the wall clock
    assert editor.motion.speed == 1.5 and editor.history.labels()[-1] == "Speed 1.50×"
    editor.play()
    clock_phase = editor.document.run.network.phase(-1)
    run_for(editor, 1.0)
    assert editor.document.run.network.phase(-1) - clock_phase == pytest.approx(1.5 * editor.motion.base_frequency)


def test_keyframe_edits_are_refused_on_a_cpg_with_a_message(editor):
    messages = []
    editor.message.connect(messages.append)
    before = editor.motion
    editor.add_keyframe()
    editor.delete_keyframe()
    editor.set_interpolation("linear")
    editor.set_loop(False)
    assert editor.motion is before and not editor.history.labels()
    assert any("no keyframes" in m for m in messages)
    with pytest.raises(ValueError, match="CPG"):
        editor.touch({"bodyFront": 0.5})


def test_a_slider_or_a_posture_on_a_cpg_moves_the_offsets_to_it(editor):
    """The posture a CPG holds at the cursor is its settled output at that phase: setting a joint
    there (a slider, ZED SET) or a whole posture moves the offsets, one undo step each."""
    neck = editor.robot.joint_index["neck"]
    editor.cursor_s = 0.7
    before = editor.motion
    editor.set_joint("neck", 0.3)
    assert editor.posture()[neck] == pytest.approx(0.3)
    assert [j for j, f in changed(before, editor.motion)] == [neck]  # the neck's offset, nothing else
    target = editor.robot.clamp(editor.posture() + 0.05)
    editor.set_posture(target)
    assert editor.posture() == pytest.approx(target)
    assert editor.history.labels() == ["Set neck", "Set posture"]
    editor.undo()
    editor.undo()
    assert editor.motion == before


def test_a_press_while_paused_is_told_not_read(editor):
    messages = []
    editor.message.connect(messages.append)
    hold(editor, "RarmFront", 3.0)
    assert not editor.history.labels()
    assert "Play the CPG" in messages[-1]


def test_new_cpg_is_the_resting_network_standing(editor):
    editor.new_cpg()
    motion = editor.motion
    assert all(o.amplitude == 0 and o.multiple == 1 and o.phase == 0 for o in motion.oscillators)
    assert np.array([o.offset for o in motion.oscillators]) == pytest.approx(editor.robot.default_posture)
    assert not editor.dirty and editor.path is None


def test_the_session_replays_to_the_same_cpg(editor, tmp_path):
    log = tmp_path / "session.jsonl"
    recorder = SessionRecorder(log, editor)
    editor.play()
    run_for(editor, 0.5)
    touch_each_parameter(editor)
    editor.undo()
    editor.set_oscillator("neck", offset=0.1)
    editor.pause()
    recorder.close()
    events = read_session(log)
    assert sum(e["type"] == "cpg_touch" for e in events) == 5
    replayer = Replayer(events, editor.robot, log)
    result = replayer.run()
    assert result.touches == 5
    assert result.matches_recording, result.mismatches
    assert same_motion(replayer.editor.motion, editor.motion, atol=1e-9)
    assert replayer.editor.history.labels()[:4] == editor.history.labels()[:4]  # the touches, named alike
    replayer.editor.close()


def test_a_swing_through_the_torso_is_stopped_short_and_the_parts_are_flagged(vision4g):
    clock = Clock()
    editor = Editor(vision4g, None, clock=clock)
    editor.new_cpg()
    editor.set_oscillator("RshoulderRoll", amplitude=0.3)  # swings the right arm inwards through the body
    editor.connect("model")
    collisions = editor.robot_session.collisions
    editor.play()
    flagged, collided_outputs = set(), 0
    names = {k: p.name for k, p in enumerate(vision4g.parts)}
    for _ in range(round(editor.motion.period_s / TICK_S)):
        clock.now += TICK_S
        editor.tick()
        run = editor.document.run
        assert not collisions.colliding(run.commanded)  # never commanded into a collision
        assert not collisions.colliding(editor.robot_session.backend.latest_state().posture)
        if collisions.colliding(run.output):
            collided_outputs += 1
            assert run.would_collide
            flagged |= {names[k] for k in editor.document.would_collide}
    assert collided_outputs > 5  # the output did swing into the body ...
    assert editor.document.run.stopped_short >= collided_outputs  # ... was not commanded whole ...
    assert {"Rarm", "body"} <= flagged  # ... and the parts it would have hit were flagged (drawn red)
    editor.close()


class SkinBackend(ModelOnlyBackend):
    """No robot, but a skin whose sensors the test presses (a robot with the "touch" capability)."""

    capabilities = frozenset({"power", "touch"})

    def __init__(self, robot, clock):
        super().__init__(robot, clock=clock)
        self.touch = np.zeros(robot.n_sensors)

    def latest_state(self):
        state = super().latest_state()
        return RobotState(state.time_s, state.posture, state.powered, self.touch.copy(), state.orientation)


def test_a_real_skin_s_presses_are_read_by_the_protocol(editor):
    skin = SkinBackend(editor.robot, editor.clock)
    editor.robot_session.connect_backend(skin)
    editor.play()
    run_for(editor, 0.5)
    before = editor.motion
    sensor = editor.robot.sensor_index["RarmFront"]
    skin.touch[sensor] = 0.6  # held for 0.25 of a period: a medium press, as with the mouse
    run_for(editor, 0.25 * editor.motion.period_s)
    skin.touch[sensor] = 0.0
    run_for(editor, 0.1)
    assert [field for _, field in changed(before, editor.motion)] == ["amplitude"]
    assert "amplitude" in editor.history.labels()[-1]


def test_a_session_that_opens_a_cpg_over_keyframes_replays(vision4g, tmp_path):
    editor = Editor(vision4g, None, clock=Clock())
    editor.open(MOTIONS / "kick.json")
    log = tmp_path / "session.jsonl"
    recorder = SessionRecorder(log, editor)
    path = tmp_path / "arms.cpg.json"
    save_motion(sample_cpg(vision4g), path)
    editor.open(path)
    editor.play()
    run_for(editor, 0.5)
    hold(editor, "RarmFront", 0.6 * editor.motion.period_s)
    editor.pause()
    recorder.close()
    editor.close()
    result = Replayer(read_session(log), vision4g, log).run()
    assert result.touches == 1 and result.matches_recording, result.mismatches
