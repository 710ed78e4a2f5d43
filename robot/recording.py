"""Recording: the robot's state over time while a motion played on a backend (thesis Fig. 3.7),
to watch on the model afterwards (pause, slow play, scrub) and touch at a chosen time.  Qt-free.

Saved as JSON next to the motion (``walk.json`` -> ``walk.run.json``), written atomically; the run
of a bundled motion (under ``resources/``, which is the program's, tracked in git) or of a motion in
a folder the user cannot write goes to the user's data folder instead (``user_runs_dir``).  A run
file is at most ``MAX_RUN_BYTES`` (about 25 minutes at 60 samples a second on a 22-joint robot):
a larger one is refused, by its size before anything is read, and a longer run is not written.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from robot.backend import RobotState
from robot.errors import InputError
from robot.formats.atomic import write_atomic
from robot.formats.regular_files import open_regular

FORMAT_NAME = "touchmotion.recording"
MAX_RUN_BYTES = 32 * 1024 * 1024  # about 90k samples of a 22-joint robot (366 bytes each)


@dataclass
class Recording:
    joint_names: list[str]
    times: list[float] = field(default_factory=list)
    postures: list[np.ndarray] = field(default_factory=list)
    base_qpos: list[np.ndarray] = field(default_factory=list)
    com: list[np.ndarray] = field(default_factory=list)
    com_velocity: list[np.ndarray] = field(default_factory=list)
    backend: str = ""
    period_s: float = 0.0  # the looping motion's period (0: not looping)
    orientation: list[np.ndarray] = field(default_factory=list)  # (inclination, heading) rad per sample

    def __len__(self) -> int:
        return len(self.times)

    @property
    def duration_s(self) -> float:
        return self.times[-1] - self.times[0] if self.times else 0.0

    def append(self, motion_time_s: float, state: RobotState) -> None:
        """Add a state observed at ``motion_time_s`` of the motion (times must not go back)."""
        if self.times and motion_time_s < self.times[-1]:
            motion_time_s = self.times[-1]
        self.times.append(float(motion_time_s))
        self.postures.append(np.asarray(state.posture, float).copy())
        self.base_qpos.append(np.zeros(7) if state.base_qpos is None else np.asarray(state.base_qpos, float).copy())
        self.com.append(np.zeros(3) if state.com is None else np.asarray(state.com, float).copy())
        self.com_velocity.append(np.zeros(3) if state.com_velocity is None else
                                 np.asarray(state.com_velocity, float).copy())
        self.orientation.append(np.asarray(state.orientation, float).reshape(2).copy())

    def orientation_at(self, motion_time_s: float) -> np.ndarray:
        """The measured (inclination, heading) at motion time ``motion_time_s`` (zeros if not recorded)."""
        if len(self.orientation) != len(self.times) or not self.times:
            return np.zeros(2)
        return self.orientation[self.index_at(self.run_time(motion_time_s))].copy()

    def index_at(self, t: float) -> int:
        """The sample at or just before run time ``t`` (times are unwrapped: they keep growing
        over the cycles of a looping motion)."""
        if not self.times:
            raise ValueError("the recording is empty")
        return max(0, int(np.searchsorted(np.asarray(self.times), t, side="right")) - 1)

    def run_time(self, motion_time_s: float) -> float:
        """The run time to show for a motion time: in a looping motion, the same phase of the last
        recorded cycle that reached it."""
        if self.period_s <= 0 or not self.times:
            return motion_time_s
        last = self.times[-1]
        cycles = math.floor((last - motion_time_s) / self.period_s)
        return motion_time_s + max(0, cycles) * self.period_s

    def sample(self, motion_time_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(posture, base qpos, CoM, CoM velocity) at motion time ``motion_time_s``."""
        k = self.index_at(self.run_time(motion_time_s))
        return self.postures[k], self.base_qpos[k], self.com[k], self.com_velocity[k]

    def save(self, path: str | Path, max_bytes: int = MAX_RUN_BYTES) -> None:
        """Write the run to ``path`` atomically; InputError naming the file and the cap (nothing
        written) when it would be larger than ``max_bytes``; OSError when it cannot be written."""
        fields = [("format", json.dumps(FORMAT_NAME)), ("version", "1"), ("backend", json.dumps(self.backend)),
                  ("joints", json.dumps(self.joint_names)), ("period_s", json.dumps(self.period_s)),
                  ("times", _list_text([round(t, 4) for t in self.times]))]
        fields += [(key, _rows_text(getattr(self, key)))
                   for key in ("postures", "base_qpos", "com", "com_velocity", "orientation")]
        text = "{" + ", ".join(f"{json.dumps(key)}: {value}" for key, value in fields) + "}\n"  # as json.dumps
        if len(text) > max_bytes:  # ASCII: one byte a character
            raise InputError(path, "file", f"{len(text)} bytes, larger than the {max_bytes} bytes a recorded run "
                             "may have: not saved")
        Path(path).parent.mkdir(parents=True, exist_ok=True)  # the user's runs folder, on the first run
        write_atomic(Path(path), text)

    @classmethod
    def load(cls, path: str | Path, joint_names: list[str] | None = None,
             max_bytes: int = MAX_RUN_BYTES) -> Recording:
        """The run in ``path``; InputError naming the file and what is wrong with it, or the cap
        when it is larger than ``max_bytes`` (nothing read then)."""
        path = Path(path)
        try:
            with open_regular(path, "rb") as f:
                size = os.fstat(f.fileno()).st_size
                data = f.read(max_bytes + 1) if size <= max_bytes else b""
            if size > max_bytes or len(data) > max_bytes:  # (or it grew while read)
                raise InputError(path, "file", f"{max(size, len(data))} bytes, larger than the {max_bytes} bytes "
                                 "a recorded run may have: not loaded")
            doc = _decode_document(data.decode("utf-8"))
        except (OSError, UnicodeDecodeError) as exc:
            raise InputError(path, "file", f"cannot be read ({exc})") from None
        except json.JSONDecodeError as exc:
            raise InputError(path, f"line {exc.lineno} column {exc.colno}", f"not valid JSON: {exc.msg}") from None
        if not isinstance(doc, dict) or doc.get("format") != FORMAT_NAME:
            raise InputError(path, "format", f"expected {FORMAT_NAME!r}")
        if doc.get("version", 1) > 1:
            raise InputError(path, "version", f"version {doc.get('version')} is newer than this program reads (1)")
        joints = doc.get("joints", [])
        if joint_names is not None and joints != list(joint_names):
            raise InputError(path, "joints", "the recording was made for other joints")
        times = doc.get("times", [])
        arrays = {}
        for key, width in (("postures", len(joints)), ("base_qpos", 7), ("com", 3), ("com_velocity", 3)):
            values = _rows_array(doc.get(key, []))
            if values is None or values.shape != (len(times), width) or not np.all(np.isfinite(values)):
                raise InputError(path, key, f"expected {len(times)} rows of {width} finite numbers")
            arrays[key] = list(values)
        orientation = _rows_array(doc.get("orientation", []))
        if orientation is None:
            raise InputError(path, "orientation", f"expected {len(times)} rows of 2 finite numbers")
        if orientation.size and (orientation.shape != (len(times), 2) or not np.all(np.isfinite(orientation))):
            raise InputError(path, "orientation", f"expected {len(times)} rows of 2 finite numbers")
        if any(not math.isfinite(t) for t in times) or any(b < a for a, b in itertools.pairwise(times)):
            raise InputError(path, "times", "expected finite, non-decreasing times")
        return cls(list(joints), [float(t) for t in times], arrays["postures"], arrays["base_qpos"], arrays["com"],
                   arrays["com_velocity"], str(doc.get("backend", "")), float(doc.get("period_s", 0.0)),
                   list(orientation) if orientation.size else [])


# A run near the cap is tens of MB: read and written on a worker thread, it must not hold the
# interpreter lock in one long call (json.loads of the whole of it would, for longer than the stop
# may wait: Esc is taken on the editor's thread).  So the numbers cross in pieces of ROWS_AT_ONCE
# rows, the lock free between them; the text is exactly what json.dumps of the whole document writes.
ROWS_AT_ONCE = 500
_DECODER = json.JSONDecoder()
_SPACE = re.compile(r"[ \t\n\r]*")


def _list_text(values: list) -> str:
    """``json.dumps(values)``, a piece at a time."""
    pieces = [json.dumps(values[k:k + ROWS_AT_ONCE])[1:-1] for k in range(0, len(values), ROWS_AT_ONCE)]
    return "[" + ", ".join(pieces) + "]"


def _rows_text(rows: list[np.ndarray]) -> str:
    """``json.dumps`` of the rows rounded to 5 decimals, a piece at a time."""
    pieces = [json.dumps(np.round(np.array(rows[k:k + ROWS_AT_ONCE]), 5).tolist())[1:-1]
              for k in range(0, len(rows), ROWS_AT_ONCE)]
    return "[" + ", ".join(pieces) + "]"


def _rows_array(rows) -> np.ndarray | None:
    """Rows as the reader found them (an array, or None when they were not rows of numbers of one
    width); any other JSON value is not rows."""
    if isinstance(rows, np.ndarray):
        return rows
    if isinstance(rows, list) and not rows:
        return np.zeros((0, 0))
    return None


def _skip_space(text: str, at: int) -> int:
    return _SPACE.match(text, at).end()


def _decode_rows(text: str, at: int) -> tuple[np.ndarray | None, int]:
    """The JSON array of rows whose ``[`` is just before ``at``, a row at a time, made an array
    ROWS_AT_ONCE rows at a time (so few objects outlive a piece: the cyclic collector stays out of
    it); (the array or None when they are not rows of numbers of one width, the end)."""
    pieces: list[np.ndarray] = []
    rows: list = []
    ok = True

    def made() -> None:
        nonlocal ok
        if ok and rows:
            try:
                pieces.append(np.asarray(rows, dtype=float))
                ok = pieces[-1].ndim == 2 and pieces[-1].shape[1] == pieces[0].shape[1]
            except (TypeError, ValueError):  # ragged, or not numbers
                ok = False
        rows.clear()
    at = _skip_space(text, at)
    if text.startswith("]", at):
        return np.zeros((0, 0)), at + 1
    while True:
        row, at = _DECODER.raw_decode(text, _skip_space(text, at))
        rows.append(row)
        if len(rows) == ROWS_AT_ONCE:
            made()
        at = _skip_space(text, at)
        if text.startswith(",", at):
            at += 1
        elif text.startswith("]", at):
            made()
            return (np.concatenate(pieces) if ok else None), at + 1
        else:
            raise json.JSONDecodeError("Expecting ',' delimiter", text, at)


def _decode_document(text: str):
    """``json.loads(text)``, but an object's arrays of arrays are float arrays (None when they are
    not rows of numbers of one width), decoded a row at a time."""
    at = _skip_space(text, 0)
    if not text.startswith("{", at):
        return json.loads(text)  # not an object: not a run (told by the caller)
    doc: dict = {}
    at = _skip_space(text, at + 1)
    if text.startswith("}", at):
        end = at + 1
    else:
        while True:
            key, at = _DECODER.raw_decode(text, _skip_space(text, at))
            if not isinstance(key, str):
                raise json.JSONDecodeError("Expecting property name enclosed in double quotes", text, at)
            at = _skip_space(text, at)
            if not text.startswith(":", at):
                raise json.JSONDecodeError("Expecting ':' delimiter", text, at)
            at = _skip_space(text, at + 1)
            if text.startswith("[", at) and text.startswith("[", _skip_space(text, at + 1)):
                doc[key], at = _decode_rows(text, at + 1)
            else:
                doc[key], at = _DECODER.raw_decode(text, at)
            at = _skip_space(text, at)
            if text.startswith(",", at):
                at += 1
            elif text.startswith("}", at):
                end = at + 1
                break
            else:
                raise json.JSONDecodeError("Expecting ',' delimiter", text, at)
    if _skip_space(text, end) != len(text):
        raise json.JSONDecodeError("Extra data", text, end)
    return doc


BUNDLED_DIR = Path(__file__).resolve().parent.parent / "resources"
APP_FOLDER = Path("touchmotion", "touchmotion")  # organisation / application, as the window names them


def user_runs_dir() -> Path:
    """The user's folder for recorded runs: ``runs/`` in the application's data folder, the one Qt's
    ``QStandardPaths.AppDataLocation`` gives the window (``$XDG_DATA_HOME`` or ``~/.local/share`` on
    Linux, ``~/Library/Application Support`` on macOS, ``%APPDATA%`` on Windows)."""
    if sys.platform == "win32":
        base = Path(os.environ.get("APPDATA") or Path.home() / "AppData" / "Roaming")
    elif sys.platform == "darwin":
        base = Path.home() / "Library" / "Application Support"
    else:
        base = Path(os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share")
    return base / APP_FOLDER / "runs"


def is_bundled(path: Path) -> bool:
    """A file the program ships (``resources/``), not the user's."""
    return Path(path).resolve().is_relative_to(BUNDLED_DIR)


def recording_path(motion_path: Path, runs_dir: Path | None = None) -> Path:
    """Where the recording of a motion file lives: beside it (``walk.json`` -> ``walk.run.json``)
    when it is the user's to write; for a bundled motion, or one whose folder or run the user cannot
    write, in ``runs_dir`` (default ``user_runs_dir()``), named after the motion and a digest of its
    folder, so two ``walk.json`` of different folders keep their own runs."""
    motion_path = Path(motion_path)
    beside = motion_path.with_name(motion_path.stem + ".run.json")
    writable = os.access(beside if beside.exists() else motion_path.parent, os.W_OK)
    if writable and not is_bundled(motion_path):
        return beside
    folder = str(motion_path.resolve().parent).encode("utf-8", "surrogateescape")
    digest = hashlib.sha1(folder, usedforsecurity=False).hexdigest()[:8]
    return (runs_dir or user_runs_dir()) / f"{motion_path.stem}-{digest}.run.json"
