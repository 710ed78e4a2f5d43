"""Sessions: every step of an editing session as JSONL (one event per line, flushed as it happens),
and its replay through the same editor core.  Qt-free.

What a touch was and what it did (intensities, cursor, context, change) is written with every digit
(JSON numbers round-trip exactly), so its replay gives the very same answers.

A killed process leaves a readable file up to its last complete line.  A session log that cannot
be written (a full disk, a vanished folder) turns itself off with one warning: editing goes on.
Format: docs/sessions.md.
"""

from __future__ import annotations

import contextlib
import json
import math
import re
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

import numpy as np

from app.core.document import TouchEdit
from app.core.documents import document_of, parse_document, same_motion
from app.core.editor import Editor
from app.core.teaching import LoadedUser
from interpret.methods import METHODS
from interpret.taught_example import Example, magnitude_problem
from robot.errors import InputError
from robot.formats.file_fields import checked_text, shown
from robot.formats.regular_files import open_regular
from robot.model import RobotModel, bundled_robots
from robot.touch import TouchPattern

FORMAT_NAME = "touchmotion.session"
VERSION = 1
OLDEST_METHOD = "kernel"  # sessions written before the header named the method used the thesis kernel
MAX_LINE_CHARS = 10_000_000
LONGEST_INTEGER_DIGITS = sys.get_int_max_str_digits() or sys.int_info.default_max_str_digits


def _named(robot: RobotModel, values: np.ndarray) -> dict[str, float]:
    return {robot.sensors[k].name: float(values[k]) for k in np.flatnonzero(values > 0)}


class SessionRecorder:
    """Writes the events of an Editor to ``path``.  ``on_failure(message)`` is told once when the
    log cannot be written any more (it is then off)."""

    def __init__(self, path: Path, editor: Editor, on_failure: Callable[[str], object] | None = None):
        self.path = Path(path)
        self.editor = editor
        self.robot = editor.robot
        self.on_failure = on_failure or (lambda message: None)
        self.failed: str | None = None
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file: IO[str] = open(self.path, "a", encoding="utf-8")  # noqa: SIM115 - held open, closed in close()
        self._seq = 0
        self.write("header", format=FORMAT_NAME, version=VERSION, robot=self.robot.name,
                   user=editor.teaching.user, method=editor.teaching.method, motion_name=editor.motion.name,
                   motion=document_of(editor.motion), started=time.time(),
                   software="touchmotion 0.1.0")
        state, teaching = editor.state, editor.teaching
        self._connections = [
            (state.touch_event, self._on_touch_event),
            (editor.touch_applied, self._on_touch_applied),
            (editor.edited, self._on_edited),
            (editor.playing_changed, self._on_playing),
            (teaching.mode_changed, self._on_mode),
            (teaching.taught, self._on_taught),
            (teaching.alternative_shown, self._on_alternative),
            (teaching.user_changed, self._on_user),
            (editor.robot_session.connection_changed, self._on_backend),
            (editor.robot_session.stopped, self._on_stop),
            (editor.document_touched, self._on_document_touch),
        ]
        for event, callback in self._connections:
            event.connect(callback)

    @property
    def active(self) -> bool:
        return not self._file.closed

    def write(self, kind: str, **fields) -> None:
        if self._file.closed:
            return
        self._seq += 1
        line = json.dumps({"i": self._seq, "type": kind, "wall_s": round(time.time(), 3), **fields})
        try:
            self._file.write(line + "\n")
            self._file.flush()
        except OSError as exc:
            self._fail(exc)

    def _fail(self, exc: OSError) -> None:
        self.failed = f"{self.path}: {exc.strerror or exc}"
        with contextlib.suppress(OSError):  # it could not take its last line either; what was flushed is kept
            self._file.close()
        self.on_failure(f"Session log off: {self.failed}")

    def close(self) -> None:
        if not self._file.closed:
            self.write("end", motion=document_of(self.editor.motion))
            if not self._file.closed:
                try:
                    self._file.close()
                except OSError as exc:
                    self._fail(exc)
        for event, callback in self._connections:
            event.disconnect(callback)
        self._connections = []

    def _on_touch_event(self, kind: str, sensors: list[int], t: float) -> None:
        self.write(kind, t=round(t, 4), sensors=[self.robot.sensors[k].name for k in sensors])

    def _on_touch_applied(self, pattern: TouchPattern, delta: np.ndarray, context: np.ndarray) -> None:
        self.write("touch", cursor_s=float(self.editor.cursor_s),
                   intensities=_named(self.robot, pattern.intensities),
                   started_s=round(pattern.started_s, 4), ended_s=round(pattern.ended_s, 4),
                   context=np.asarray(context, float).tolist(), delta=np.asarray(delta, float).tolist())

    def _on_edited(self, label: str, cause: str) -> None:
        """Edits other than touches and teaching are logged as the motion they produced (replay
        does them again); touches and teaching are re-done by the replayed core itself.  The edit
        path reports only real changes, so each is logged (an undo back to an earlier logged motion
        too), serialised once."""
        if cause in ("touch", "teach"):
            return
        self.write("motion", cause=cause, label=label, motion=document_of(self.editor.motion))

    def _on_document_touch(self, edit: TouchEdit) -> None:
        """A CPG touch as the protocol read it, with what its push saw (posture, network), so that
        its replay applies the very same change; and the motion it made."""
        done, description = edit.touch, edit.label
        touch, network = done.touch, done.touch.push_state
        self.write("cpg_touch", sensor=touch.sensor, phase_advance=touch.phase_advance,
                   second_tap_advance=touch.second_tap_advance, posture=np.asarray(done.posture, float).tolist(),
                   clock_phase=network.clock_phase, z=[[v.real, v.imag] for v in network.z.tolist()],
                   description=description, motion=document_of(self.editor.motion))

    def _on_playing(self, playing: bool) -> None:
        self.write("play" if playing else "pause", cursor_s=round(self.editor.cursor_s, 4))

    def _on_mode(self, on: bool) -> None:
        self.write("mode", provision=bool(on))

    def _on_taught(self, example: Example) -> None:
        self.write("taught", touch=_named(self.robot, example.touch), context=example.context.tolist(),
                   delta=example.delta.tolist(), keyframe_time_s=example.keyframe_time_s,
                   via=self.editor.teaching.via)

    def _on_alternative(self, index: int, count: int) -> None:
        self.write("alternative", index=index, of=count)

    def _on_user(self, user: str) -> None:
        self.write("user", user=user, method=self.editor.teaching.method)

    def _on_backend(self, name: str) -> None:
        self.write("backend", name=name)

    def _on_stop(self, reason: str) -> None:
        self.write("stop", reason=reason)


# -- reading --------------------------------------------------------------------------------


def read_session(path: Path) -> list[dict]:
    """The events of a session file; a truncated last line (a killed process) is dropped.
    InputError naming the line and what was expected for anything else."""
    path = Path(path)
    try:
        with open_regular(path, "r", encoding="utf-8") as f:
            lines = f.read().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(path, "file", f"cannot be read ({exc})") from None
    events = []
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        if len(line) > MAX_LINE_CHARS:
            raise InputError(path, f"line {number}", f"longer than {MAX_LINE_CHARS} characters")
        try:
            event = json.loads(line)
        except json.JSONDecodeError as exc:
            if number == len(lines):
                break  # the last line was being written when the process died
            raise InputError(path, f"line {number} column {exc.colno}", f"not valid JSON: {exc.msg}") from None
        except RecursionError:
            raise InputError(path, f"line {number}", "nested too deeply") from None
        except ValueError:  # an integer with more digits than Python converts (json raises nothing finer)
            raise InputError(path, _long_number_place(line, number),
                             f"expected a number; found one of more than {LONGEST_INTEGER_DIGITS} digits") from None
        if not isinstance(event, dict):
            raise InputError(path, f"line {number}", f"expected a JSON object, found {type(event).__name__}")
        if not isinstance(event.get("type"), str):
            raise InputError(path, f"line {number}", "expected a \"type\" string")
        for name in ("i", "wall_s"):
            if name in event:
                _number(path, f"line {number}: {name}", event[name], "a sequence number or a time")
        event["_line"] = number
        events.append(event)
    if not events or events[0].get("type") != "header" or events[0].get("format") != FORMAT_NAME:
        raise InputError(path, "line 1", f"expected a {FORMAT_NAME} header")
    header = events[0]
    version = header.get("version", 1)
    if isinstance(version, bool) or not isinstance(version, int):
        raise InputError(path, "line 1: version", f"expected a whole number, found {version!r}")
    if version > VERSION:
        raise InputError(path, "line 1: version", f"version {version} is newer than this program reads ({VERSION})")
    if not isinstance(header.get("robot"), str):
        raise InputError(path, "line 1: robot", f"expected the robot's name, found {shown(header.get('robot'))}")
    for name in ("user", "motion_name"):
        if header.get(name) is not None:
            checked_text(header[name], path, f"line 1: {name}", "a name (text)")
    if not isinstance(header.get("motion"), dict):
        raise InputError(path, "line 1: motion", "expected the motion at the start, as a JSON object")
    return events


def _long_number_place(line: str, number: int) -> str:
    """Where on ``line`` (line ``number`` of the file) the first integer too long to convert
    is, with the field it is the value of when it is one."""
    found = re.search(rf"\d{{{LONGEST_INTEGER_DIGITS + 1},}}", line)
    if found is None:
        return f"line {number}"
    field = re.search(r'"((?:[^"\\]|\\.)*)"\s*:\s*-?$', line[:found.start()])
    place = f"line {number} column {found.start() + 1}"
    return f"{place}: {field.group(1)}" if field else place


def robot_name(value, path: Path, where: str) -> str:
    """The robot a file names (a session's header, a meaning database's row): a bundled robot's
    name, and nothing else.  A file never names a path to follow (``../../etc``, ``/dev``): a
    robot of one's own is given on the command line (``--robot FOLDER``), and must then bear the
    name the file gives.  InputError naming ``where`` otherwise."""
    bundled = bundled_robots()
    if not isinstance(value, str) or not value:
        raise InputError(path, where, f"expected the robot's name (bundled: {', '.join(bundled)}), "
                                      f"found {shown(value)}")
    if value not in bundled:
        kind = "a path" if any(mark in value for mark in ("/", "\\", "\0")) or value.startswith(".") else "a name"
        raise InputError(path, where, f"{shown(value)} is {kind}, not a bundled robot ({', '.join(bundled)}); "
                                      "give --robot with the robot's folder to use a robot of your own")
    return value


def _number(path: Path, where: str, value, name: str) -> float:
    try:
        number = float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else math.nan
    except OverflowError:  # an integer beyond the float range
        number = math.inf
    if not math.isfinite(number):
        raise InputError(path, where, f"{name}: expected a finite number, found {value!r:.40}")
    return number


def _vector(robot: RobotModel, named, path: Path, where: str) -> np.ndarray:
    if not isinstance(named, dict):
        raise InputError(path, where, "expected {sensor name: intensity}")
    out = np.zeros(robot.n_sensors)
    for name, value in named.items():
        if name not in robot.sensor_index:
            raise InputError(path, where, f"{name!r} is not a sensor of {robot.name}")
        value = _number(path, where, value, name)
        if not 0.0 <= value <= 1.0:
            raise InputError(path, where, f"{name}: expected an intensity from 0 to 1, found {value!r}")
        out[robot.sensor_index[name]] = value
    return out


def _array(value, length: int, path: Path, where: str, name: str) -> np.ndarray:
    array = _floats(value)
    if array is None or array.shape != (length,) or not np.all(np.isfinite(array)):
        raise InputError(path, where, f"{name}: expected {length} finite numbers")
    return array


def _floats(value) -> np.ndarray | None:
    """``value`` as an array of floats; None when it is not numbers (text, an integer beyond the
    float range, ragged lists)."""
    if not isinstance(value, list):
        return None
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        return None


def _motion(robot: RobotModel, doc, path: Path, where: str):
    """The motion of an event, or InputError naming the session file, the event's line and the
    field inside the motion (``line 3 (motion): motion: keyframes[0].time_s``)."""
    try:
        return parse_document(robot, doc, path, where)
    except InputError as exc:
        if exc.where == where:
            raise
        raise InputError(path, f"{where}: {exc.where}", exc.expected) from None


def _cpg_touch(robot: RobotModel, event: dict, path: Path, where: str) -> tuple:
    """(sensor, phase advance, second tap's or None, posture at the push, clock phase, z) of a
    logged CPG touch."""
    sensor = event["sensor"]
    if sensor not in robot.sensor_index:
        raise InputError(path, where, f"sensor {sensor!r} is not a sensor of {robot.name}")
    second = event.get("second_tap_advance")
    advance = _number(path, where, event["phase_advance"], "phase_advance")
    second = None if second is None else _number(path, where, second, "second_tap_advance")
    posture = _array(event["posture"], robot.n_joints, path, where, "posture")
    z = _floats(event["z"])
    if z is None or z.shape != (robot.n_joints, 2) or not np.all(np.isfinite(z)):
        raise InputError(path, where, f"z: expected {robot.n_joints} [real, imaginary] pairs")
    return (sensor, advance, second, posture, _number(path, where, event["clock_phase"], "clock_phase"),
            z[:, 0] + 1j * z[:, 1])


@dataclass
class ReplayResult:
    events: int = 0
    touches: int = 0
    examples: list[Example] = field(default_factory=list)
    recorded_examples: int = 0
    keyframes: int = 0
    motion_matches: bool = False
    examples_match: bool = False
    mismatches: list[str] = field(default_factory=list)

    @property
    def matches_recording(self) -> bool:
        return self.motion_matches and self.examples_match

    def as_dict(self) -> dict:
        return {"events": self.events, "touches": self.touches, "examples": len(self.examples),
                "keyframes": self.keyframes, "matches_recording": self.matches_recording,
                "mismatches": self.mismatches[:5]}


class Replayer:
    """Feeds a session's events to an Editor's public API, one at a time (``step``), so a window
    can replay it at any speed; headless, ``run`` does them all.  The user's meanings start empty,
    as they did when the session was recorded (the session holds all it taught)."""

    def __init__(self, events: list[dict], robot: RobotModel, path: Path = Path("session"),
                 editor: Editor | None = None):
        """``editor``: replay into this editor (a window's) instead of a new one."""
        self.events, self.robot, self.path = events, robot, path
        header = events[0]
        if header.get("robot") != robot.name:
            raise InputError(path, "line 1: robot", f"the session is for {header.get('robot')!r}, not {robot.name!r}")
        motion = _motion(robot, header["motion"], path, "line 1: motion")
        method = header.get("method", OLDEST_METHOD)
        if not isinstance(method, str) or method not in METHODS:
            raise InputError(path, "line 1: method", f"expected one of {', '.join(METHODS)}, found {method!r}")
        if editor is None:
            editor = Editor(robot, None, str(header.get("user") or "replay"), method=method)
        self.editor = editor
        editor.teaching.use_user(LoadedUser(editor.teaching.user, method, editor.teaching.make_interpreter(method),
                                            []))  # a new, empty interpreter, as when it was recorded
        self.editor.restore_document(motion)
        self.editor.history.clear()
        self.result = ReplayResult(events=len(events))
        self.editor.teaching.taught.connect(self.result.examples.append)
        self.index = 1
        self.final_doc = header["motion"]
        self.final_where = "line 1: motion"  # where final_doc was read
        self.recorded: list[tuple[np.ndarray, np.ndarray]] = []  # (touch, delta) of each taught event
        self.activated: list[int] = []  # per touch: taught instructions it activated (weight > 0)
        self.taught_flags: list[bool] = []  # per touch: it was followed by teaching
        self.postures: list[np.ndarray] = []  # the keyframe postures the touches produced

    @property
    def state(self):
        return self.editor.state

    @property
    def interpreter(self):
        return self.editor.teaching.interpreter

    @property
    def done(self) -> bool:
        return self.index >= len(self.events)

    def step(self) -> dict | None:
        """Replay the next event; InputError naming its line when it is damaged."""
        if self.done:
            return None
        event = self.events[self.index]
        self.index += 1
        where = f"line {event.get('_line', self.index)} ({event.get('type')})"
        try:
            self._replay(event, where)
        except (KeyError, TypeError, IndexError) as exc:
            raise InputError(self.path, where, f"missing or malformed field ({exc})") from None
        return event

    def _replay(self, event: dict, where: str) -> None:
        kind = event.get("type")
        editor, path = self.editor, self.path
        if kind == "touch":
            editor.cursor_s = _number(path, where, event["cursor_s"], "cursor_s")
            pattern = TouchPattern(_vector(self.robot, event["intensities"], path, where),
                                   _number(path, where, event.get("started_s", 0), "started_s"),
                                   _number(path, where, event.get("ended_s", 0), "ended_s"))
            if not pattern.intensities.any():
                raise InputError(path, where, "intensities: expected at least one pressed sensor")
            context = editor.context()
            if "context" in event:
                context = _array(event["context"], len(context), path, where, "context")
                if problem := magnitude_problem(context):  # a taught example could not hold it
                    raise InputError(path, where, f"context: {problem}")
            _, weights = editor.interpreter.weights(pattern.intensities, context)
            self.activated.append(int(np.count_nonzero(weights > 0)))
            self.taught_flags.append(False)
            change = editor.apply_touch(pattern, context=context)
            self.postures.append(editor.posture())
            self.result.touches += 1
            expected = _array(event["delta"], self.robot.n_joints, path, where, "delta")
            if change is None or not np.allclose(change, expected, atol=1e-5):
                self.result.mismatches.append(f"{where}: the touch was interpreted differently")
        elif kind == "cpg_touch":
            try:
                editor.replay_document_touch(*_cpg_touch(self.robot, event, path, where))
            except ValueError as exc:  # e.g. a CPG touch logged while the document is a keyframe motion
                raise InputError(path, where, str(exc)) from None
            self.result.touches += 1
            if not same_motion(editor.motion, _motion(self.robot, event["motion"], path, f"{where}: motion")):
                self.result.mismatches.append(f"{where}: the CPG touch changed the motion differently")
        elif kind == "mode":
            if event["provision"]:
                editor.pedal_down()
            else:
                editor.pedal_up()
        elif kind == "alternative":  # the next alternative meaning shown (the interpreter offers it again)
            editor.next_alternative()
        elif kind == "motion":
            if event.get("cause", "edit") not in ("touch", "teach"):  # the user's own change: do it again
                editor.replay_motion(_motion(self.robot, event["motion"], path, f"{where}: motion"))
        elif kind == "taught":  # what it taught, read now so that a damaged one names its line
            self.recorded.append((_vector(self.robot, event["touch"], path, where),
                                  _array(event["delta"], self.robot.n_joints, path, where, "delta")))
            if self.taught_flags:
                self.taught_flags[-1] = True
            if event.get("via") == "remember":  # taught with Remember, not the pedal
                editor.remember()
        elif kind == "user" and event.get("method") in METHODS and event.get("method") != editor.teaching.method:
            editor.set_method(event["method"])  # the same examples, interpreted another way from here on
        elif kind == "end":
            self.final_doc, self.final_where = event["motion"], f"{where}: motion"

    def close(self) -> None:
        """Stop listening to the editor (before another replay into the same editor)."""
        self.editor.teaching.taught.disconnect(self.result.examples.append)

    def run(self) -> ReplayResult:
        while not self.done:
            self.step()
        return self.finish()

    def finish(self) -> ReplayResult:
        result = self.result
        expected = _motion(self.robot, self.final_doc, self.path, self.final_where)
        motion = self.editor.motion
        document = self.editor.document
        result.keyframes = len(document.motion.keyframes) if document.has_keyframes else 0
        result.motion_matches = same_motion(motion, expected)
        if not result.motion_matches:
            result.mismatches.append("the final motion differs from the recording")
        result.recorded_examples = len(self.recorded)
        result.examples_match = len(self.recorded) == len(result.examples) and all(
            np.allclose(touch, ex.touch, atol=1e-5) and np.allclose(delta, ex.delta, atol=1e-5)
            for (touch, delta), ex in zip(self.recorded, result.examples, strict=False))
        if not result.examples_match:
            result.mismatches.append(f"{len(result.examples)} examples taught, {len(self.recorded)} recorded")
        return result
