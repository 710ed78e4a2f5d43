"""Teaching, Qt-free: the current user, their interpreter built from the meaning store, and
touch-meaning provision mode (thesis 4.2), the pedal protocol.

Provision mode: on pedal down the keyframe goes back to the posture it had before the last touch;
the user shows the intended posture (sliders, or powered-off limbs on a robot); on pedal up the
example (that touch, its context, shown posture - posture before) is committed to the store and
the shown posture stays as the keyframe (thesis footnote 3).  ``remember`` (the thesis RecPoint)
stores the same example without the mode.

A meaning the store cannot take (a full disk, a read-only or damaged database) is kept in memory,
used at once, and retried with every later teaching (``pending``); the user is told.

Events:
    mode_changed(bool)      provision mode entered (True) or left
    user_changed(str)
    counts_changed()        touches or taught examples changed
    taught(example)         a meaning was taught (stored, or pending when the store failed)
    message(str)            something to tell the user
"""

from __future__ import annotations

import sqlite3
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from app.core.state import EditorState
from interpret.interpreter import TouchInterpreter
from interpret.store import Example, MeaningStore, MeaningStoreError
from robot.events import Event
from robot.touch import TouchPattern

DEFAULT_USER = "default"


@dataclass
class TeachingCounts:
    """This session's touches and taught meanings, in order (the Fig. 4.15 curve)."""

    touches: int = 0
    taught: int = 0
    history: list[tuple[int, int]] = field(default_factory=list)  # (touches, taught) after each event

    def ratio(self) -> float:
        return self.taught / self.touches if self.touches else 0.0


@dataclass
class LastTouch:
    """What the last applied touch was: the example a teaching would store."""

    pattern: TouchPattern
    before: np.ndarray  # the edited posture before the touch
    context: np.ndarray  # the interpreter's context at the touch
    time_s: float  # the cursor time it was applied at
    delta: np.ndarray  # the change it made


class Teaching:
    """The user's meanings for the editor's robot, and provision mode."""

    def __init__(self, state: EditorState, store: MeaningStore | None, user: str = DEFAULT_USER,
                 make_interpreter: Callable[[int, int], object] | None = None,
                 apply_posture: Callable[[np.ndarray], None] | None = None):
        self.state = state
        self._apply_posture = apply_posture or state.set_posture_at_cursor
        self.store = store
        self.user = user
        self.active = False
        self.counts = TeachingCounts()
        self.last: LastTouch | None = None
        self.pending: list[Example] = []  # taught but not yet in the store
        self.via = "pedal"  # how the last meaning was taught: "pedal" (provision mode) or "remember"
        self.mode_changed = Event()
        self.user_changed = Event()
        self.counts_changed = Event()
        self.taught = Event()
        self.message = Event()
        self._make = make_interpreter or (lambda n_sensors, n_joints: TouchInterpreter(n_sensors, n_joints))
        self.interpreter = self._make(state.robot.n_sensors, state.robot.n_joints)
        if store is not None:
            robot = state.robot
            try:
                store.register_robot(robot.name, robot.joint_names, [s.name for s in robot.sensors])
            except MeaningStoreError as exc:
                self.message.emit(f"Meaning database: {exc}")
        self.select_user(user)

    @property
    def available(self) -> bool:
        return self.store is not None

    def users(self) -> list[str]:
        if self.store is None:
            return [self.user]
        try:
            return self.store.users()
        except MeaningStoreError as exc:
            self.message.emit(f"Meaning database: {exc}")
            return [self.user]

    def select_user(self, user: str) -> None:
        """Make ``user`` current (created if new) and load their examples into a new interpreter."""
        robot = self.state.robot
        interpreter = self._make(robot.n_sensors, robot.n_joints)
        if self.store is not None:
            try:
                self.store.ensure_user(user)
                for example in self.store.examples(user, robot.name):
                    if example.touch.shape == (robot.n_sensors,) and example.delta.shape == (robot.n_joints,) \
                            and example.context.shape == (interpreter.n_context,):
                        interpreter.add(example.touch, example.context, example.delta)
            except MeaningStoreError as exc:
                self.message.emit(f"Meaning database: {exc}")
        self.user = user
        self.pending = []
        self.interpreter = interpreter
        self.user_changed.emit(user)

    def note_touch(self, last: LastTouch) -> None:
        """A touch was applied: it is what a teaching would explain."""
        self.last = last
        self.counts.touches += 1
        self.counts.history.append((self.counts.touches, self.counts.taught))
        self.counts_changed.emit()

    # -- provision mode ----------------------------------------------------------------------

    def can_teach(self) -> bool:
        return self.last is not None

    def enter(self) -> bool:
        """Pedal down: back to the posture before the last touch.  False if there is nothing to
        teach.  (The Editor runs this inside its edit path, as one undo step.)"""
        if self.active or not self.can_teach():
            return False
        state = self.state
        if abs(state.cursor_s - self.last.time_s) > 1e-9:
            state.set_cursor(self.last.time_s)
        state.discard_touch()
        state.touch_allowed = False
        self._apply_posture(self.last.before)
        self.active = True
        self.mode_changed.emit(True)
        return True

    def leave(self) -> Example | None:
        """Pedal up: store the example and keep the shown posture; None when nothing changed."""
        if not self.active:
            return None
        self.active = False
        self.state.touch_allowed = True
        self.via = "pedal"
        example = self._commit()
        self.mode_changed.emit(False)
        return example

    def remember(self) -> Example | None:
        """RecPoint: the posture on show at the cursor is what the last touch meant."""
        if self.active:
            return self.leave()
        if not self.can_teach():
            return None
        self.via = "remember"
        return self._commit()

    def _commit(self) -> Example | None:
        state, last = self.state, self.last
        if last is None:
            return None
        delta = state.displayed_posture() - last.before
        if np.max(np.abs(delta), initial=0.0) < 1e-6:
            return None  # no change shown: a zero example would add nothing to the kernel sum
        example = Example(last.pattern.intensities, last.context, delta, state.robot.name,
                          state.motion.name, last.time_s)
        self.interpreter.add(example.touch, example.context, example.delta)
        self.pending.append(example)
        self.flush()
        self.counts.taught += 1
        self.counts.history.append((self.counts.touches, self.counts.taught))
        self.last = None  # taught: a second pedal press needs a new touch
        self.counts_changed.emit()
        self.taught.emit(example)
        return example

    def flush(self) -> bool:
        """Store the pending meanings, oldest first; True when none is left.  Each is committed
        before the next is tried, so a failure part way keeps the rest pending."""
        if self.store is None:
            return not self.pending
        while self.pending:
            try:
                self.store.add_example(self.user, self.pending[0])
            except (MeaningStoreError, sqlite3.Error, OSError) as exc:
                self.message.emit(f"Meaning not saved ({exc}); {len(self.pending)} kept for this session "
                                  "and retried with the next one (Users → Export meanings saves them elsewhere)")
                return False
            self.pending.pop(0)
        return True
