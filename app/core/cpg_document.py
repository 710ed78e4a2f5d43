"""A CPG motion (``robot.cpg.CpgMotion``) as the editor's document (``app.core.document.
Document``).  Qt-free.

The motion is immutable: every edit replaces it, and the network that runs it
(``app.core.cpg_editing.CpgRun``) keeps running with the new parameters.  The posture it holds at
a cursor time is its settled output at that clock phase (the timeline shows one period); a slider,
or ``ZED POSTURE``, moves the oscillators' offsets so that this posture becomes the one given.
Touches are read by the thesis's fixed protocol from each press and release, timed by the running
oscillators (``CpgTouchProtocol``), not by the learned interpreter, so the pedal has nothing to
teach here.  The network runs on the motion clock it is given (a simulated robot's own time).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from app.core.cpg_editing import CompletedTouch, CpgRun, CpgTouchProtocol
from app.core.document import Frame, MotionDocument, Snapshot, TouchEdit
from robot.collision import SelfCollision
from robot.cpg import CpgMotion, CpgState
from robot.cpg_touch import CpgTouch
from robot.formats.cpg_file import cpg_document
from robot.model import RobotModel

NO_KEYFRAMES = ("A CPG motion has no keyframes: touch the robot while it runs, or set its oscillators in "
                "the joint panel")
OSCILLATOR_FIELDS = ("offset", "amplitude", "phase", "multiple")


class CpgDocument(MotionDocument):
    motion_type = CpgMotion
    noun = "CPG"
    kind = "cpg"
    label = "CPG"
    suffix = ".cpg.json"
    files = "CPG motions"
    learned_touches = False
    has_keyframes = False

    def __init__(self, robot: RobotModel, motion: CpgMotion, collisions: SelfCollision | None = None):
        super().__init__(robot, motion)
        self.run = CpgRun(robot, collisions or SelfCollision(robot))
        self.protocol = CpgTouchProtocol(robot, self.run, lambda: self.motion, self._shown)
        self._on_show: np.ndarray | None = None

    @property
    def revision(self) -> int:
        return self._replacements

    @property
    def duration_s(self) -> float:
        return self.motion.period_s

    @property
    def would_collide(self) -> frozenset[int]:
        return self.run.would_collide

    def _shown(self) -> np.ndarray:
        return self._on_show if self._on_show is not None else self.posture_at(0.0)

    def phase(self, t: float) -> float:
        return t * self.motion.base_frequency

    def posture_at(self, t: float) -> np.ndarray:
        """The settled network at the clock phase of ``t`` in the period, within the joint limits."""
        return self.robot.clamp(self.motion.steady_output([self.phase(t)])[0])

    def period_curves(self, points: int) -> tuple[np.ndarray, np.ndarray]:
        """(times in one period (s), postures (points + 1, n_joints) in radians, within the limits),
        closed at the period: what the timeline draws."""
        outputs = self.robot.clamp(self.motion.period_samples(points))
        return np.linspace(0.0, self.motion.period_s, points + 1), np.vstack([outputs, outputs[:1]])

    def set_posture(self, t: float, posture: np.ndarray) -> None:
        """The offsets move so that the settled posture at ``t`` is ``posture`` (clamped)."""
        target = self.robot.clamp(posture)
        now = self.motion.steady_output([self.phase(t)])[0]
        shown = self.robot.clamp(now)
        motion = self.motion
        for j in np.flatnonzero(np.abs(target - shown) > 1e-9):
            motion = motion.with_oscillator(int(j), offset=float(motion.oscillators[j].offset + target[j] - now[j]))
        self.replace(motion)

    def keyframes(self):
        raise ValueError(NO_KEYFRAMES)

    def set_speed(self, speed: float) -> None:
        self.replace(self.motion.with_speed(speed))  # its network runs this much faster than the clock

    def oscillators(self) -> CpgDocument:
        return self

    @staticmethod
    def check_fields(changes: dict) -> None:
        unknown = [key for key in changes if key not in OSCILLATOR_FIELDS]
        if unknown:
            raise ValueError(f"{unknown[0]!r}: expected one of {', '.join(OSCILLATOR_FIELDS)}")

    def with_oscillator(self, joint: int, **changes: Any) -> CpgMotion:
        """The motion with joint ``joint``'s oscillator changed (fields checked by ``check_fields``)."""
        return self.motion.with_oscillator(joint, **changes)

    def with_base_frequency(self, rad_s: float) -> CpgMotion:
        return self.motion.with_base_frequency(float(rad_s))

    # -- undo ----------------------------------------------------------------------------------

    def snapshot(self) -> Snapshot:
        return Snapshot(self.kind, self.motion)  # immutable: the motion is its own copy

    def restore(self, snapshot: Snapshot) -> None:
        self.replace(snapshot.motion)

    def same(self, a: Snapshot, b: Snapshot) -> bool:
        return a.motion is b.motion or a.motion == b.motion

    # -- playing: the running network ------------------------------------------------------------

    def play(self, clock_s: float, shown: np.ndarray) -> None:
        """Run the network from where it was (from rest the first time), moving from ``shown``."""
        self.run.start(self.motion, clock_s, shown)
        self._on_show = self.run.commanded

    def pause(self) -> None:
        """The network stops where it is; a touch under way is dropped."""
        self.run.pause()
        self.protocol.clear()

    def rewind(self) -> None:
        """Stop, or a new start: the next play begins from the resting network."""
        self.run.reset()
        self.protocol.clear()
        self._on_show = None

    def frame(self, t: float, clock_s: float) -> Frame:
        """The network stepped to ``clock_s``: its phase as the cursor, its commanded posture."""
        self.run.advance(self.motion, clock_s)
        if self.run.commanded is None:
            return Frame(t)
        self._on_show = self.run.commanded
        return Frame(self.run.cursor_s(self.motion), self.run.commanded.copy())

    # -- touches, read by the fixed protocol ---------------------------------------------------------

    def refuse_pattern(self) -> str | None:
        return ("a CPG motion is touched by presses and releases (press, release): their lengths are read "
                "as phase advances")

    def touch_event(self, kind: str, sensor: int, clock_s: float, shown: np.ndarray) -> TouchEdit | None:
        """A press or release at ``clock_s``; ValueError when the network is not running (a press is
        timed by its running oscillators)."""
        self.run.advance(self.motion, clock_s)  # the phases at the very time of the press or release
        self._on_show = np.array(shown, float)
        if kind == "press" and not self.protocol.ready:
            raise ValueError("Play the CPG to touch it: a press is timed by its running oscillators")
        done = self.protocol.press(sensor, clock_s) if kind == "press" else self.protocol.release(sensor, clock_s)
        return None if done is None else self._edit(done)

    def poll(self, clock_s: float) -> TouchEdit | None:
        done = self.protocol.poll(clock_s)
        return None if done is None else self._edit(done)

    def _edit(self, done: CompletedTouch) -> TouchEdit:
        motion, description = self.protocol.apply(done)
        return TouchEdit(description, motion, done)

    def replay_touch(self, sensor: str, phase_advance: float, second_tap_advance: float | None,
                     posture: np.ndarray, clock_phase: float, z: np.ndarray) -> TouchEdit:
        """A logged touch done again from what was logged at its push (session replay)."""
        network = CpgState(self.motion)
        network.clock_phase = float(clock_phase)
        network.z = np.asarray(z, dtype=complex).copy()
        touch = CpgTouch(sensor, phase_advance, second_tap_advance, network)
        return self._edit(CompletedTouch(touch, np.asarray(posture, float)))

    # -- what the server and the files read ------------------------------------------------------

    def readout(self, t: float) -> str:
        return f"phase {t:6.3f} s / period {self.motion.period_s:.3f} s"

    def still_copy(self) -> CpgMotion:
        return self.motion  # immutable: edits replace it

    @staticmethod
    def json_of(motion: CpgMotion, digits: int | None = None) -> dict:
        return cpg_document(motion, digits)

    @staticmethod
    def named_for(motion: CpgMotion, robot_name: str) -> CpgMotion:
        return dataclasses.replace(motion, robot=robot_name)

    @staticmethod
    def same_motion(a: CpgMotion, b: CpgMotion, atol: float) -> bool:
        if (a.joint_names, a.start) != (b.joint_names, b.start):
            return False
        if abs(a.base_frequency - b.base_frequency) > atol or abs(a.speed - b.speed) > 1e-9:
            return False
        table = np.array([[o.offset, o.amplitude, o.phase, o.multiple] for o in a.oscillators])
        other = np.array([[o.offset, o.amplitude, o.phase, o.multiple] for o in b.oscillators])
        return bool(np.allclose(table, other, rtol=0.0, atol=atol))

    def describe(self) -> tuple[str, int]:
        return self.kind, len(self.motion.oscillators)


