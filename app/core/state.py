"""What one editor shows: robot, motion, timeline cursor, preview, the touch in progress, the
connected robot's state and the recorded run.  Qt-free.

The edits here are raw: ``app.core.editor.Editor`` wraps each one in its single edit path (undo
step, unsaved mark, session log).  Widgets read this state and redraw on its events.

Events (``robot.events.Event``):
    cursor_changed(t)      the timeline cursor moved
    posture_changed()      the posture on show changed (cursor, preview or an edit)
    document_changed()     the motion was edited, replaced or restored
    touch_changed()        the touch in progress changed (a face pressed or released)
    touch_applied(pattern, delta)  a completed touch was interpreted and applied (emitted by the Editor)
    live_changed()         the connected robot reported a new state, or the recording on show changed
    touch_event(kind, sensors, t)  a face or skin sensor was pressed or released ("press"/"release")

``cause`` says why the motion is changing ("touch", "teach", or "edit" for the user's own edits),
for the session log and its replay.

The document is a keyframe motion or a CPG motion (``robot.cpg.CpgMotion``, immutable: an edit
replaces it).  The keyframe edits here refuse a CPG document with a ValueError (the editor tells
the user); while a CPG runs, the posture on show is its network's output (``show_running``).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robot.backend import RobotState
from robot.events import Event
from robot.model import RobotModel
from robot.motion import Keyframe, KeyframeMotion
from robot.recording import Recording
from robot.touch import TouchAccumulator, TouchPattern


def is_keyframes(motion) -> bool:
    """Whether the document ``motion`` is a keyframe motion (else it is a CPG motion)."""
    return isinstance(motion, KeyframeMotion)


@dataclass(frozen=True)
class Snapshot:
    """Everything an undo step restores: a private copy of the whole motion (keyframes, loop,
    duration, speed); a CPG motion is immutable, so its snapshot is the motion itself."""

    motion: KeyframeMotion

    def same_as(self, other: Snapshot) -> bool:
        a, b = self.motion, other.motion
        if not (is_keyframes(a) and is_keyframes(b)):
            return a is b or (type(a) is type(b) and a == b)
        if (a.loop, a.speed, a.start, len(a.keyframes)) != (b.loop, b.speed, b.start, len(b.keyframes)):
            return False
        if abs(a.duration_s - b.duration_s) > 1e-6:
            return False
        changed = [k for k, (x, y) in enumerate(zip(a.keyframes, b.keyframes, strict=True)) if x is not y]
        if not changed:
            return True  # the same keyframe objects: nothing to compare
        return KeyframeMotion(a.joint_names, [a.keyframes[k] for k in changed], a.rest_posture).equals(
            KeyframeMotion(b.joint_names, [b.keyframes[k] for k in changed], b.rest_posture), atol=0.0)


def new_motion(robot: RobotModel) -> KeyframeMotion:
    """An empty-looking motion: one keyframe at 0 s with the robot's default posture."""
    return KeyframeMotion(robot.joint_names, [Keyframe(0.0, robot.default_posture.copy())],
                          robot.default_posture.copy(), robot=robot.name, name="untitled")


class EditorState:
    """Robot, motion and cursor of one editing session."""

    def __init__(self, robot: RobotModel, motion: KeyframeMotion | None = None, path: Path | None = None):
        self.robot = robot
        self.motion = motion if motion is not None else new_motion(robot)
        self.path = path
        self.cursor_s = 0.0
        self.preview: np.ndarray | None = None
        self.touch = TouchAccumulator(robot.n_sensors)
        self.cursor_changed = Event()
        self.posture_changed = Event()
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
        self.running: np.ndarray | None = None  # a running CPG's commanded posture, on show
        self._replacements = 0  # documents put in whole (a CPG is replaced by each edit, not changed)

    @property
    def is_cpg(self) -> bool:
        return not is_keyframes(self.motion)

    @property
    def revision(self) -> tuple[int, int]:
        """Changes whenever the document changes (an edit in place, or a CPG replaced)."""
        return (self._replacements, getattr(self.motion, "revision", 0))

    def _keyframe_motion(self) -> KeyframeMotion:
        """The keyframe document, or a ValueError saying a CPG has none (told to the user)."""
        if self.is_cpg:
            raise ValueError("A CPG motion has no keyframes: touch the robot while it runs, or set "
                             "its oscillators in the joint panel")
        return self.motion

    # -- what is on show ---------------------------------------------------------------------

    def displayed_posture(self) -> np.ndarray:
        """The preview while dragging, else a running CPG's posture, else the motion's posture at
        the cursor."""
        if self.preview is not None:
            return self.preview.copy()
        if self.running is not None:
            return self.running.copy()
        if self.is_cpg:  # the settled network at the cursor's phase (the timeline's one period)
            return self.robot.clamp(self.motion.steady_output([self.cursor_s * self.motion.base_frequency])[0])
        return self.motion.sample(self.cursor_s)

    def display(self) -> tuple[np.ndarray, np.ndarray | None]:
        """(qpos to draw, CoM velocity to draw or None): the recording at the cursor when it is on
        show, else the connected robot as it really is, else the posture at the cursor standing."""
        if self.show_recording and self.recording is not None and len(self.recording):
            posture, base, _, velocity = self.recording.sample(self.cursor_s)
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
        return None if self.is_cpg else self.motion.index_at(self.cursor_s)

    def set_cursor(self, t: float) -> None:
        t = float(min(max(t, 0.0), max(self.motion.duration_s, 0.0) + 3600))
        self.cursor_s = t
        self.preview = None
        self.running = None
        self.cursor_changed.emit(t)
        self.posture_changed.emit()

    def show_running(self, posture: np.ndarray, cursor_s: float) -> None:
        """A running CPG's commanded posture, and its phase as a time in the period, on show."""
        self.cursor_s = float(cursor_s)
        self.preview = None
        self.running = np.array(posture, float)
        self.cursor_changed.emit(self.cursor_s)
        self.posture_changed.emit()

    def set_preview(self, posture: np.ndarray | None) -> None:
        """Show ``posture`` (clamped) without editing: slider drags and touch animations."""
        self.preview = None if posture is None else self.robot.clamp(posture)
        self.posture_changed.emit()

    def preview_joint(self, joint: int, angle_rad: float) -> None:
        posture = self.displayed_posture()
        posture[joint] = angle_rad
        self.set_preview(posture)

    # -- document ----------------------------------------------------------------------------

    def replace_motion(self, motion: KeyframeMotion, path: Path | None) -> None:
        self.motion = motion
        self.path = path
        self.preview = None
        self.running = None
        self._replacements += 1
        self.cursor_s = min(self.cursor_s, motion.duration_s)
        self.document_changed.emit()
        self.cursor_changed.emit(self.cursor_s)
        self.posture_changed.emit()

    def snapshot(self) -> Snapshot:
        return Snapshot(self.motion) if self.is_cpg else Snapshot(self.motion.shared_copy())

    def restore(self, snapshot: Snapshot) -> None:
        """Put the motion back as ``snapshot`` has it (keyframes, loop, duration, speed; a CPG
        motion whole)."""
        source = snapshot.motion
        if self.is_cpg or not is_keyframes(source):  # a CPG is replaced whole
            self.set_cpg(source)
            return
        self.motion.keyframes = list(source.keyframes)  # shared: keyframes are replaced, never changed
        self.motion.loop = source.loop
        self.motion.duration_s = source.duration_s
        self.motion.speed = source.speed
        self.motion._touch()
        self.preview = None
        self.document_changed.emit()
        self.posture_changed.emit()

    def _edited(self) -> None:
        self.preview = None
        self.document_changed.emit()
        self.posture_changed.emit()

    def set_cpg(self, motion) -> None:
        """Make the CPG motion ``motion`` the document (an edit of a CPG replaces it whole); a
        running network keeps running, with the new parameters."""
        if is_keyframes(motion):
            raise ValueError("set_cpg: expected a CPG motion, found a keyframe motion")
        if motion is self.motion:
            return
        self.motion = motion
        self._replacements += 1
        self._edited()

    # -- edits at the cursor (wrapped in undo steps by the Qt layer) ------------------------

    def set_posture_at_cursor(self, posture: np.ndarray) -> int:
        """Store ``posture`` (clamped) at the cursor, creating a keyframe there if none; returns
        the keyframe index."""
        self._keyframe_motion()
        posture = self.robot.clamp(posture)
        index = self.keyframe_at_cursor()
        if index is None:
            index = self.motion.add(Keyframe(self.cursor_s, posture))
        else:
            self.motion.set_posture(index, posture, np.ones(self.robot.n_joints, dtype=bool))
        self._edited()
        return index

    def set_joint_at_cursor(self, joint: int, angle_rad: float) -> int | None:
        """Set one joint at the cursor; None (and no edit) when the angle is already there."""
        stored = self.motion.sample(self.cursor_s)
        target = min(max(angle_rad, self.robot.lower_rad[joint]), self.robot.upper_rad[joint])
        if abs(stored[joint] - target) < 1e-9:
            self.set_preview(None)
            return None
        posture = self.displayed_posture()
        posture[joint] = angle_rad
        return self.set_posture_at_cursor(posture)

    def add_keyframe_at_cursor(self) -> int:
        """A keyframe at the cursor holding the posture on show (no-op if one is there)."""
        self._keyframe_motion()
        index = self.keyframe_at_cursor()
        if index is not None:
            return index
        return self.set_posture_at_cursor(self.displayed_posture())

    def delete_keyframe(self, index: int) -> None:
        self._keyframe_motion()
        if len(self.motion.keyframes) <= 1:
            raise ValueError("a motion keeps at least one keyframe")
        self.motion.remove(index)
        self._edited()

    def duplicate_keyframe(self, index: int, time_s: float) -> int:
        self._keyframe_motion()
        key = self.motion.keyframes[index]
        new = self.motion.add(Keyframe(time_s, key.posture.copy(), key.mask.copy(), key.interpolation))
        self._edited()
        return new

    def move_keyframe(self, index: int, time_s: float) -> int:
        self._keyframe_motion()
        new = self.motion.move(index, max(0.0, time_s))
        self._edited()
        return new

    def set_interpolation_at_cursor(self, kind: str) -> None:
        """How the segment that starts at the keyframe under the cursor is interpolated."""
        self._keyframe_motion()
        index = self.keyframe_at_cursor()
        if index is None:
            raise ValueError("No keyframe at the cursor: its segment's interpolation cannot be set")
        self.motion.set_interpolation(index, kind)
        self._edited()

    def retime(self, start_s: float, end_s: float, new_end_s: float) -> None:
        self._keyframe_motion()
        self.motion.retime(start_s, end_s, new_end_s)
        self._edited()

    def set_loop(self, loop: bool) -> None:
        self._keyframe_motion()
        self.motion.set_loop(loop)
        self._edited()

    def set_speed(self, speed: float) -> None:
        if self.is_cpg:  # its network runs this much faster than the wall clock
            self.set_cpg(self.motion.with_speed(speed))
            return
        self.motion.set_speed(speed)
        self._edited()

    def mirror_at_cursor(self) -> int:
        return self.set_posture_at_cursor(self.robot.mirror(self.displayed_posture()))

    def reset_at_cursor(self) -> int:
        return self.set_posture_at_cursor(self.robot.default_posture)

    def paste_at_cursor(self, posture: np.ndarray, joints: list[int] | None = None) -> int:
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
