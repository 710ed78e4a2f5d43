"""The editor core without Qt: touches, the pedal protocol, the one edit path (undo, unsaved, log),
playback told the time, the robot session and the backend factory."""

import json

import numpy as np
import pytest

from app.core import BackendError, Editor
from app.core.backends import parse_backend_spec
from app.core.session_log import Replayer, SessionRecorder, read_session
from conftest import MOTIONS, CountingBackend
from interpret.store import MeaningStore, MeaningStoreError
from robot.backend import RobotState


class Clock:
    def __init__(self):
        self.now = 10.0

    def __call__(self):
        return self.now


@pytest.fixture
def editor(vision4g, tmp_path):
    import shutil

    ed = Editor(vision4g, tmp_path / "meanings.sqlite", clock=Clock())
    ed.open(shutil.copy(MOTIONS / "kick.json", tmp_path / "kick.json"))  # a copy: nothing is written in the repo
    yield ed
    ed.close()


def test_a_new_user_s_first_touch_gives_way_along_the_push(editor):
    """An empty user gets the push prior: a chest press bends the legs, never the arms or the head."""
    before = editor.posture()
    delta = editor.touch({"bodyFront": 0.5})
    robot = editor.robot
    legs = [robot.joint_index[n] for n in ("RanklePitch", "LanklePitch", "RkneePitch1", "LkneePitch1")]
    arms = [robot.joint_index[n] for n in ("RshoulderPitch", "LshoulderPitch", "neck")]
    assert np.isfinite(delta).all() and np.abs(delta[legs]).max() > 0.01
    assert np.allclose(delta[arms], 0)
    assert editor.posture() == pytest.approx(robot.clamp(before + delta))
    assert editor.teaching.counts.touches == 1


def test_pedal_slider_pedal_stores_one_example_that_the_same_touch_then_gives(editor, tmp_path):
    neck = editor.robot.joint_index["neck"]
    editor.cursor_s = 1.0
    start = editor.posture()
    editor.touch({"headFront": 0.6})
    assert editor.pedal_down()
    assert editor.teaching.active
    editor.set_joint("neck", start[neck] + 0.3)
    example = editor.pedal_up()
    assert example is not None and not editor.teaching.active
    assert example.delta[neck] == pytest.approx(0.3)
    with MeaningStore(tmp_path / "meanings.sqlite") as store:
        assert len(store.examples("default", "vision4g")) == 1  # committed as it was taught
    editor.set_posture(start)  # the same posture (context) as when it was taught
    before = editor.posture()
    delta = editor.touch({"headFront": 0.6})
    assert delta[neck] == pytest.approx(0.3)  # the same touch: the taught change
    assert np.count_nonzero(np.abs(delta) > 1e-9) == 1
    assert editor.posture()[neck] == pytest.approx(before[neck] + delta[neck])


def test_the_pedal_without_a_touch_teaches_nothing(editor):
    messages = []
    editor.message.connect(messages.append)
    assert editor.pedal_down() is False
    assert "Touch the robot first" in messages[-1]
    assert editor.pedal_up() is None


@pytest.mark.parametrize("edit", [
    lambda e: e.set_joint("neck", 0.4),
    lambda e: (setattr(e, "cursor_s", 0.123), e.add_keyframe()),
    lambda e: e.delete_keyframe(),
    lambda e: e.mirror(),
    lambda e: e.reset_posture(),
    lambda e: e.set_loop(True),
    lambda e: e.set_speed(1.7),
    lambda e: e.set_interpolation("linear"),
    lambda e: e.retime(0.0, 1.0, 1.5),
    lambda e: e.move_keyframe(1, 0.7),
    lambda e: e.touch({"bodyFront": 0.4}),
], ids=["joint", "add", "delete", "mirror", "reset", "loop", "speed", "interpolation", "retime", "move", "touch"])
def test_every_edit_is_one_undo_step_that_marks_the_document_unsaved(editor, edit):
    editor.interpreter.add(np.eye(editor.robot.n_sensors)[editor.robot.sensor_index["bodyFront"]],
                           editor.context(), np.full(editor.robot.n_joints, 0.05))
    editor.cursor_s = editor.motion.keyframes[1].time_s
    original = editor.motion.copy()
    dirty = []
    editor.dirty_changed.connect(dirty.append)
    edit(editor)
    assert len(editor.history.steps) == 1
    assert editor.dirty and dirty == [True]
    changed = editor.motion.copy()
    assert not (changed.equals(original) and changed.speed == original.speed)
    editor.undo()
    assert editor.motion.equals(original) and editor.motion.speed == original.speed
    assert not editor.dirty and dirty == [True, False]
    editor.redo()
    assert editor.motion.equals(changed) and editor.motion.speed == changed.speed
    assert editor.dirty


def test_an_edit_that_changes_nothing_is_no_step(editor):
    editor.set_speed(editor.motion.speed)
    editor.set_loop(editor.motion.loop)
    assert editor.history.steps == [] and not editor.dirty


def test_bad_numbers_are_refused_with_the_field_named(editor):
    with pytest.raises(ValueError, match="neck"):
        editor.set_joint("neck", float("nan"))
    with pytest.raises(ValueError, match="nose"):
        editor.set_joint("nose", 0.1)
    with pytest.raises(ValueError, match="bodyFront"):
        editor.touch({"bodyFront": float("inf")})
    with pytest.raises(ValueError, match="cursor_s"):
        editor.cursor_s = float("nan")
    messages = []
    editor.message.connect(messages.append)
    editor.set_speed(-1)  # refused by the motion: told, nothing changed
    assert "speed" in messages[-1] and editor.history.steps == []


def test_save_and_reopen(editor, tmp_path):
    editor.set_loop(True)
    editor.set_speed(0.5)
    path = editor.save(tmp_path / "kick2.json")
    assert not editor.dirty
    other = Editor(editor.robot)
    other.open(path)
    assert other.motion.loop and other.motion.speed == 0.5
    assert other.motion.equals(editor.motion)


def test_a_session_with_loop_and_speed_changes_replays_to_the_same_motion(editor, tmp_path):
    recorder = SessionRecorder(tmp_path / "s.jsonl", editor)
    editor.touch({"bodyFront": 0.5})
    editor.pedal_down()
    editor.set_joint("LshoulderPitch", -0.5)
    editor.pedal_up()
    editor.set_loop(True)
    editor.set_speed(1.5)
    editor.cursor_s = 2.0
    editor.touch({"bodyFront": 0.5})
    editor.undo()
    editor.set_speed(0.7)
    editor.teaching.last = None
    editor.touch({"bodyFront": 0.3})
    editor.remember()  # taught without the pedal: replayed too
    recorder.close()
    events = read_session(tmp_path / "s.jsonl")
    result = Replayer(events, editor.robot, tmp_path / "s.jsonl").run()
    assert result.matches_recording, result.mismatches
    assert len(result.examples) == 2


def test_tick_completes_a_touch_after_its_idle_gap_and_animates_it(editor):
    editor.animate_touches = True
    sensor = editor.robot.sensor_index["bodyFront"]
    editor.interpreter.add(np.eye(editor.robot.n_sensors)[sensor], editor.context(),
                           np.full(editor.robot.n_joints, 0.1))
    editor.press([sensor], 0.0)
    editor.release(0.75, [sensor])
    editor.tick(1.0)
    assert editor.history.steps == []  # still inside the idle gap
    editor.clock.now = 1.6
    editor.tick(1.6)
    assert editor.history.labels() == ["Touch bodyFront"]
    assert editor.animating  # the view shows the change in motion...
    editor.tick(1.6 + 0.1)
    editor.tick(1.6 + 1.0)
    assert not editor.animating  # ...and then the edited posture
    assert editor.state.preview is None


def test_play_is_told_the_time(editor):
    editor.set_speed(2.0)
    editor.cursor_s = 0.0
    editor.play(now_s=100.0)
    editor.tick(100.5)
    assert editor.cursor_s == pytest.approx(1.0)
    editor.tick(1000.0)  # past the end of a motion that does not loop: stopped there
    assert not editor.playing and editor.cursor_s == pytest.approx(editor.motion.duration_s)


class TiltedCountingBackend(CountingBackend):
    """No robot, counting the postures it is sent, with a tilted IMU."""

    capabilities = frozenset({"power", "imu"})

    def latest_state(self):
        state = super().latest_state()
        return RobotState(state.time_s, state.posture, state.powered, state.touch, np.array([0.2, -0.1]))


def test_a_touch_sends_the_robot_its_posture_once(editor):
    editor.animate_touches = True
    backend = TiltedCountingBackend(editor.robot)
    editor.robot_session.connect_backend(backend)
    editor.tick(editor.clock())
    sensor = editor.robot.sensor_index["bodyFront"]
    editor.interpreter.add(np.eye(editor.robot.n_sensors)[sensor], editor.context(),
                           np.full(editor.robot.n_joints, 0.1))
    backend.sent.clear()
    editor.touch({"bodyFront": 1.0})
    for k in range(30):
        editor.tick(editor.clock() + 0.02 * k)
    assert not editor.animating
    assert len(backend.sent) == 1
    assert backend.sent[0] == pytest.approx(editor.posture())


def test_the_context_has_the_measured_orientation_of_a_connected_robot(editor):
    assert editor.context()[-2:] == pytest.approx([0, 0])
    editor.robot_session.connect_backend(TiltedCountingBackend(editor.robot))
    editor.tick(editor.clock())
    assert editor.context()[-2:] == pytest.approx([0.2, -0.1])
    assert editor.context()[:-2] == pytest.approx(editor.posture())
    editor.touch({"bodyFront": 0.5})
    assert editor.teaching.last.context[-2:] == pytest.approx([0.2, -0.1])


@pytest.mark.parametrize("orientation", [[np.nan, 0.0], [1e150, 0.0], [0.2, -7.0], [-0.5, 0.0], [0.2, np.inf]])
def test_an_orientation_that_is_none_counts_as_unknown(editor, orientation):
    class Broken(TiltedCountingBackend):
        def latest_state(self):
            state = super().latest_state()
            return RobotState(state.time_s, state.posture, state.powered, state.touch, np.array(orientation))

    editor.robot_session.connect_backend(Broken(editor.robot))
    editor.tick(editor.clock())
    assert editor.context()[-2:] == pytest.approx([0, 0])


@pytest.mark.parametrize("text, kind, detail", [
    ("model", "model", {}),
    ("sim", "sim", {"env": "flat", "stand": False}),
    ("sim:flat+rough:3", "sim", {"env": "flat+rough:3"}),
    ("sim:slope:20,stand", "sim", {"env": "slope:20", "stand": True}),
    ("serial:/dev/ttyUSB0", "serial", {"device": "/dev/ttyUSB0", "baud": 115200}),
    ("dynamixel:/dev/ttyUSB0@1000000", "dynamixel", {"device": "/dev/ttyUSB0", "baud": 1_000_000}),
])
def test_backend_specs(text, kind, detail):
    spec = parse_backend_spec(text)
    assert spec.kind == kind
    for key, value in detail.items():
        assert getattr(spec, key) == value


@pytest.mark.parametrize("text", ["", "robot", "serial:", "serial:/dev/x@fast", "serial:/dev/x@12",
                                  "sim:flat,rough,stand"])
def test_bad_backend_specs_say_what_was_expected(text):
    with pytest.raises(BackendError, match="expected"):
        parse_backend_spec(text)


def test_connect_opens_backends_through_the_factory(editor):
    assert editor.connect("model") == "model only"
    assert editor.robot_session.can("power") and not editor.robot_session.can("physics")
    with pytest.raises(BackendError, match=r"environment|expected"):
        editor.connect("sim:moon")
    editor.disconnect()
    assert not editor.robot_session.connected


def test_a_meaning_the_disk_cannot_take_is_kept_told_and_retried(vision4g, tmp_path):
    editor = Editor(vision4g, tmp_path / "m.sqlite", clock=Clock())
    store = editor.teaching.store
    messages = []
    editor.message.connect(messages.append)
    editor.touch({"bodyFront": 0.5})  # a user and the robot are in the database now
    full = MeaningStoreError(store.path, "saving a meaning", "the disk is full (database or disk is full)")
    insert = store._insert  # the store's disk-full handling is tested in test_store_faults.py

    def no_space(user, example):
        raise full

    store._insert = no_space
    editor.pedal_down()
    editor.set_joint("neck", 0.3)
    example = editor.pedal_up()
    assert example is not None and not editor.teaching.active  # the mode is left, and says so
    assert any("not saved" in m.lower() and "disk is full" in m for m in messages)
    assert any("NOT saved yet" in m for m in messages)
    assert editor.interpreter.n_examples == 1  # used at once
    assert len(editor.teaching.pending) == 1
    store._insert = insert  # space again
    editor.touch({"headFront": 0.5})
    editor.pedal_down()
    editor.set_joint("neckYaw", 0.2)
    editor.pedal_up()
    assert editor.teaching.pending == []
    assert store.count("default", "vision4g") == 2


def test_the_session_log_turns_itself_off_with_one_warning(editor, tmp_path):
    warnings = []
    recorder = SessionRecorder(tmp_path / "s.jsonl", editor, on_failure=warnings.append)

    class Full:
        closed = False

        def write(self, text):
            raise OSError(28, "No space left on device")

        def flush(self):
            pass

        def close(self):
            self.closed = True

    recorder._file = Full()
    for _ in range(5):
        editor.touch({"bodyFront": 0.2})
    assert len(warnings) == 1 and "No space left" in warnings[0]
    assert not recorder.active
    recorder.close()


def test_a_damaged_session_names_the_line(vision4g, tmp_path):
    from robot.errors import InputError

    editor = Editor(vision4g)
    recorder = SessionRecorder(tmp_path / "s.jsonl", editor)
    editor.touch({"bodyFront": 0.5})
    recorder.close()
    lines = (tmp_path / "s.jsonl").read_text().splitlines()
    touch = json.loads(lines[1])
    damaged = [
        "[1, 2]",
        json.dumps({**touch, "delta": [0.1]}),
        json.dumps({k: v for k, v in touch.items() if k != "cursor_s"}),
        json.dumps({**touch, "intensities": {"bodyFront": "hard"}}),
        json.dumps({**touch, "cursor_s": float("nan")}) .replace("NaN", "1e999"),
        "[" * 100_000 + "]" * 100_000,
    ]
    for bad in damaged:
        path = tmp_path / "bad.jsonl"
        path.write_text("\n".join([lines[0], bad, lines[-1]]) + "\n")
        with pytest.raises(InputError, match="line 2"):
            Replayer(read_session(path), vision4g, path).run()
    header = json.loads(lines[0])
    path.write_text(json.dumps({**header, "version": "1"}) + "\n")
    with pytest.raises(InputError, match="version"):
        read_session(path)


def record_a_run(editor) -> None:
    """Play the motion on a robot for about a second (told the time) and pause: the run is on show."""
    editor.robot_session.connect_backend(TiltedCountingBackend(editor.robot))
    editor.cursor_s = 0.0
    editor.play(now_s=50.0)
    for k in range(1, 20):
        editor.tick(50.0 + 0.05 * k)
    editor.pause()
    assert editor.state.show_recording


def test_a_recorded_run_is_saved_beside_its_motion_or_is_unsaved_work(editor, tmp_path):
    from robot.recording import recording_path

    editor.new()  # no file of its own yet
    editor.cursor_s = 2.0
    editor.add_keyframe()
    editor.history.set_clean()
    record_a_run(editor)
    assert editor.dirty  # a run is work: quitting now asks
    path = editor.save(tmp_path / "kick.json")
    assert recording_path(path).exists() and not editor.dirty
    recording_path(path).unlink()
    record_a_run(editor)  # the motion has a file: the run is written beside it at once (off the editor's thread)
    assert editor.robot_session.files.wait()
    assert recording_path(path).exists() and not editor.dirty


def test_an_edit_takes_an_outdated_recorded_run_off_show(editor):
    messages = []
    editor.message.connect(messages.append)
    record_a_run(editor)
    assert editor.state.recording is not None
    editor.cursor_s = 0.4
    editor.set_joint("neck", 0.3)
    assert not editor.state.show_recording  # the run was of the motion before the edit
    assert editor.state.recording is not None  # still there to show again
    assert any("recorded run" in m for m in messages)
    editor.state.set_recording(editor.state.recording, show=True)
    editor.undo()
    assert not editor.state.show_recording


def test_an_unsure_interpreter_asks_to_be_shown(editor):
    messages = []
    editor.message.connect(messages.append)
    editor.touch({"bodyFront": 0.5})
    editor.pedal_down()
    editor.set_joint("neck", 0.3)
    editor.pedal_up()
    editor.touch({"bodyFront": 0.5})  # taught: sure enough
    assert editor.last_confidence >= 0.05 and not any("Not sure" in m for m in messages)
    editor.touch({"LfootUp": 0.5})  # nothing taught covers this
    assert editor.last_confidence < 0.05 and "Not sure" in messages[-1]
    editor.ask_when_unsure = True
    editor.touch({"LfootUp": 0.5})
    assert editor.teaching.active  # provision entered by itself: show the meaning
    editor.set_joint("LanklePitch", 0.2)
    assert editor.pedal_up() is not None


def test_a_non_finite_answer_moves_nothing(editor):
    messages = []
    editor.message.connect(messages.append)
    editor.set_method("kernel")
    editor.touch({"bodyFront": 1e-310})  # a legal, if absurd, intensity
    editor.pedal_down()
    editor.set_joint("neck", 0.3)
    editor.pedal_up()
    before, steps = editor.posture(), editor.history.labels()
    assert np.all(editor.touch({"bodyFront": 1.0}) == 0)  # the kernel's ratio 1e310 overflows: inf * 0 = NaN
    assert editor.posture() == pytest.approx(before) and editor.history.labels() == steps
    assert "no finite change" in messages[-1] and "kernel" in messages[-1]


def test_switching_the_method_keeps_the_meanings(editor):
    editor.touch({"bodyFront": 0.5})
    editor.pedal_down()
    editor.set_joint("neck", 0.3)
    editor.pedal_up()
    for method in ("kernel", "ridge", "nadaraya-watson", "default"):
        editor.set_method(method)
        assert editor.teaching.method == method and editor.interpreter.n_examples == 1
    with pytest.raises(ValueError, match="expected one of"):
        editor.set_method("magic")


def test_backend_problems_are_told_once_and_a_fatal_one_stops_the_robot(editor):
    from robot.backend import BackendError

    backend = TiltedCountingBackend(editor.robot)
    editor.robot_session.connect_backend(backend)
    messages, stops = [], []
    editor.message.connect(messages.append)
    editor.robot_session.stopped.connect(stops.append)
    backend.problems, backend.last_problem = 1, BackendError("ReplyTimeout: no answer", backend.name)
    editor.tick(editor.clock())
    editor.tick(editor.clock())
    assert [m for m in messages if "ReplyTimeout" in m] == ["model only: ReplyTimeout: no answer"]
    assert not stops
    backend.problems, backend.last_problem = 2, BackendError("RuntimeError: physics", backend.name, fatal=True)
    editor.tick(editor.clock())
    assert stops and "RuntimeError: physics" in stops[0] and editor.robot_session.safety.stopped


def test_a_session_ending_in_the_undo_of_a_touch_replays_to_the_same_motion(editor, tmp_path):
    recorder = SessionRecorder(tmp_path / "s.jsonl", editor)
    editor.touch({"bodyFront": 0.5})
    editor.pedal_down()
    editor.set_joint("neck", 0.3)
    editor.pedal_up()  # taught in the session: the replay's interpreter knows it too
    editor.set_loop(True)  # logged: the motion after it
    editor.cursor_s = editor.motion.keyframes[2].time_s
    assert np.any(editor.touch({"bodyFront": 0.5}) != 0)  # re-done by the replay itself
    editor.undo()  # back to the motion logged last: logged again, or the replay keeps the touch
    recorder.close()
    result = Replayer(read_session(tmp_path / "s.jsonl"), editor.robot, tmp_path / "s.jsonl").run()
    assert result.matches_recording, result.mismatches
