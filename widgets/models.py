"""What each widget is given: the narrow model it shows and the few commands it may give.

Widgets know nothing of the editor core's classes: the window hands each one objects with these
shapes (the core's ``EditorState``, ``Editor``, ``Teaching`` and ``RobotSession`` have them), so
the imports run one way, from the window down through the widgets to ``robot/``.

``Shown`` is what is on show (``app.core.state.EditorState``): the robot, the open document and
its cursor, and the events that say they changed.  Names of events: ``*_changed`` for "it is
different now"; ``posture_changed`` covers what is only drawn (an animation, a scrub), while
``posture_committed`` is what the robot takes.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from robot.events import Event


class Shown(Protocol):
    robot: Any
    document: Any
    cursor_s: float
    preview: np.ndarray | None
    touch: Any
    live: Any
    recording: Any
    show_recording: bool
    last_touch: Any
    cursor_changed: Event
    posture_changed: Event
    document_changed: Event
    touch_changed: Event
    touch_applied: Event
    live_changed: Event

    @property
    def motion(self) -> Any: ...

    def displayed_posture(self) -> np.ndarray: ...

    def display(self) -> tuple[np.ndarray, np.ndarray | None]: ...

    def keyframe_at_cursor(self) -> int | None: ...

    def set_cursor(self, t: float) -> None: ...

    def scrub(self, t: float) -> None: ...

    def touch_intensities(self, t: float) -> np.ndarray: ...

    def press(self, sensors, t: float) -> None: ...

    def release(self, t: float, sensors=None) -> None: ...


class JointEdits(Protocol):
    """The joint sliders' commands: a drag is shown (and followed by the robot), a release edits."""

    @property
    def playing(self) -> bool: ...

    def preview_joint(self, joint: int, angle_rad: float) -> None: ...

    def set_joint(self, joint: int, angle_rad: float) -> None: ...


class OscillatorEdits(Protocol):
    def set_oscillator(self, joint: int, **changes) -> None: ...

    def set_base_frequency(self, rad_s: float) -> None: ...


class KeyframeEdits(Protocol):
    def move_keyframe(self, index: int, time_s: float) -> None: ...


class TransportEdits(Protocol):
    playing_changed: Event

    def toggle_play(self) -> None: ...

    def stop(self) -> None: ...

    def step(self, direction: int) -> None: ...

    def set_loop(self, loop: bool) -> None: ...

    def set_speed(self, speed: float) -> None: ...


class UndoHistory(Protocol):
    """The undo history (``app.core.history.History``) and the commands that walk it."""

    history: Any

    def undo(self) -> bool: ...

    def redo(self) -> bool: ...


class Pushing(Protocol):
    """A simulated robot the 3D view can push with the mouse, and the self-collision model whose
    parts it paints red (``app.core.robot_session.RobotSession``)."""

    collisions: Any

    def can(self, capability: str) -> bool: ...

    def push(self, part: str, point_world: np.ndarray, force_n: np.ndarray) -> None: ...

    def release(self) -> None: ...

