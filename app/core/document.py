"""What the editor edits: the document protocol, and the kinds of document there are.  Qt-free.

A document is one motion of one kind (keyframes, ``app.core.keyframe_document``; a CPG,
``app.core.cpg_document``) and everything the editor asks of it: the posture it has at a time,
what a touch or a slider edits, a snapshot and its restore for undo, how it plays (told the
time), and what the server's ``ZED`` commands read.  The ``Editor`` holds one open document
and delegates to it; it never asks which kind it is.

A new kind of document is one new module with a class that follows ``Document``, named in
``app.core.document_kinds.KINDS``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import numpy as np


@dataclass(frozen=True)
class Snapshot:
    """Everything an undo step restores: the kind's own private copy of the whole motion."""

    kind: str
    motion: Any


@dataclass(frozen=True)
class Frame:
    """What a playing document shows at one tick: the cursor (motion time, or a CPG's phase as a
    time in its period) and the posture commanded there (None: the document's posture at the
    cursor)."""

    cursor_s: float
    posture: np.ndarray | None = None


@dataclass(frozen=True)
class TouchEdit:
    """A touch a document read itself (a CPG's press, timed by its oscillators): the undo step's
    label, the motion it makes, and the touch as the session log keeps it."""

    label: str
    motion: Any
    touch: Any = None


class Document(Protocol):
    """One open motion.  ``kind`` names it in files, the session log and ``ZED STATE``; ``label``
    in the window ("Player: keyframes"); ``suffix`` and ``files`` in file dialogs."""

    kind: ClassVar[str]
    label: ClassVar[str]
    suffix: ClassVar[str]
    files: ClassVar[str]
    learned_touches: ClassVar[bool]  # completed touches go to the learned interpreter (and the pedal teaches them)
    has_keyframes: ClassVar[bool]  # ``keyframes()`` gives its keyframe edits (else it raises ValueError)
    motion: Any
    would_collide: frozenset[int]  # parts the posture it commands would have made collide (drawn red)

    @property
    def revision(self) -> object:
        """Changes whenever the motion changes (in place, or replaced); compared, never read."""
        ...

    @property
    def duration_s(self) -> float: ...

    def posture_at(self, t: float) -> np.ndarray:
        """The posture the document holds at cursor time ``t`` (radians, joint order, clamped)."""
        ...

    def set_posture(self, t: float, posture: np.ndarray) -> None:
        """Make ``posture`` the one the document holds at ``t``: what a touch, a slider and
        ``ZED POSTURE`` edit.  ValueError (told to the user) when the kind cannot."""
        ...

    def keyframes(self):
        """The keyframe edits (``KeyframeDocument``); ValueError saying why a kind has none."""
        ...

    def oscillators(self):
        """The oscillator edits (``CpgDocument``); ValueError saying why a kind has none."""
        ...

    def set_speed(self, speed: float) -> None: ...

    def snapshot(self) -> Snapshot: ...

    def restore(self, snapshot: Snapshot) -> None: ...

    def same(self, a: Snapshot, b: Snapshot) -> bool: ...

    def refuse_pattern(self) -> str | None:
        """Why a completed touch pattern (``Editor.touch``) means nothing here; None when it does."""
        ...

    def play(self, clock_s: float, shown: np.ndarray) -> None:
        """Playback starts at ``clock_s`` of the motion clock, from the posture ``shown``."""
        ...

    def pause(self) -> None: ...

    def rewind(self) -> None:
        """A new start (Stop): the next play begins from the motion's own start."""
        ...

    def frame(self, t: float, clock_s: float) -> Frame:
        """Playing: what is on show at motion time ``t`` (``Playback``), ``clock_s`` of its clock."""
        ...

    def touch_event(self, kind: str, sensor: int, clock_s: float, shown: np.ndarray) -> TouchEdit | None:
        """A sensor pressed or released ("press"/"release") at ``clock_s``: (undo label, the
        motion it makes) when that completes a touch the document reads itself, else None."""
        ...

    def poll(self, clock_s: float) -> TouchEdit | None:
        """A touch the document reads itself that completed by waiting (a single tap)."""
        ...

    def replace(self, motion: Any) -> None:
        """Make ``motion`` (of this kind) the document's motion (an edit of an immutable kind)."""
        ...

    def readout(self, t: float) -> str:
        """Where the cursor ``t`` is, in the document's words (the transport's readout)."""
        ...

    def still_copy(self) -> Any:
        """A copy of the motion that no later edit changes (a server play reads it)."""
        ...

    def describe(self) -> tuple[str, int]:
        """(kind, its count: keyframes or oscillators) for ``ZED STATE``."""
        ...

    def document(self, digits: int | None = None) -> dict:
        """The motion's JSON document."""
        ...


class MotionDocument:
    """What every kind does the same way: it holds one motion of its ``motion_type`` for a robot,
    counts the times the motion was replaced whole, and writes it as its kind's JSON
    (``json_of``)."""

    motion_type: ClassVar[type]
    noun: ClassVar[str]  # "keyframe", "CPG": in "a CPG document holds CPG motions"

    def __init__(self, robot, motion: Any, collisions=None):
        self.robot = robot
        self.motion = motion
        self._replacements = 0

    @classmethod
    def holds(cls, motion: Any) -> bool:
        return isinstance(motion, cls.motion_type)

    def replace(self, motion: Any) -> None:
        if not self.holds(motion):
            raise ValueError(f"a {self.noun} document holds {self.noun} motions, found {type(motion).__name__}")
        if motion is not self.motion:
            self.motion = motion
            self._replacements += 1

    def document(self, digits: int | None = None) -> dict:
        return self.json_of(self.motion, digits)
