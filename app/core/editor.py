"""The editor core: one object that says what a touch, a teaching, an edit and a play do.  Qt-free.

The window, ``main.py replay``, scripts and tests all drive an ``Editor``; its public methods are
the editor's scripting API (README, "Scripting the editor").  Every change to the document goes
through ``edit``: one undo step, the unsaved mark and the session log, loop and speed included.

It is told the time (``tick(now_s)``, like dm_control's ``Runtime.tick``): the window's one
QTimer calls it with a monotonic clock; it completes touches after their idle gap, animates a
touch's change on screen, advances the player and polls the connected robot.

Events:
    edited(label, cause)     the document changed through the edit path (cause: "edit", "touch",
                             "teach", "undo", "redo", "open", "new")
    touch_applied(pattern, delta, context)   a touch was interpreted and applied at the cursor
    playing_changed(bool)
    dirty_changed(bool)      the document has (True) or no longer has unsaved changes
    path_changed()           the document's file changed
    message(str)             something to tell the user
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import NamedTuple

import numpy as np

from app.core.backends import BackendSpec
from app.core.call_queue import CallQueue
from app.core.document import Snapshot, TouchEdit
from app.core.document_kinds import kind_of, open_document
from app.core.documents import new_cpg_motion, with_robot_name
from app.core.history import History, Step
from app.core.keyframe_document import new_motion
from app.core.player import Playback
from app.core.robot_session import RobotSession, file_problem
from app.core.state import EditorState
from app.core.teaching import DEFAULT_METHOD, DEFAULT_USER, PEDAL_TAP_S, LastTouch, Teaching
from interpret.methods import NOT_SURE_BELOW
from interpret.store import Example, MeaningStore
from interpret.taught_example import meanings
from robot.collision import SelfCollision
from robot.events import Event
from robot.formats.file_fields import index_argument, number_argument, shown
from robot.formats.motion_io import load_motion, save_motion
from robot.imu import known_orientation
from robot.model import RobotModel, load_robot
from robot.motion import KeyframeMotion
from robot.touch import TouchPattern

TRANSITION_S = 0.25  # the on-screen animation of a touch's change


class SaveCopy(NamedTuple):
    """What a save writes, taken on the editor's thread to be written on another: the target, a
    copy of the motion nobody edits, the state's revision and the document's number then."""

    target: Path
    motion: object
    revision: tuple[int, int]
    document: int


def open_store(path: Path | None) -> tuple[MeaningStore, str | None]:
    """The meaning store at ``path``; a store in memory for this session when there is no path, or
    (in memory, the reason) when the file cannot be used (damaged, locked, read-only, a folder)."""
    if path is None:
        return MeaningStore.in_memory("this session"), None
    store, problem = MeaningStore.open_or_memory(path)
    return store, None if problem is None else str(problem)


class Editor:
    """One document (a motion for one robot), its history, the user's teaching, the player and
    the robot session.

    Parameters
    ----------
    robot : a bundled robot name, a path to a robot folder or model file, or a RobotModel
    store_path : the meaning database (SQLite); None keeps meanings for this session only
    user : whose meanings interpret the touches
    method : how touches are interpreted (``interpret.methods.METHODS``; "default" is ours)
    clock : the monotonic clock for ``play`` and for touches pressed without a time
    load_user : load the user's meanings now (the window loads them on a worker thread instead)
    """

    def __init__(self, robot: str | Path | RobotModel, store_path: str | Path | None = None,
                 user: str = DEFAULT_USER, *, method: str = DEFAULT_METHOD,
                 clock: Callable[[], float] = time.monotonic, calibration_path: Path | None = None,
                 store: MeaningStore | None = None, load_user: bool = True):
        self.robot = robot if isinstance(robot, RobotModel) else load_robot(robot)
        self.clock = clock
        collisions = SelfCollision(self.robot)
        self.state = EditorState(self.robot, documents=lambda m: open_document(self.robot, m, collisions))
        self.history = History()
        self.player = Playback()
        self.animate_touches = False  # the window animates a touch's change; scripts see it at once
        self.clipboard: np.ndarray | None = None
        self.edited = Event()
        self.touch_applied = Event()
        self.playing_changed = Event()
        self.dirty_changed = Event()
        self.path_changed = Event()
        self.message = Event()
        self.document_touched = Event()  # (TouchEdit) a touch the document read itself was applied
        self.stopped = Event()  # Stop: back to the start (a reacting player on the robot stops too)
        self.calls = CallQueue()  # calls from other threads (the TCP server), run by tick
        self._owns_store = store is None  # closed with the editor (a store given is the caller's)
        if store is None:
            store, self.store_problem = open_store(Path(store_path) if store_path is not None else None)
        else:
            self.store_problem = None
        self.teaching = Teaching(self.state, store, user, method, load=False)
        self.teaching.message.connect(self.message.emit)
        if load_user:
            self.teaching.select_user(user)
        self.ask_when_unsure = False  # enter provision by itself when the interpreter is not sure
        self.last_confidence: float | None = None
        self.robot_session = RobotSession(self.state, collisions, in_provision=lambda: self.teaching.active,
                                          on_touch=self.apply_touch, calibration_path=calibration_path,
                                          clock=clock)
        self.robot_session.message.connect(self.message.emit)
        self.playing_changed.connect(self.robot_session.on_playing_changed)
        self.state.touch_event.connect(self._on_touch_event)
        self._transition: tuple[float, np.ndarray, np.ndarray] | None = None
        self._shown: np.ndarray | None = None
        self._snapshot_cache: tuple[tuple[int, int], Snapshot] | None = None
        self._was_dirty = False
        self._documents = 0  # documents opened or made new, so a late save of one marks no other
        self.run_unsaved = False  # a recorded run of a motion that has no file yet
        self.history.changed.connect(self._on_history_changed)
        self.edited.connect(self._show_edited)
        self.robot_session.run_recorded.connect(self._on_run_recorded)
        self.robot_session.stopped.connect(self._on_robot_stopped)

    # -- the document ------------------------------------------------------------------------

    @property
    def motion(self) -> KeyframeMotion:
        return self.state.motion

    @property
    def document(self):
        """The open document (``app.core.document.Document``)."""
        return self.state.document

    @property
    def path(self) -> Path | None:
        return self.state.path

    @property
    def dirty(self) -> bool:
        """Unsaved work: edits since the last save, or a recorded run not yet written."""
        return not self.history.clean or self.run_unsaved

    @property
    def cursor_s(self) -> float:
        return self.state.cursor_s

    @cursor_s.setter
    def cursor_s(self, t: float) -> None:
        self.state.set_cursor(number_argument(t, "cursor_s", "a finite time in seconds"))

    def posture(self) -> np.ndarray:
        """The posture at the cursor (radians, the robot's joint order), as shown."""
        return self.state.displayed_posture()

    def new(self) -> None:
        self._set_document(new_motion(self.robot), None, "new")

    def new_cpg(self) -> None:
        """A new CPG motion: the resting network of this robot (File → New CPG motion)."""
        self._set_document(new_cpg_motion(self.robot), None, "new")

    def open(self, path: str | Path) -> None:
        """Open a motion (.json, a CPG's .cpg.json, or .motion / .csv imported as a new document);
        InputError when the file is not a motion for this robot.  Its recorded run, if saved beside
        it, comes along."""
        path = Path(path)
        self.open_loaded(path, load_motion(path, self.robot.joint_names, self.robot))
        self.robot_session.files.wait()  # the scripting API's open is done when its run is read

    def open_loaded(self, path: Path, motion) -> None:
        """``open`` of a motion already read from ``path`` (the server reads files off its threads);
        its recorded run is read off this thread and shown when read (``tick``)."""
        motion = with_robot_name(motion, self.robot)
        self._set_document(motion, path if path.suffix.lower() == ".json" else None, "open")
        if self.state.path is not None:
            self.robot_session.load_recording(self.state.path)

    def restore_document(self, motion: KeyframeMotion, path: Path | None = None) -> None:
        """Recovered work (autosave): the motion, marked unsaved whatever is undone."""
        self._set_document(motion, path, "open")
        self.history.set_never_clean()

    def save(self, path: str | Path | None = None) -> Path:
        """Write the motion (atomically) to ``path`` or its own file; OSError when it cannot."""
        target = self.save_target(path)
        save_motion(self.state.motion, target)
        self.saved(target)
        self.robot_session.files.wait()  # and its recorded run is written
        return target

    def save_target(self, path: str | Path | None = None) -> Path:
        """Where ``save(path)`` writes; ValueError when the motion has no file yet and no path is given."""
        target = Path(path) if path is not None else self.state.path
        if target is None:
            raise ValueError("the motion has no file yet: save(path) names one")
        return target

    def save_copy(self, path: str | Path | None = None) -> SaveCopy:
        """What ``save(path)`` writes, to be written off this thread (then ``saved(copy.target,
        copy.revision, copy.document)``): the undo snapshot, which shares the keyframes (replaced
        on change, never changed in place), so it is taken in microseconds whatever the length."""
        return SaveCopy(self.save_target(path), self._snapshot().motion, self.state.revision, self._documents)

    def saved(self, target: Path, revision: tuple[int, int] | None = None, document: int | None = None) -> None:
        """The motion was written to ``target`` (by ``save``, or elsewhere from a copy taken at the
        state's ``revision``: edited since, it stays unsaved; of another ``document`` than the one
        open now, nothing here changes)."""
        if document is not None and document != self._documents:
            return
        if target.suffix.lower() == ".json":
            self.state.path = target
            self.robot_session.save_recording(target, self._run_not_written)  # off this thread
            self.run_unsaved = False
            if revision is None or revision == self.state.revision:
                self.history.set_clean()
            self.path_changed.emit()

    def _set_document(self, motion: KeyframeMotion, path: Path | None, cause: str) -> None:
        """Another document: provision is left (its meaning kept), the last touch is of the old one."""
        self.pedal_up()
        self.finish_transition()
        if self.player.playing:
            self.pause()
        self.state.document.rewind()
        self.teaching.forget_touch()
        self.state.discard_touch()  # a press begun on the old document is not a touch of the new one
        self._documents += 1
        self.state.set_recording(None)  # first: the new document's posture is committed to the robot
        self.state.replace_motion(motion, path)
        self.run_unsaved = False
        self.history.clear()
        self.edited.emit("Open" if cause == "open" else "New", cause)
        self.path_changed.emit()

    def _on_robot_stopped(self, reason: str) -> None:
        """An emergency stop or the watchdog stopped the robot: playback pauses with it (Resume
        does not set the motion going again by itself)."""
        self.pause()

    def _on_run_recorded(self) -> None:
        """A new recorded run is work: written beside the motion at once, or unsaved until it is."""
        if self.state.path is not None:
            self.robot_session.save_recording(self.state.path, self._run_written)  # off this thread
        else:
            self.run_unsaved = True
        self._on_history_changed()

    def _run_written(self, path: Path, error: Exception | None) -> None:
        """The recorded run was written to ``path`` (told), or not (it stays unsaved work, told)."""
        if error is None:
            self.message.emit(f"Recorded run saved as {path.name}")
        self._run_not_written(path, error)

    def _run_not_written(self, path: Path, error: Exception | None) -> None:
        """A failed write of the recorded run (``error``; None: it was written) leaves unsaved work."""
        if error is None:
            return
        self.run_unsaved = True
        self.message.emit(f"The recorded run was not saved: {file_problem(path, error)}")
        self._on_history_changed()

    def _on_history_changed(self) -> None:
        if self.dirty != self._was_dirty:
            self._was_dirty = self.dirty
            self.dirty_changed.emit(self.dirty)

    # -- the one edit path -------------------------------------------------------------------

    def edit(self, label: str, change: Callable[[], object], cause: str = "edit") -> object:
        """Run ``change`` on the state as one undo step (none if nothing changed); a ValueError
        it raises is told to the user and undoes nothing.  Returns what ``change`` returned."""
        self.finish_transition()
        before = self._snapshot()
        revision = self.state.revision
        try:
            with self.state.caused_by(cause):
                result = change()
        except ValueError as exc:
            self.state.restore(before)
            self.message.emit(str(exc))
            return None
        if self.state.revision == revision:
            return result  # nothing was changed: no step
        after = self._snapshot()
        if not self.state.same(before, after):
            self.history.push(Step(label, before, after))
            self._recorded_run_outdated()
            self.edited.emit(label, cause)
        return result

    def _recorded_run_outdated(self) -> None:
        """The document changed: a recorded run on show is of the motion before, so the view goes
        back to the motion (the run stays, Robot → Show the recorded run shows it again)."""
        if self.state.show_recording:
            self.state.set_recording(self.state.recording, show=False)
            self.state.commit()  # the robot takes the edited posture (not followed while the run was on show)
            self.message.emit("The recorded run is of the motion before this change: showing the motion")

    def _snapshot(self) -> Snapshot:
        """The motion as it is now; the copy made after the last edit is reused while nothing changed
        since (so an edit of a long motion copies it once, not twice)."""
        motion = self.state.motion
        key = (id(motion), self.state.revision)
        if self._snapshot_cache is None or self._snapshot_cache[0] != key:
            self._snapshot_cache = (key, self.state.snapshot())
        return self._snapshot_cache[1]

    def undo(self) -> bool:
        return self._move_in_history("undo")

    def redo(self) -> bool:
        return self._move_in_history("redo")

    def _move_in_history(self, cause: str) -> bool:
        """Undo or redo one step: the motion as it was before (undo) or after (redo) that step."""
        self.finish_transition()
        step = self.history.undo() if cause == "undo" else self.history.redo()
        if step is None:
            return False
        with self.state.caused_by(cause):
            self.state.restore(step.before if cause == "undo" else step.after)
        self._recorded_run_outdated()
        self.edited.emit(f"{cause.capitalize()} {step.label}", cause)
        return True

    def replay_motion(self, motion: KeyframeMotion) -> None:
        """A logged edit's result, done again (session replay): one undo step; a document of the
        other kind (a CPG opened over keyframes, or back) is opened, as it was."""
        kind = kind_of(motion).kind
        if kind != self.state.document.kind:
            self._set_document(motion, None, "open")
            return
        self.edit("Replayed edit", lambda: self.state.restore(Snapshot(kind, motion)))

    # -- edits -------------------------------------------------------------------------------

    def set_joint(self, joint: str | int, angle_rad: float) -> None:
        """A slider edit: one joint at the cursor (clamped to its limits)."""
        index = self.robot.joint_number(joint)
        angle_rad = number_argument(angle_rad, self.robot.joint_names[index], "a finite angle in radians")
        self.edit(f"Set {self.robot.joint_names[index]}", lambda: self.state.set_joint_at_cursor(index, angle_rad))

    def preview_joint(self, joint: str | int, angle_rad: float) -> None:
        """A slider being dragged: shown (and followed by the robot), not yet an edit."""
        index = self.robot.joint_number(joint)
        angle_rad = number_argument(angle_rad, self.robot.joint_names[index], "a finite angle in radians")
        self.finish_transition()
        self.state.preview_joint(index, angle_rad)

    def set_posture(self, posture: np.ndarray, label: str = "Set posture") -> None:
        posture = self._posture_argument(posture, "posture")
        self.edit(label, lambda: self.state.set_posture_at_cursor(posture))

    def _posture_argument(self, posture, where: str) -> np.ndarray:
        """``posture`` as the robot's joint angles, or a ValueError naming ``where`` (and the joint)."""
        expected = f"{self.robot.n_joints} finite angles in radians"
        try:
            values = list(posture)
        except TypeError:
            raise ValueError(f"{where}: expected {expected}, found {shown(posture)}") from None
        if len(values) != self.robot.n_joints:
            raise ValueError(f"{where}: expected {expected}, found {len(values)}")
        return np.array([number_argument(value, f"{where}[{self.robot.joint_names[k]}]", "a finite angle in radians")
                         for k, value in enumerate(values)])

    def _now(self, now_s, where: str = "now_s") -> float:
        """The clock's time, or ``now_s`` when given: a ValueError naming ``where`` for a time that is
        not a finite number (a NaN clock would leave the cursor and the touch timing at NaN)."""
        return self.clock() if now_s is None else number_argument(now_s, where, "a finite clock time in seconds")

    def add_keyframe(self) -> None:
        self.edit("Add keyframe", self.state.add_keyframe_at_cursor)

    def delete_keyframe(self) -> None:
        index = self.state.keyframe_at_cursor()
        if index is None:
            self.message.emit("No keyframe at the cursor to delete")
            return
        self.edit("Delete keyframe", lambda: self.state.delete_keyframe(index))

    def duplicate_keyframe(self) -> None:
        index = self.state.keyframe_at_cursor()
        if index is None:
            self.message.emit("No keyframe at the cursor to duplicate")
            return
        times = self.state.motion.times
        later = times[times > self.state.cursor_s + 1e-6]
        gap = (later[0] - self.state.cursor_s) / 2 if len(later) else 0.5
        target = round(self.state.cursor_s + gap, 3)
        new = self.edit("Duplicate keyframe", lambda: self.state.duplicate_keyframe(index, target))
        if new is not None:
            self.state.set_cursor(target)

    def move_keyframe(self, index: int, time_s: float) -> None:
        """Retime keyframe ``index`` to ``time_s``: ValueError naming the argument for an index that is
        not a keyframe's or a time that is not a finite number; a time the motion file reader would
        refuse (beyond a day) is refused by the motion: told, and nothing changes."""
        if self.state.document.has_keyframes:  # a CPG's refusal is told by the edit
            index = index_argument(index, "index", len(self.state.motion.keyframes), "a keyframe index")
        time_s = number_argument(time_s, "time_s", "a finite time in seconds")
        if self.edit("Retime keyframe", lambda: self.state.move_keyframe(index, time_s)) is None:
            self.state.document_changed.emit()  # nothing moved: views put the marker back

    def copy_posture(self) -> None:
        self.clipboard = self.state.displayed_posture()
        self.message.emit("Posture copied")

    def paste_posture(self, joints: list[int] | None = None) -> None:
        if self.clipboard is None:
            self.message.emit("Nothing copied yet")
            return
        clipboard = self.clipboard
        if joints is not None:
            joints = [self.robot.joint_number(joint) for joint in joints]
        label = "Paste posture" if joints is None else f"Paste {len(joints)} joints"
        self.edit(label, lambda: self.state.paste_at_cursor(clipboard, joints))

    def mirror(self) -> None:
        self.edit("Mirror left/right", self.state.mirror_at_cursor)

    def reset_posture(self) -> None:
        self.edit("Reset to default posture", self.state.reset_at_cursor)

    def retime(self, start_s: float, end_s: float, new_end_s: float) -> None:
        """Stretch or compress [start_s, end_s] to end at new_end_s (later keyframes shift).
        ValueError naming the argument for a time that is not a finite number; a result the motion
        file reader would refuse (a keyframe beyond a day) is refused by the motion: told, nothing changes."""
        start_s = number_argument(start_s, "start_s", "a finite time in seconds")
        end_s = number_argument(end_s, "end_s", "a finite time in seconds")
        new_end_s = number_argument(new_end_s, "new_end_s", "a finite time in seconds")
        self.edit("Stretch time range", lambda: self.state.retime(start_s, end_s, new_end_s))

    def set_interpolation(self, kind: str) -> None:
        self.edit(f"Interpolation: {kind}", lambda: self.state.set_interpolation_at_cursor(kind))

    def set_loop(self, loop: bool) -> None:
        self.edit("Loop on" if loop else "Loop off", lambda: self.state.set_loop(bool(loop)))

    def set_speed(self, speed: float) -> None:
        """The speed factor: ValueError naming ``speed`` for one that is not a finite number; a
        finite one the motion file reader would refuse is told and changes nothing."""
        speed = number_argument(speed, "speed", "a finite speed factor")
        self.edit(f"Speed {speed:.2f}×", lambda: self.state.set_speed(speed))

    def set_oscillator(self, joint: str | int, **changes) -> None:
        """Set oscillator parameters of one joint of a CPG (offset rad, amplitude mu, phase rad,
        multiple): one undo step; a value out of range is told and changes nothing.  ValueError for
        an unknown parameter, or a document with no oscillators."""
        oscillators = self.state.document.oscillators()
        index = self.robot.joint_number(joint)
        oscillators.check_fields(changes)
        changes = {key: value if key == "multiple" else number_argument(value, key, "a finite number")
                   for key, value in changes.items()}
        name = self.robot.joint_names[index]
        self.edit(f"Set {name} {', '.join(changes)}",
                  lambda: self.state.put_motion(oscillators.with_oscillator(index, **changes)))

    def set_base_frequency(self, rad_s: float) -> None:
        """A CPG's base frequency omega_0 (rad/s): one undo step."""
        oscillators = self.state.document.oscillators()
        rad_s = number_argument(rad_s, "base_frequency", "a finite frequency in rad/s")
        self.edit(f"Base frequency {rad_s:.3f} rad/s",
                  lambda: self.state.put_motion(oscillators.with_base_frequency(rad_s)))

    # -- touch -------------------------------------------------------------------------------

    def context(self) -> np.ndarray:
        """The interpreter's context, built here only: the posture shown at the cursor (the
        recorded run's when it is on show), and the measured orientation (inclination, heading)
        of a connected robot with an IMU (of the recorded run when it is on show), else zero."""
        state = self.state
        posture = state.displayed_posture()
        orientation = np.zeros(2)
        if state.show_recording and state.recording is not None and len(state.recording):
            posture = state.recording.sample(state.cursor_s)[0].copy()
            orientation = state.recording.orientation_at(state.cursor_s)
        elif state.live is not None and self.robot_session.can("imu"):
            orientation = state.live.orientation
        return self.teaching.interpreter.context(posture, known_orientation(orientation))

    def touch(self, intensities: Mapping[str, float]) -> np.ndarray:
        """A completed touch, {sensor name: intensity in [0, 1]}: interpreted and applied at the
        cursor as one undo step; returns the change it made (radians, joint order)."""
        vector = np.zeros(self.robot.n_sensors)
        for name, value in intensities.items():
            if name not in self.robot.sensor_index:
                raise ValueError(f"sensor {name!r}: not a sensor of {self.robot.name} "
                                 f"(e.g. {', '.join(s.name for s in self.robot.sensors[:4])}, …)")
            value = number_argument(value, f"sensor {name!r}", "an intensity from 0 to 1", 0.0, 1.0)
            vector[self.robot.sensor_index[name]] = value
        if not np.any(vector > 0):
            raise ValueError("a touch presses at least one sensor harder than 0")
        refusal = self.state.document.refuse_pattern()
        if refusal is not None:
            raise ValueError(refusal)
        now = self.clock()
        delta = self.apply_touch(TouchPattern(vector, now, now))
        return np.zeros(self.robot.n_joints) if delta is None else delta

    def press(self, sensors, now_s: float | None = None) -> None:
        """A face or skin sensor pressed (the touch in progress; it completes after its idle gap).
        An alternative meaning on show is kept first (taught as a pick), as leaving provision would."""
        sensors = self._sensor_numbers(sensors)
        now_s = self._now(now_s)
        if self.teaching.showing_alternative:
            self.pedal_up()
        self.state.press(sensors, now_s)

    def release(self, now_s: float | None = None, sensors=None) -> None:
        self.state.release(self._now(now_s), None if sensors is None else self._sensor_numbers(sensors))

    def _sensor_numbers(self, sensors) -> list[int]:
        """``sensors`` as sensor indices, or a ValueError naming the first that is not one."""
        return [index_argument(s, "sensors", self.robot.n_sensors, "a sensor index") for s in sensors]

    def complete_touch(self, now_s: float | None = None) -> np.ndarray | None:
        """Apply the touch in progress now (Enter)."""
        pattern = self.state.complete_touch(self._now(now_s))
        return None if pattern is None else self.apply_touch(pattern)

    def discard_touch(self) -> None:
        self.state.discard_touch()
        self.message.emit("Touch discarded")

    def apply_touch(self, pattern: TouchPattern, context: np.ndarray | None = None) -> np.ndarray | None:
        """Interpret a completed touch and apply it at the cursor (one undo step).
        ``context`` replaces the one built from what is shown (a replayed session's)."""
        if self.teaching.active or not self.state.touch_allowed or not self.state.document.learned_touches:
            return None  # a document that reads its own touches (a CPG) is told each press and release
        if self.player.playing:
            self.pause()
        self.finish_transition()
        context = self.context() if context is None else np.asarray(context, float)
        before = self.state.displayed_posture()
        interpreter = self.teaching.interpreter
        delta, confidence = interpreter.interpret_with_confidence(pattern.intensities, context)
        delta = np.asarray(delta, float)
        if delta.shape != (self.robot.n_joints,) or not np.all(np.isfinite(delta)):
            # e.g. the thesis kernel's intensity ratio overflowing on an example pressed at 1e-310
            self.message.emit(f"Touch: the {self.teaching.method} interpreter gave no finite change for this "
                              "touch; nothing moved")
            return None
        self.last_confidence = float(confidence)
        after = self.robot.clamp(before + delta)
        names = ", ".join(self.robot.sensors[k].name for k in pattern.pressed)
        self.edit(f"Touch {names}", lambda: self.state.set_posture_at_cursor(after), cause="touch")
        shown_after = self.state.displayed_posture()
        change = shown_after - before
        self.state.last_touch = pattern
        self.teaching.note_touch(LastTouch(pattern, before, context, self.state.cursor_s, change))
        self.state.touch_applied.emit(pattern, change)
        self.touch_applied.emit(pattern, change, context)
        if self.animate_touches and np.max(np.abs(change), initial=0.0) > 1e-6:
            self._transition = (self.clock(), before, shown_after)
            self.state.set_preview(before)  # drawn only: the robot was told the posture after
            self._shown = self.state.preview
        if interpreter.n_examples and self.last_confidence < NOT_SURE_BELOW:
            self.message.emit("Not sure what this touch means: show me (hold the pedal, or T)")
            if self.ask_when_unsure:
                self.pedal_down()
        return change

    def finish_transition(self) -> None:
        """End the touch animation now: any edit or mode change shows the real posture."""
        if self._transition is not None:
            self._transition = None
            self.state.set_preview(None)

    def _animate(self, now_s: float) -> None:
        if self._transition is None:
            return
        if self.state.preview is not self._shown:  # a drag or scrub took over: stop animating
            self._transition = None
            return
        start, before, after = self._transition
        s = min(1.0, max(0.0, (now_s - start) / TRANSITION_S))
        if s >= 1.0:
            self.finish_transition()
            return
        eased = s * s * (3 - 2 * s)
        self.state.set_preview(before + eased * (after - before))
        self._shown = self.state.preview

    def _on_touch_event(self, kind: str, sensors: list[int], t: float) -> None:
        """A press or release, for a document that reads its touches itself (a CPG's protocol)."""
        document = self.state.document
        if document.learned_touches or self.teaching.active:
            return
        _, clock_s = self.robot_session.motion_clock(t)
        for sensor in sensors:
            try:
                edit = document.touch_event(kind, sensor, clock_s, self.state.displayed_posture())
            except ValueError as exc:
                self.message.emit(str(exc))
                return
            self._apply_document_touch(edit)

    def _apply_document_touch(self, edit: TouchEdit | None) -> str | None:
        """A touch the document read itself: one undo step named by what it changed."""
        if edit is None:
            return None
        self.edit(edit.label, lambda: self.state.put_motion(edit.motion), cause="touch")
        self.document_touched.emit(edit)
        self.message.emit(edit.label)
        return edit.label

    def replay_document_touch(self, *logged) -> str:
        """A touch the document read itself, done again from what the session log kept of it."""
        replay = getattr(self.state.document, "replay_touch", None)
        if replay is None:
            raise ValueError(f"a {self.state.document.label} document reads no touches of its own")
        return self._apply_document_touch(replay(*logged))

    def _show_edited(self, label: str, cause: str) -> None:
        """A paused document's edit shows the edited motion at the cursor (a playing one moves there)."""
        if not self.player.playing and self.state.running is not None:
            self.state.set_cursor(self.state.cursor_s)

    @property
    def animating(self) -> bool:
        return self._transition is not None

    # -- teaching (the pedal) ----------------------------------------------------------------

    @property
    def interpreter(self):
        return self.teaching.interpreter

    def pedal_down(self) -> bool:
        """Touch-meaning provision: the keyframe goes back to before the last touch; show the
        meaning (set_joint, or limbs moved by hand), then ``pedal_up``.  False with nothing to teach."""
        if self.teaching.active:
            return True
        if self.teaching.loading:
            self.message.emit("Your meanings are still loading: teach in a moment")
            return False
        if not self.state.document.learned_touches:
            self.message.emit(f"A {self.state.document.label} motion reads its touches by a fixed protocol: "
                              "there is no meaning to teach (undo a touch with Ctrl+Z)")
            return False
        if not self.teaching.can_teach():
            self.message.emit("Touch the robot first: the pedal teaches what the last touch should have done")
            return False
        self.robot_session.mark_hand_moves()
        self.edit("Teach: back to the posture before the touch", self.teaching.enter, cause="teach")
        if not self.teaching.active:
            return False  # the document refused (told): touches stay allowed
        self.message.emit("Show what the touch means (sliders, or move powered-off limbs by hand), "
                          "then release the pedal (or press Teach / T again)")
        return True

    def pedal_up(self) -> Example | None:
        """Leave provision: the example is stored (committed before this returns) and returned;
        None when the posture was not changed."""
        if not self.teaching.active:
            return None
        self._take_posture_shown_by_hand()
        example = self.teaching.leave()
        self._report(example)
        return example

    def pedal_released(self, held_s: float) -> Example | None:
        """The pedal came up after being held ``held_s``: a tap (shorter than ``PEDAL_TAP_S``, with
        nothing moved by a slider or by hand meanwhile) shows the next alternative and stays in
        provision; the end of a longer press, or of one that showed something, leaves provision."""
        held_s = number_argument(held_s, "held_s", "a finite time in seconds")
        if (held_s < PEDAL_TAP_S and self.teaching.unchanged
                and not self.robot_session.moved_by_hand.any()):
            self.next_alternative()
            return None
        return self.pedal_up()

    def next_alternative(self) -> None:
        """Show the next most likely meaning of the last touch (entering provision first, as the
        pedal does); leaving provision, or the next touch, keeps the one on show."""
        if not self.teaching.active and not self.pedal_down():
            return
        shown = self.edit("Teach: another meaning", self.teaching.next_alternative, cause="teach")
        if shown is None:
            self.message.emit(f"The {self.teaching.method} interpreter has no other meaning to offer: "
                              "show it with the sliders")
        elif shown[0] < 0:
            self.message.emit("Back to the posture before the touch: show the meaning with the sliders, or "
                              "ask again for the alternatives")
        else:
            self.message.emit(f"Alternative {shown[0] + 1} of {shown[1]}: press and hold the pedal, touch on or "
                              "Remember to keep it; tap again for the next")

    def remember(self) -> Example | None:
        """RecPoint: what is on show is what the last touch should have done."""
        if not self.state.document.learned_touches:
            self.message.emit(f"A {self.state.document.label} motion reads its touches by a fixed protocol: "
                              "there is no meaning to remember")
            return None
        if not self.teaching.active and not self.teaching.can_teach():
            self.message.emit("Nothing to remember: touch the robot first")
            return None
        self._take_posture_shown_by_hand()
        example = self.teaching.remember()
        self._report(example)
        return example

    def _take_posture_shown_by_hand(self) -> None:
        """Joints powered off were moved by hand: their measured angles go into the keyframe, and
        they are powered on again to hold there."""
        reading = self.robot_session.reading()
        if reading is None:
            return
        measured, kept = reading
        if kept.all():
            return
        shown = self.state.displayed_posture()
        shown[~kept] = measured[~kept]
        self.edit("Teach: posture shown by hand", lambda: self.state.set_posture_at_cursor(shown))
        self.robot_session.power_on()

    def _report(self, example: Example | None) -> None:
        if example is None:
            self.message.emit("Nothing taught: the posture was not changed")
            return
        teaching = self.teaching
        if not teaching.available:
            where = " (this session only: the meaning database is unavailable)"
        elif teaching.pending:
            where = f" (NOT saved yet: {len(teaching.pending)} kept in memory)"
        else:
            where = ""
        self.message.emit(f"Taught meaning {teaching.counts.taught} for {teaching.user}{where}")

    def select_user(self, user: str) -> None:
        if self.teaching.active:
            self.pedal_up()
        self.teaching.select_user(user)
        self.message.emit(f"User {user}: {meanings(self.teaching.interpreter.n_examples)}")

    def set_method(self, method: str) -> None:
        """How the current user's touches are interpreted (rebuilt from the same examples)."""
        if self.teaching.active:
            self.pedal_up()
        self.teaching.set_method(method)

    # -- playback ----------------------------------------------------------------------------

    @property
    def playing(self) -> bool:
        return self.player.playing

    def play(self, now_s: float | None = None) -> None:
        """Play from the cursor (from the start at the end of a motion that does not loop);
        ValueError naming ``now_s`` for a time that is not a finite number."""
        now_s = self._now(now_s)
        if self.player.playing:
            return
        motion = self.state.motion
        start = self.state.cursor_s
        if not motion.loop and start >= motion.duration_s - 1e-6:
            start = 0.0
        self.finish_transition()
        clock, clock_s = self.robot_session.motion_clock(now_s)  # a simulated robot's own time
        self.state.document.play(clock_s, self.state.displayed_posture())
        self.player.play(clock_s, start, clock)
        self.state.show_frame(self.state.document.frame(start, clock_s))
        self.playing_changed.emit(True)

    def pause(self) -> None:
        if not self.player.playing:
            return
        self.player.pause()
        self.state.document.pause()
        self.playing_changed.emit(False)

    def toggle_play(self) -> None:
        if self.player.playing:
            self.pause()
        else:
            self.play()

    def stop(self) -> None:
        self.pause()
        self.state.document.rewind()  # a CPG starts again from its resting network
        self.state.set_cursor(0.0)
        self.stopped.emit()

    def step(self, direction: int) -> None:
        """To the next (direction > 0) or previous keyframe."""
        direction = number_argument(direction, "direction", "a direction, +1 or -1")
        if not self.state.document.has_keyframes:
            return  # no keyframes to step to (a CPG)
        times = self.state.document.motion.times
        t = self.state.cursor_s
        candidates = times[times > t + 1e-6] if direction > 0 else times[times < t - 1e-6]
        if len(candidates):
            self.state.set_cursor(float(candidates[0] if direction > 0 else candidates[-1]))

    def tick(self, now_s: float | None = None) -> None:
        """Advance to ``now_s``: complete a touch whose idle gap passed, animate, play, poll the robot.
        ValueError naming ``now_s`` for a time that is not a finite number (nothing advances)."""
        now_s = self._now(now_s)
        self.calls.drain()
        if self.state.touch.active:
            pattern = self.state.poll_touch(now_s)
            if pattern is not None:
                self.apply_touch(pattern)
        self._animate(now_s)
        clock, clock_s = self.robot_session.motion_clock(now_s)
        if self.player.playing:
            document = self.state.document
            if clock != self.player.clock:  # a simulation connected or gone: go on from here on the new clock
                document.play(clock_s, self.state.displayed_posture())
            t = self.player.tick(clock_s, document.motion, clock)
            self.state.show_frame(document.frame(t, clock_s))
            if not self.player.playing:  # a motion that does not loop came to its end
                document.pause()
                self.playing_changed.emit(False)
        self._apply_document_touch(self.state.document.poll(clock_s))  # a tap that waited for a second
        self.robot_session.tick(now_s)

    # -- the robot ---------------------------------------------------------------------------

    def connect(self, spec: str | BackendSpec) -> str:
        """Connect a robot backend ("model", "sim:flat+rough:3", "sim:flat,stand",
        "serial:/dev/ttyUSB0", "dynamixel:/dev/ttyUSB0@1000000"); returns its name.
        BackendError when it cannot be opened."""
        if self.player.playing:
            self.pause()
        return self.robot_session.connect(spec)

    def begin_connect(self, spec: str | BackendSpec):
        """A connection to ``spec`` for the caller to open off the GUI thread (a serial port or a
        MuJoCo model can take seconds); the robot connected meanwhile stays stoppable.  See
        RobotSession.begin_connect; BackendError at once for a wrong spec."""
        return self.robot_session.begin_connect(spec)

    def finish_connect(self, connecting, safety):
        """Swap in the robot ``connecting`` opened (playback pauses); returns the safety layer
        now out of use, for the caller to close off the GUI thread (RobotSession.finish_connect)."""
        if safety is not None and not connecting.cancelled.is_set() and self.player.playing:
            self.pause()
        return self.robot_session.finish_connect(connecting, safety)

    def disconnect(self) -> None:
        self.robot_session.disconnect()

    def emergency_stop(self, reason: str = "emergency stop") -> bool:
        return self.robot_session.emergency_stop(reason)

    def close(self) -> None:
        """Leave provision (storing its meaning), stop playing and disconnect the robot."""
        self.pedal_up()
        self.pause()
        self.disconnect()
        self.robot_session.files.wait()  # the recorded run of the last play is written
        self.teaching.flush()
        if self._owns_store:  # and a session's meanings kept beside an unusable database are written
            self.teaching.store.close()
