"""The server's one way to the editor and its robot session.  Qt-free.

Every call that changes something (a move, the power, an edit) runs on the editor's thread
through ``Editor.calls`` (drained by ``Editor.tick``: the window's timer, or the headless server's
editor thread); reading the robot's latest state is safe from any thread (backends lock it).  Every
move goes through the session's SafetyLayer: clamped, speed limited, soft start, non-finite input
refused, paths checked for self-collision.

The emergency stop and the watchdog never wait for the editor's thread, which may be busy: both
act on the safety layer from the server's loop (backends lock their commands), and the session's
own stop follows on the editor's thread, holding the robot again after any command that was on
its way there.
"""

from __future__ import annotations

import asyncio
import contextvars
import re
import threading
import time
from dataclasses import dataclass

import numpy as np

from app.core.editor import Editor
from app.server.parsing import CommandError, NotSupported, integer
from robot.backend import RobotState
from robot.errors import UnsafeCommand

SETTLE_S = 0.005  # a move's reply waits for its duration plus this


@dataclass
class EditorTime:
    """How long one command held the editor's thread (s)."""

    seconds: float = 0.0


EDITOR_TIME: contextvars.ContextVar[EditorTime] = contextvars.ContextVar("editor_time")


_CONTROL = re.compile(r"[\x00-\x1f\x7f]")


def printable(text: str, limit: int | None = None) -> str:
    """``text`` as one line of printable ASCII: control codes (escape sequences included) become
    ``?``, ``;`` a comma, and it is cut to ``limit`` characters (with ``...``) when given."""
    text = _CONTROL.sub("?", " ".join(text.replace(";", ",").split()))
    text = text.encode("ascii", "replace").decode()
    return text if limit is None or len(text) <= limit else text[:limit] + "..."


def reply(*words: object) -> bytes:
    """One reply line: numbers formatted as the serial protocol does, text made printable ASCII."""
    from robot.serial import ascii_protocol as ap

    return ap.encode(*(printable(w) if isinstance(w, str) else w for w in words))


def error(exc: BaseException | str) -> bytes:
    return reply("E", str(exc) or type(exc).__name__)


class RobotLink:
    def __init__(self, editor: Editor):
        self.editor = editor
        self.robot = editor.robot
        self.session = editor.robot_session
        self.moves = 0  # moves under way that answer when done (the watchdog watches them)

    async def call(self, function, *args):
        """``function(*args)`` on the editor's thread; its result (or the exception it raised).
        The time it held the editor's thread is added to the command's EditorTime, if any."""
        spent = EDITOR_TIME.get(None)

        def timed():
            start = time.perf_counter()
            try:
                return function(*args)
            finally:
                if spent is not None:
                    spent.seconds += time.perf_counter() - start
        future = self.editor.calls.submit(timed)
        if future.done():
            return future.result()
        return await asyncio.wrap_future(future)

    # -- the robot ---------------------------------------------------------------------------

    def safety(self):
        safety = self.session.safety
        if safety is None:
            raise CommandError("no robot connected (ZED CONNECT <backend>)")
        return safety

    @property
    def backend_name(self) -> str:
        safety = self.session.safety
        return "no robot" if safety is None else safety.name

    def require(self, capability: str):
        """The backend, or NotSupported when it lacks ``capability``."""
        safety = self.safety()
        if capability not in safety.capabilities:
            raise NotSupported(safety.name)
        return safety.backend

    def state(self) -> RobotState:
        return self.safety().latest_state()

    def joint(self, word: str, allow_all: bool = True) -> int:
        """A joint by index or name; -1 (all) when allowed."""
        names = self.robot.joint_index
        if word in names:
            return names[word]
        try:
            index = integer((word,), 0, "joint")
        except CommandError:
            raise CommandError(f"joint {word[:40]!r}: expected 0 .. {self.robot.n_joints - 1}, -1 (all) "
                               f"or a name ({', '.join(self.robot.joint_names[:3])}, ...)") from None
        if not (0 <= index < self.robot.n_joints or (allow_all and index == -1)):
            raise CommandError(f"joint {index}: expected 0 .. {self.robot.n_joints - 1}"
                               + (" or -1 (all)" if allow_all else ""))
        return index

    def last_target(self) -> np.ndarray:
        """What the robot was last told to reach (its measured posture before any command)."""
        safety = self.safety()
        if safety.last_command is not None:
            return safety.last_command[0].copy()
        return np.asarray(safety.latest_state().posture, float).copy()

    def emergency_stop(self, reason: str) -> bool:
        """Stop the robot now, from any thread (torque held, or limp); False without a robot.
        The session's stop (its reactive player, its listeners, a connection under way cancelled)
        follows on the editor's thread."""
        safety = self.session.safety
        if safety is not None and threading.get_ident() != self.editor.calls.owner:
            safety.emergency_stop(reason)
        self.editor.calls.submit(lambda: self.session.emergency_stop(reason))
        return safety is not None

    def watchdog(self) -> bool:
        """The safety layer's watchdog, from any thread, while the server moves the robot: False
        once the robot is stopped.  The time a simulation is paused does not count (``check``)."""
        safety = self.session.safety
        if safety is None:
            return True
        paused = "physics" in safety.capabilities and bool(getattr(safety.backend, "paused", False))
        return safety.check(watching=not paused)

    def _command(self, posture: np.ndarray, duration_s: float) -> tuple[np.ndarray, float, frozenset]:
        safety = self.safety()
        try:
            sent = safety.command(posture, duration_s)
        except UnsafeCommand as exc:
            raise CommandError(str(exc)) from None
        if sent and safety.stopped:  # a stop from the server's loop came just after: its hold followed this
            sent = False
        if not sent:
            raise CommandError(f"the robot is stopped ({safety.stop_reason}): ZMO RESUME first")
        target, duration = safety.last_command
        return target, duration, safety.last_collision

    async def command(self, posture: np.ndarray, duration_s: float) -> tuple[np.ndarray, float, frozenset]:
        """Send a move through the safety layer; (target sent, its duration, colliding parts)."""
        return await self.call(self._command, np.asarray(posture, float), float(duration_s))

    async def move(self, posture: np.ndarray, duration_s: float) -> tuple[np.ndarray, frozenset]:
        """A move that answers when it is done; cancelled (the client went, or ``K``), it holds
        the robot where it is, through the safety layer."""
        target, duration, collision = await self.command(posture, duration_s)
        self.moves += 1
        try:
            await asyncio.sleep(duration + SETTLE_S)
        except asyncio.CancelledError:
            self.hold()
            raise
        finally:
            self.moves -= 1
        return target, collision

    def hold(self) -> None:
        """Stop moving: the measured posture becomes the target (on the editor's thread, not waited for)."""
        def stop() -> None:
            safety = self.session.safety
            if safety is not None and not safety.stopped:
                safety.command(safety.latest_state().posture, 0.0)
        self.editor.calls.submit(stop)

    def collision_words(self, parts: frozenset) -> list[str]:
        if not parts:
            return []
        return ["collision", *(self.robot.parts[k].name for k in sorted(parts))]
