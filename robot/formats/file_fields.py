"""The field checks every motion-file reader shares (keyframe JSON, Webots, CSV, ``.cpg.json``):
read the text, parse the JSON, check a number, a name or the joints, each failure a
``MotionFileError`` naming the file, the field or line, and what was expected."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from robot.errors import MotionFileError
from robot.formats.regular_files import open_regular

MAX_TIME_S = 24 * 3600.0  # keyframe times and durations: a day is far beyond any motion
MAX_ANGLE_RAD = 100.0
MIN_SPEED = 1e-6
MAX_SPEED = 100.0


def shown(value: Any) -> str:
    """``repr`` for an error message: short, and never failing on huge or deeply nested values."""
    try:
        text = repr(value)
    except (ValueError, RecursionError):  # an integer with more digits than Python prints, deep nesting
        if isinstance(value, int):
            return f"an integer of about {int(value.bit_length() * 0.30103) + 1} digits"
        return f"a {type(value).__name__} too large to show"
    return text if len(text) <= 60 else text[:57] + "..."


def checked_text(value: Any, path: Path, where: str, what: str) -> str:
    """A string that can be written back as UTF-8 (JSON escapes allow unpaired surrogates)."""
    if not isinstance(value, str):
        raise MotionFileError(path, where, f"expected {what}, found {shown(value)}")
    try:
        value.encode("utf-8")
    except UnicodeEncodeError:
        raise MotionFileError(path, where, f"expected {what}; found an unpaired surrogate escape") from None
    return value


def _number_within(value: Any, kinds: tuple[type, ...], low: float, high: float) -> float | None:
    """``value`` as a finite float in [low, high] when it is one of ``kinds`` (a bool is not a
    number), else None: an integer beyond the float range, NaN and a string included."""
    if isinstance(value, bool) or not isinstance(value, kinds):
        return None
    try:
        number = float(value)
    except OverflowError:  # an integer beyond the float range
        return None
    return number if math.isfinite(number) and low <= number <= high else None


def checked_number(value: Any, path: Path, where: str, what: str, low: float, high: float) -> float:
    """A finite number in [low, high], or a MotionFileError naming ``where``."""
    number = _number_within(value, (int, float), low, high)  # what JSON and TOML give
    if number is None:
        raise MotionFileError(path, where, f"expected {what}, found {shown(value)}")
    return number


def number_argument(value: Any, where: str, what: str, low: float = -math.inf, high: float = math.inf) -> float:
    """A number given to the editor (an argument, not a file's field): a finite float in [low, high],
    or a ValueError naming ``where`` and ``what`` was expected (an integer beyond the float range,
    NaN, a string included); the same wording as the file checks."""
    number = _number_within(value, (int, float, np.integer, np.floating), low, high)
    if number is None:
        raise ValueError(f"{where}: expected {what}, found {shown(value)}")
    return number


def index_argument(value: Any, where: str, count: int, what: str = "an index") -> int:
    """An index into ``count`` items given to the editor: an int 0 .. count - 1, or a ValueError
    naming ``where`` (a float, a huge integer, an index past the end)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{where}: expected {what} from 0 to {count - 1}, found {shown(value)}")
    if not 0 <= value < count:
        expected = f"{what} from 0 to {count - 1}" if count else f"{what}, but there are none"
        raise ValueError(f"{where}: expected {expected}, found {shown(value)}")
    return int(value)


def read_text(path: Path, what: str) -> str:
    """The UTF-8 text of ``path``, or MotionFileError naming the file (not found, a folder, not
    readable) or the first byte that is not UTF-8; ``what`` the file was expected to be."""
    try:
        with open_regular(path) as f:
            raw = f.read()
    except FileNotFoundError:
        raise MotionFileError(path, "file", "not found") from None
    except IsADirectoryError:
        raise MotionFileError(path, "file", f"is a folder, expected {what}") from None
    except OSError as exc:
        raise MotionFileError(path, "file", f"cannot be read ({exc.strerror or exc})") from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise MotionFileError(path, f"byte {exc.start}", "expected UTF-8 text") from None


def check_target(path: Path) -> None:
    """MotionFileError naming ``path`` unless a file can be written there: not a folder, in a folder
    that exists, a name the system takes (not too long: an OSError the checks would otherwise raise)."""
    try:
        if path.is_dir():
            raise MotionFileError(path, "file", "is a folder; expected the name of the file to write")
        if not path.parent.is_dir():
            raise MotionFileError(path, "file", f"cannot be written: the folder {path.parent} does not exist")
    except OSError as exc:  # a name too long, a folder that cannot be searched
        raise MotionFileError(path, "file", f"cannot be written ({exc.strerror or exc})") from None


def match_joints(path: Path, file_joints: list[str], joint_names: list[str] | None, where: str) -> list[str]:
    """Check the joints a file names against the robot's; returns the joint order to use."""
    if len(set(file_joints)) != len(file_joints):
        twice = sorted({j for j in file_joints if file_joints.count(j) > 1})
        raise MotionFileError(path, where, f"joint(s) listed twice: {', '.join(twice)}")
    if joint_names is None:
        return list(file_joints)
    extra = [j for j in file_joints if j not in joint_names]
    missing = [j for j in joint_names if j not in file_joints]
    if extra or missing:
        parts = []
        if extra:
            parts.append(f"unknown to this robot: {', '.join(extra)}")
        if missing:
            parts.append(f"missing: {', '.join(missing)}")
        raise MotionFileError(path, where, "the file was made for other joints; " + "; ".join(parts))
    return list(joint_names)


def json_document(text: str, path: Path, what: str) -> Any:
    """The JSON value of ``text``, or MotionFileError naming the line and column of bad JSON, a
    number too long to convert or nesting too deep for ``what`` (the kind of file expected)."""
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        hint = " (the file ends too early: truncated?)" if exc.pos >= len(text.rstrip()) else ""
        raise MotionFileError(path, f"line {exc.lineno} column {exc.colno}",
                              f"not valid JSON: {exc.msg}{hint}") from None
    except ValueError as exc:  # an integer with more digits than Python converts
        raise MotionFileError(path, "file", f"not a usable {what} ({exc})") from None
    except RecursionError:
        raise MotionFileError(path, "file", f"expected {what}; this JSON is nested too deeply") from None
