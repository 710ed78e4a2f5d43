"""What one editor shows: robot, the open document, timeline cursor, preview, the touch in
progress, the connected robot's state and the recorded run.  Qt-free.

The edits here are raw: ``app.core.editor.Editor`` wraps each one in its single edit path (undo
step, unsaved mark, session log).  Widgets read this state and redraw on its events.

The document (``app.core.document.Document``: keyframes or a CPG) says what the posture at the
cursor is and what an edit of it does; the state never asks which kind it is.

Two channels say what the posture is:
    posture_changed()            what is drawn changed: every change below, and the ones that
                                 are only drawn (a touch's animation, scrubbing, a playing frame)
    posture_committed(posture)   the robot is to take ``posture`` now: an edit, the cursor put
                                 somewhere, a slider being dragged (the user poses the robot).
                                 The robot session alone listens to it.

Other events (``robot.events.Event``):
    cursor_changed(t)      the timeline cursor moved
    document_changed()     the motion was edited, replaced or restored
    touch_changed()        the touch in progress changed (a face pressed or released)
    touch_applied(pattern, delta)  a completed touch was interpreted and applied (emitted by the Editor)
    live_changed()         the connected robot reported a new state, or the recording on show changed
    touch_event(kind, sensors, t)  a face or skin sensor was pressed or released ("press"/"release")

Names: ``preview_*``/``scrub`` are "while dragging" (drawn, not yet an edit); ``set_*`` commit.
``cause`` says why the motion is changing ("touch", "teach", or "edit" for the user's own edits),
for the session log and its replay.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from app.core.document import Document, Frame, Snapshot
from app.core.keyframe_document import KeyframeDocument, new_motion
from robot.backend import RobotState
from robot.events import Event
from robot.model import RobotModel
from robot.recording import Recording
from robot.touch import TouchAccumulator, TouchPattern


class EditorState:
    """Robot, document and cursor of one editing session.  ``documents(motion)`` makes the
    document of a motion (the editor gives it the robot's shared self-collision model)."""

    def __init__(self, robot: RobotModel, motion=None, path: Path | None = None,
                 documents: Callable[[object], Document] | None = None):
        self.robot = robot
        self.documents = documents or (lambda m: KeyframeDocument(robot, m))
        self.document: Document = self.documents(motion if motion is not None else new_motion(robot))
        self.path = path
        self.cursor_s = 0.0
        self.preview: np.ndarray | None = None
        self.touch = TouchAccumulator(robot.n_sensors)
        self.cursor_changed = Event()
        self.posture_changed = Event()
        self.posture_committed = Event()
        self.document_changed = Event()
        self.touch_changed = Event()
        self.touch_applied = Event()
        self.last_touch: TouchPattern | None = None  # the last applied touch (None once taught)
        self.touch_allowed = True  # False while the user shows a meaning (provision mode)
        self.live: RobotState | None = None  # what the connected robot reports (None: no robot)
        self.recording: Recording | None = None  # the last run of the motion on the robot
        self.show_recording = False
        self.live_changed = Event()
        self.touch_event = Event()
        self.cause = "edit"
        self.running: np.ndarray | None = None  # a playing document's commanded posture, on show
        self._opened = 0  # documents put in whole

    @property
    def motion(self):
        """The open document's motion (what is saved)."""
        return self.document.motion

    @property
    def revision(self) -> tuple[int, int]:
        """Changes whenever the document changes (an edit in place, one replaced, another opened)."""
        return (self._opened, self.document.revision)

    # -- what is on show ---------------------------------------------------------------------

    def displayed_posture(self) -> np.ndarray:
        """The preview while dragging, else a playing document's posture, else the document's
        posture at the cursor."""
        if self.preview is not None:
            return self.preview.copy()
        return self.playing_posture()

    def playing_posture(self) -> np.ndarray:
        """What the robot is to hold while the document plays: its commanded posture, else its
        posture at the cursor."""
        if self.running is not None:
            return self.running.copy()
        return self.document.posture_at(self.cursor_s)

    def display(self) -> tuple[np.ndarray, np.ndarray | None]:
        """(qpos to draw, CoM velocity to draw or None): the recording at the cursor when it is on
        show, else the connected robot as it really is, else the posture at the cursor standing."""
        if self.show_recording and self.recording is not None and len(self.recording):
            posture, base, _, velocity = self.recording.sample(self.cursor_s)
            if not np.any(base[3:]):  # a run that measured no base pose (a real robot): standing
                return self.robot.grounded_qpos(posture), None
            return self.robot.qpos_with_base(posture, base), velocity
        if self.live is not None and self.live.base_qpos is not None:
            return self.robot.qpos_with_base(self.live.posture, self.live.base_qpos), self.live.com_velocity
        if self.live is not None:  # a real robot: its measured joint angles, standing
            return self.robot.grounded_qpos(self.live.posture), None
        return self.robot.grounded_qpos(self.displayed_posture()), None

    def set_live(self, state: RobotState | None) -> None:
        self.live = state
        self.live_changed.emit()

    def set_recording(self, recording: Recording | None, show: bool = True) -> None:
        self.recording = recording
        self.show_recording = bool(recording is not None and show)
        self.live_changed.emit()

    def keyframe_at_cursor(self) -> int | None:
        """The keyframe at the cursor; None when there is none (or the document has no keyframes)."""
        return self.document.keyframes().index_at(self.cursor_s) if self.document.has_keyframes else None

    def _clamped_time(self, t: float) -> float:
        return float(min(max(t, 0.0), max(self.document.duration_s, 0.0) + 3600))

    def set_cursor(self, t: float) -> None:
        """Put the cursor at ``t``: drawn, and the robot takes the posture there."""
        self.scrub(t)
        self.commit()

    def scrub(self, t: float) -> None:
        """The cursor dragged to ``t``: drawn only (``set_cursor`` when it is let go)."""
        self.cursor_s = self._clamped_time(t)
        self.preview = None
        self.running = None
        self.cursor_changed.emit(self.cursor_s)
        self.posture_changed.emit()

    def show_frame(self, frame: Frame) -> None:
        """A playing document's frame: its cursor and posture, drawn (the robot is driven by the
        player, not by what is drawn)."""
        self.cursor_s = float(frame.cursor_s)
        self.preview = None
        self.running = None if frame.posture is None else np.array(frame.posture, float)
        self.cursor_changed.emit(self.cursor_s)
        self.posture_changed.emit()

    def commit(self) -> None:
        """The posture on show is the one the robot is to take now."""
        self.posture_committed.emit(self.displayed_posture())

    def set_preview(self, posture: np.ndarray | None) -> None:
        """Show ``posture`` (clamped) without editing or moving the robot: a touch's animation."""
        self.preview = None if posture is None else self.robot.clamp(posture)
        self.posture_changed.emit()

    def preview_joint(self, joint: int, angle_rad: float) -> None:
        """A slider being dragged: shown, and the robot follows (the user poses it)."""
        posture = self._edit_base()
        posture[joint] = angle_rad
        self.set_preview(posture)
        self.commit()

    def _edit_base(self) -> np.ndarray:
        """What an edit of some joints keeps of the others: the preview being dragged, else the
        document's own posture at the cursor (not a paused network's output, stopped short of a
        collision or not yet settled)."""
        return self.preview.copy() if self.preview is not None else self.document.posture_at(self.cursor_s)

    # -- document ----------------------------------------------------------------------------

    def replace_motion(self, motion, path: Path | None) -> None:
        """Open ``motion`` as the document (from the start: cursor and phase at 0)."""
        self.document = self.documents(motion)
        self.path = path
        self.preview = None
        self.running = None
        self._opened += 1
        self.cursor_s = 0.0
        self.document_changed.emit()
        self.cursor_changed.emit(self.cursor_s)
        self.posture_changed.emit()
        self.commit()

    def snapshot(self) -> Snapshot:
        return self.document.snapshot()

    def same(self, a: Snapshot, b: Snapshot) -> bool:
        return a.kind == b.kind and self.document.same(a, b)

    def restore(self, snapshot: Snapshot) -> None:
        """Put the motion back as ``snapshot`` has it (a snapshot of another kind opens it)."""
        if snapshot.kind != self.document.kind:
            self.document = self.documents(snapshot.motion)
            self._opened += 1
        else:
            self.document.restore(snapshot)
        self._edited()

    def _edited(self) -> None:
        self.preview = None
        self.document_changed.emit()
        self.posture_changed.emit()
        self.commit()

    def put_motion(self, motion) -> None:
        """An edit that replaces the motion whole (every edit of a CPG); a running network keeps
        running, with the new parameters."""
        revision = self.document.revision
        self.document.replace(motion)
        if self.document.revision != revision:
            self._edited()

    # -- edits at the cursor (wrapped in undo steps by the Editor) ----------------------------

    def set_posture_at_cursor(self, posture: np.ndarray) -> int | None:
        """Make ``posture`` (clamped) the document's at the cursor (a keyframe there: its index)."""
        index = self.document.set_posture(self.cursor_s, posture)
        self._edited()
        return index

    def set_joint_at_cursor(self, joint: int, angle_rad: float) -> int | None:
        """Set one joint at the cursor; None (and no edit) when the angle is already there."""
        stored = self.document.posture_at(self.cursor_s)
        target = min(max(angle_rad, self.robot.lower_rad[joint]), self.robot.upper_rad[joint])
        if abs(stored[joint] - target) < 1e-9:
            self.set_preview(None)
            self.commit()
            return None
        posture = self._edit_base()
        posture[joint] = angle_rad
        return self.set_posture_at_cursor(posture)

    def set_joint_frames(self, joint: int, frames) -> None:
        """One joint set at each (time, angle) of ``frames`` (keyframes made where none), as one
        change: the robot is told the result, not each frame on the way."""
        keyframes = self.document.keyframes()
        lower, upper = self.robot.lower_rad[joint], self.robot.upper_rad[joint]
        for t, angle in frames:
            posture = keyframes.posture_at(t)
            if abs(posture[joint] - min(max(angle, lower), upper)) < 1e-9:
                continue  # already there: no keyframe is made for it
            posture[joint] = angle
            keyframes.set_posture(t, posture)
        self._edited()

    def add_keyframe_at_cursor(self) -> int:
        """A keyframe at the cursor holding the posture on show (no-op if one is there)."""
        keyframes = self.document.keyframes()
        index = keyframes.index_at(self.cursor_s)
        if index is not None:
            return index
        return self.set_posture_at_cursor(self.displayed_posture())

    def delete_keyframe(self, index: int) -> None:
        self.document.keyframes().delete(index)
        self._edited()

    def duplicate_keyframe(self, index: int, time_s: float) -> int:
        new = self.document.keyframes().duplicate(index, time_s)
        self._edited()
        return new

    def move_keyframe(self, index: int, time_s: float) -> int:
        new = self.document.keyframes().move(index, time_s)
        self._edited()
        return new

    def set_interpolation_at_cursor(self, kind: str) -> None:
        """How the segment that starts at the keyframe under the cursor is interpolated."""
        self.document.keyframes().set_interpolation(self.cursor_s, kind)
        self._edited()

    def retime(self, start_s: float, end_s: float, new_end_s: float) -> None:
        self.document.keyframes().retime(start_s, end_s, new_end_s)
        self._edited()

    def set_loop(self, loop: bool) -> None:
        self.document.keyframes().set_loop(loop)
        self._edited()

    def set_speed(self, speed: float) -> None:
        self.document.set_speed(speed)
        self._edited()

    def mirror_at_cursor(self) -> int | None:
        return self.set_posture_at_cursor(self.robot.mirror(self.displayed_posture()))

    def reset_at_cursor(self) -> int | None:
        return self.set_posture_at_cursor(self.robot.default_posture)

    def paste_at_cursor(self, posture: np.ndarray, joints: list[int] | None = None) -> int | None:
        """Paste a whole posture, or only ``joints`` of it, at the cursor."""
        target = self.displayed_posture()
        idx = np.arange(self.robot.n_joints) if joints is None else np.asarray(joints, int)
        target[idx] = np.asarray(posture, float)[idx]
        return self.set_posture_at_cursor(target)

    # -- touch -------------------------------------------------------------------------------

    def press(self, sensors, t: float) -> None:
        if not self.touch_allowed:
            return
        self.touch.press(sensors, t)
        self.touch_event.emit("press", [int(s) for s in sensors], t)
        self.touch_changed.emit()

    def release(self, t: float, sensors=None) -> None:
        released = list(self.touch._pressed_since) if sensors is None else [int(s) for s in sensors]
        self.touch.release(t, sensors)
        self.touch_event.emit("release", released, t)
        self.touch_changed.emit()

    @contextmanager
    def caused_by(self, cause: str) -> Iterator[None]:
        """Motion changes inside are tagged with ``cause`` (for the session log)."""
        previous, self.cause = self.cause, cause
        try:
            yield
        finally:
            self.cause = previous

    def discard_touch(self) -> None:
        self.touch.discard()
        self.touch_changed.emit()

    def touch_intensities(self, t: float) -> np.ndarray:
        return self.touch.intensities(t)

    def poll_touch(self, t: float) -> TouchPattern | None:
        """The touch that completed by ``t`` (idle gap), not yet applied."""
        pattern = self.touch.poll(t)
        if pattern is not None:
            self.touch_changed.emit()
        return pattern

    def complete_touch(self, t: float) -> TouchPattern | None:
        pattern = self.touch.complete(t)
        self.touch_changed.emit()
        return pattern
