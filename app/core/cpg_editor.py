"""The CPG side of the editor core (``Editor.cpg``): the running network, touches read by the
thesis's protocol, and the slider view's parameter edits, each one undo step through
``Editor.edit``.  Qt-free.

Events:
    touched(done, description)   a CPG touch was read and applied (``cpg_editing.CompletedTouch``;
                                 the description names the change, as the undo step does)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Protocol

import numpy as np

from app.core.cpg_editing import CompletedTouch, CpgRun, CpgTouchProtocol
from robot.cpg import CpgMotion, CpgState
from robot.cpg_touch import CpgTouch
from robot.events import Event

if TYPE_CHECKING:
    from app.core.robot_session import RobotSession
    from app.core.state import EditorState
    from app.core.teaching import Teaching
    from robot.model import RobotModel

OSCILLATOR_FIELDS = ("offset", "amplitude", "phase", "multiple")


class CpgHost(Protocol):
    """What the CPG side needs of the editor that holds it (``Editor``): its state, robot and
    robot session, whether it is teaching, its events, and its one way to make an undo step."""

    state: EditorState
    robot: RobotModel
    robot_session: RobotSession
    teaching: Teaching
    edited: Event
    message: Event

    def edit(self, label: str, change: Callable[[], object], cause: str = "edit") -> object: ...


class CpgEditor:
    def __init__(self, editor: CpgHost):
        self.editor = editor
        self.state = state = editor.state
        self.robot = editor.robot
        self.run = CpgRun(editor.robot, editor.robot_session.collisions)
        self.protocol = CpgTouchProtocol(editor.robot, self.run, self.motion, state.displayed_posture)
        self.touched = Event()
        state.touch_event.connect(self._on_touch_event)
        editor.edited.connect(self._on_edited)

    @property
    def active(self) -> bool:
        """The document is a CPG motion."""
        return self.state.is_cpg

    def motion(self) -> CpgMotion:
        if not self.state.is_cpg:
            raise ValueError("The motion is a keyframe motion: oscillators belong to a CPG motion "
                             "(File → New CPG motion, or open a .cpg.json file)")
        return self.state.motion

    @property
    def would_collide(self) -> frozenset[int]:
        """The parts the network's output would make collide (drawn red); empty when free."""
        return self.run.would_collide if self.active else frozenset()

    # -- the running network (told the time by Editor.tick) ----------------------------------------

    def play(self, now_s: float) -> None:
        """Run the network from where it was; its (collision-checked) posture is on show at once."""
        motion = self.motion()
        self.run.start(motion, now_s, self.state.displayed_posture())
        self.state.show_running(self.run.commanded, self.run.cursor_s(motion))

    def pause(self) -> None:
        """The network stops where it is (shown there); a touch under way is dropped."""
        self.run.pause()
        self.protocol.clear()

    def reset(self) -> None:
        """A new document, or Stop: the network rests and no touch is under way."""
        self.run.reset()
        self.protocol.clear()

    def advance(self, now_s: float) -> None:
        """Step the running network to ``now_s`` and show (and so command) its posture."""
        if self.active and self.run.advance(self.state.motion, now_s):
            self.state.show_running(self.run.commanded, self.run.cursor_s(self.state.motion))

    def tick(self, now_s: float) -> None:
        self.advance(now_s)
        if self.active:
            done = self.protocol.poll(now_s)
            if done is not None:
                self.apply(done)

    def _on_edited(self, label: str, cause: str) -> None:
        """A paused network shows the edited motion at the cursor's phase (a running one moves there)."""
        if self.active and not self.run.running and self.state.running is not None:
            self.state.set_cursor(self.state.cursor_s)

    # -- touches -------------------------------------------------------------------------------

    def _on_touch_event(self, kind: str, sensors: list[int], t: float) -> None:
        if not self.active or self.editor.teaching.active:
            return
        self.advance(t)  # the phases at the very time of the press or release
        if kind == "press" and not self.protocol.ready:
            self.editor.message.emit("Play the CPG to touch it: a press is timed by its running oscillators")
            return
        for sensor in sensors:
            done = self.protocol.press(sensor, t) if kind == "press" else self.protocol.release(sensor, t)
            if done is not None:
                self.apply(done)

    def apply(self, done: CompletedTouch) -> str:
        """Apply a completed touch as one undo step named by its description; returns that."""
        motion, description = self.protocol.apply(done)
        self.editor.edit(description, lambda: self.state.set_cpg(motion), cause="touch")
        self.touched.emit(done, description)
        self.editor.message.emit(description)
        return description

    def replay_touch(self, sensor: str, phase_advance: float, second_tap_advance: float | None,
                     posture: np.ndarray, clock_phase: float, z: np.ndarray) -> str:
        """A logged touch done again from what was logged at its push (session replay)."""
        network = CpgState(self.motion())
        network.clock_phase = float(clock_phase)
        network.z = np.asarray(z, dtype=complex).copy()
        touch = CpgTouch(sensor, phase_advance, second_tap_advance, network)
        return self.apply(CompletedTouch(touch, np.asarray(posture, float)))

    # -- the slider view: parameters set by hand ------------------------------------------------

    def set_oscillator(self, joint: str | int, **changes) -> None:
        """Set oscillator parameters of one joint (offset rad, amplitude mu, phase rad, multiple):
        one undo step; a value out of range is told, nothing changes."""
        index = self.robot.joint_number(joint)
        unknown = [key for key in changes if key not in OSCILLATOR_FIELDS]
        if unknown:
            raise ValueError(f"{unknown[0]!r}: expected one of {', '.join(OSCILLATOR_FIELDS)}")
        name = self.robot.joint_names[index]
        self.editor.edit(f"Set {name} {', '.join(changes)}",
                         lambda: self.state.set_cpg(self.motion().with_oscillator(index, **changes)))

    def set_base_frequency(self, rad_s: float) -> None:
        self.editor.edit(f"Base frequency {float(rad_s):.3f} rad/s",
                         lambda: self.state.set_cpg(self.motion().with_base_frequency(float(rad_s))))
