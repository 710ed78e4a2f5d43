"""Reading and writing motions: our JSON format, with Webots .motion and CSV by file suffix.

Every read error is a ``MotionFileError`` naming the file, the field (``keyframes[3].posture.neck``)
or line, and what was expected.  Every write is atomic, and refuses (naming the field) a motion
holding a value its reader refuses: the file would not open again.  Format: docs/motion-format.md.
"""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from robot.cpg import CpgMotion
from robot.errors import MotionFileError
from robot.formats import motion_exchange, motion_formats
from robot.formats.atomic import write_atomic
from robot.formats.cpg_file import load_cpg, save_cpg
from robot.formats.file_fields import (
    MAX_ANGLE_RAD,
    MAX_SPEED,
    MAX_TIME_S,
    MIN_SPEED,
    check_target,
    checked_number,
    checked_text,
    json_document,
    match_joints,
    read_text,
    shown,
)
from robot.interpolation import INTERPOLATIONS
from robot.motion import STARTS, Keyframe, KeyframeMotion

FORMAT_NAME = "touchmotion.keyframes"
FORMAT_VERSION = 1


def load_motion(path: str | Path, joint_names: list[str] | None = None, robot=None):
    """Read a motion file (.json, .motion, .csv, or .xml: MuJoCo ``<key>`` keyframes of ``robot``;
    .cpg.json: a periodic ``CpgMotion``, robot/cpg.py).
    With ``joint_names`` (the robot's joints), the file must name exactly those joints, and the
    motion comes back in that joint order."""
    path = Path(path)
    suffix = path.suffix.lower()
    if path.name.lower().endswith(".cpg.json"):  # a periodic motion (robot/cpg.py), not keyframes
        return load_cpg(path, joint_names)
    text = read_text(path, "a motion file")
    if suffix == ".motion":
        return motion_formats.parse_webots(text, path, joint_names)
    if suffix == ".csv":
        return motion_formats.parse_csv(text, path, joint_names)
    if suffix == ".xml":
        if robot is None:
            raise MotionFileError(path, "file", "MuJoCo keyframes are read for a robot (--robot)")
        return motion_exchange.parse_mjcf_keys(text, path, robot)
    return parse_json(text, path, joint_names)


def save_motion(motion: KeyframeMotion, path: str | Path, robot=None) -> None:
    """Write ``motion`` atomically in the format its suffix names (.json, .motion, .csv, .xml:
    MuJoCo ``<key>`` keyframes of ``robot``, .yaml: a ROS 2 play_motion2 motion)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if isinstance(motion, CpgMotion):  # a periodic motion has one format: .cpg.json
        if not path.name.lower().endswith(".cpg.json"):
            raise MotionFileError(path, "file", "a CPG motion is saved as a .cpg.json file")
        save_cpg(motion, path)
        return
    check_writable(motion, path)
    if suffix == ".motion":
        text = motion_formats.format_webots(motion)
    elif suffix == ".csv":
        text = motion_formats.format_csv(motion)
    elif suffix in (".yaml", ".yml"):
        text = motion_exchange.format_ros2_yaml(motion)
    elif suffix == ".xml":
        if robot is None:
            raise MotionFileError(path, "file", "MuJoCo keyframes are written for a robot (--robot)")
        text = motion_exchange.format_mjcf_keys(motion, robot)
    else:
        text = format_json(motion)
    check_target(path)
    try:
        write_atomic(path, text)
    except OSError as exc:
        raise MotionFileError(path, "file", f"cannot be written ({exc.strerror or exc})") from None


def check_writable(motion: KeyframeMotion, path: Path | None = None) -> None:
    """MotionFileError naming the field when ``motion`` holds what ``parse_json`` refuses (a speed of
    1e308, a keyframe two days in or two within a millisecond, an angle that is not finite, a name
    that is not UTF-8): written, the file would not open again."""
    not_written = "; the motion was not written (the file would not open again)"
    speed = _as_float(motion.speed)
    if not (math.isfinite(speed) and MIN_SPEED <= speed <= MAX_SPEED):
        raise MotionFileError(path, "speed", f"expected a speed factor above 0, up to {MAX_SPEED:g}, found "
                                             f"{shown(motion.speed)}{not_written}")
    times = np.round(np.array([key.time_s for key in motion.keyframes], dtype=float), 6)
    bad = ~(np.isfinite(times) & (times >= 0) & (times <= MAX_TIME_S))
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise MotionFileError(path, f"keyframes[{k}].time_s", f"expected a time from 0 to {MAX_TIME_S:g} seconds, "
                                                              f"found {shown(motion.keyframes[k].time_s)}{not_written}")
    back = np.flatnonzero(np.diff(times) < 0)
    if len(back):
        raise MotionFileError(path, "keyframes", f"expected keyframes in increasing time order, found "
                                                 f"{times[back[0]]:g} s before {times[back[0] + 1]:g} s{not_written}")
    close = np.flatnonzero(np.abs(np.diff(times)) < 1e-3)
    if len(close):
        k = int(close[0]) + 1
        raise MotionFileError(path, f"keyframes[{k}].time_s", f"two keyframes at {times[k]:g} s (less than a "
                                                              f"millisecond apart){not_written}")
    n = len(motion.joint_names)
    rest = np.asarray(motion.rest_posture, dtype=float).reshape(1, n)
    written = np.ones((1, n), dtype=bool)
    if motion.keyframes:
        rest = np.vstack([rest, np.array([key.posture for key in motion.keyframes], dtype=float)])
        written = np.vstack([written, np.array([key.mask for key in motion.keyframes], dtype=bool)])
    bad = ~(np.isfinite(rest) & (np.abs(rest) <= MAX_ANGLE_RAD)) & written
    if bad.any():
        row, j = (int(v) for v in np.argwhere(bad)[0])
        where = "rest_posture" if row == 0 else f"keyframes[{row - 1}].posture"
        raise MotionFileError(path, f"{where}.{motion.joint_names[j]}", f"expected a finite angle within "
                                                                       f"±{MAX_ANGLE_RAD:g} rad, found "
                                                                       f"{float(rest[row, j])!r}{not_written}")
    duration = _as_float(motion.duration_s)
    if not (math.isfinite(duration) and 0 <= duration <= MAX_TIME_S):
        raise MotionFileError(path, "duration_s", f"expected a duration from 0 to {MAX_TIME_S:g} seconds, found "
                                                  f"{shown(motion.duration_s)}{not_written}")
    for where, text in [("name", motion.name), ("robot", motion.robot)] + [
            (f"keyframes[{k}].name", key.name) for k, key in enumerate(motion.keyframes)]:
        try:
            (text or "").encode("utf-8")
        except UnicodeEncodeError:
            raise MotionFileError(path, where, f"expected UTF-8 text, found an unpaired surrogate{not_written}") \
                from None


def _as_float(value) -> float:
    try:
        return float(value)
    except (TypeError, ValueError, OverflowError):  # an integer beyond the float range, not a number
        return math.nan


def motion_document(motion: KeyframeMotion, digits: int | None = 6) -> dict:
    """The JSON motion file's content; numbers rounded to ``digits`` decimals (None: every digit,
    as the session log keeps them so that a replay is exact)."""

    def r(value: float) -> float:
        return float(value) if digits is None else round(float(value), digits)

    doc = {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "robot": motion.robot,
        "name": motion.name,
        "unit": "rad",
        "joints": motion.joint_names,
        "loop": motion.loop,
        "duration_s": r(motion.duration_s),
        "speed": motion.speed,
        **({"start": motion.start} if motion.start != "standing" else {}),
        "rest_posture": {j: r(v) for j, v in zip(motion.joint_names, motion.rest_posture, strict=True)},
        "keyframes": [
            {
                "time_s": r(key.time_s),
                "interpolation": key.interpolation,
                **({"name": key.name} if key.name else {}),
                "posture": {
                    j: r(v) for j, v, on in zip(motion.joint_names, key.posture, key.mask, strict=True) if on
                },
            }
            for key in motion.keyframes
        ],
    }
    return doc


def format_json(motion: KeyframeMotion, digits: int | None = 6) -> str:
    """The JSON motion file (``motion_document`` as text)."""
    return json.dumps(motion_document(motion, digits), indent=1) + "\n"


def _get(doc: dict, key: str, kinds: type | tuple[type, ...], path: Path, where: str, what: str) -> Any:
    if key not in doc:
        raise MotionFileError(path, f"{where}{key}", f"missing; expected {what}")
    value = doc[key]
    if isinstance(value, bool) and bool not in (kinds if isinstance(kinds, tuple) else (kinds,)):
        raise MotionFileError(path, f"{where}{key}", f"expected {what}, found {shown(value)}")
    if not isinstance(value, kinds):
        raise MotionFileError(path, f"{where}{key}", f"expected {what}, found {shown(value)}")
    return value


def _angle(value: Any, path: Path, where: str, scale: float) -> float:
    """An angle in the file's unit (``scale`` to radians), returned in radians."""
    angle = checked_number(value, path, where, "a finite angle", -math.inf, math.inf) * scale
    if abs(angle) > MAX_ANGLE_RAD:
        raise MotionFileError(path, where, f"expected an angle within ±{MAX_ANGLE_RAD:g} rad, found {shown(value)}")
    return angle


def parse_json(text: str, path: Path, joint_names: list[str] | None = None) -> KeyframeMotion:
    doc = json_document(text, path, "JSON motion")
    try:
        return _motion_from_doc(doc, path, joint_names)
    except ValueError as exc:  # a rule of KeyframeMotion the checks here did not catch first
        if isinstance(exc, MotionFileError):
            raise
        raise MotionFileError(path, "motion", str(exc)) from None


def _motion_from_doc(doc: Any, path: Path, joint_names: list[str] | None) -> KeyframeMotion:
    if not isinstance(doc, dict):
        raise MotionFileError(path, "top level", f"expected a JSON object, found {type(doc).__name__}")
    fmt = doc.get("format")
    if fmt != FORMAT_NAME:
        raise MotionFileError(path, "format", f"expected {FORMAT_NAME!r}, found {shown(fmt)}")
    version = _get(doc, "version", int, path, "", "an integer format version")
    if version > FORMAT_VERSION:
        raise MotionFileError(path, "version",
                              f"version {version} is newer than this program reads ({FORMAT_VERSION}); update it")
    if version < 1:
        raise MotionFileError(path, "version", f"expected a version from 1 to {FORMAT_VERSION}, found {version}")
    unit = doc.get("unit", "rad")
    if unit not in ("rad", "deg"):
        raise MotionFileError(path, "unit", f"expected 'rad' or 'deg', found {shown(unit)}")
    scale = 1.0 if unit == "rad" else math.pi / 180
    file_joints = _get(doc, "joints", list, path, "", "a list of joint names")
    for k, name in enumerate(file_joints):
        checked_text(name, path, f"joints[{k}]", "a joint name")
    order = match_joints(path, file_joints, joint_names, "joints")
    index = {j: k for k, j in enumerate(order)}

    rest = np.zeros(len(order))
    rest_doc = doc.get("rest_posture", {})
    if not isinstance(rest_doc, dict):
        raise MotionFileError(path, "rest_posture", "expected an object {joint: angle}")
    for joint, value in rest_doc.items():
        if joint not in index:
            raise MotionFileError(path, f"rest_posture.{joint}", "not a joint listed in 'joints'")
        rest[index[joint]] = _angle(value, path, f"rest_posture.{joint}", scale)

    keyframes = []
    for k, key in enumerate(_get(doc, "keyframes", list, path, "", "a list of keyframes")):
        where = f"keyframes[{k}]"
        if not isinstance(key, dict):
            raise MotionFileError(path, where, "expected an object {time_s, posture}")
        time_s = checked_number(key.get("time_s"), path, f"{where}.time_s",
                                f"a time from 0 to {MAX_TIME_S:g} seconds", 0.0, MAX_TIME_S)
        interpolation = key.get("interpolation", "smooth")
        if interpolation not in INTERPOLATIONS:
            raise MotionFileError(path, f"{where}.interpolation",
                                  f"expected one of {', '.join(INTERPOLATIONS)}, found {shown(interpolation)}")
        posture_doc = _get(key, "posture", dict, path, f"{where}.", "an object {joint: angle}")
        posture = rest.copy()
        mask = np.zeros(len(order), dtype=bool)
        for joint, value in posture_doc.items():
            if joint not in index:
                raise MotionFileError(path, f"{where}.posture.{joint}", "not a joint listed in 'joints'")
            posture[index[joint]] = _angle(value, path, f"{where}.posture.{joint}", scale)
            mask[index[joint]] = True
        if keyframes and abs(keyframes[-1].time_s - time_s) < 1e-3:
            raise MotionFileError(path, f"{where}.time_s", f"two keyframes at {time_s} s")
        name = checked_text(key.get("name") or "", path, f"{where}.name", "a keyframe name")
        keyframes.append(Keyframe(time_s, posture, mask, interpolation, name))
    if any(b.time_s < a.time_s for a, b in itertools.pairwise(keyframes)):
        raise MotionFileError(path, "keyframes", "expected keyframes in increasing time order")

    loop = doc.get("loop", False)
    if not isinstance(loop, bool):
        raise MotionFileError(path, "loop", f"expected true or false, found {shown(loop)}")
    duration = checked_number(doc.get("duration_s", 0.0), path, "duration_s",
                              f"a duration from 0 to {MAX_TIME_S:g} seconds", 0.0, MAX_TIME_S)
    speed = checked_number(doc.get("speed", 1.0), path, "speed", f"a speed factor above 0, up to {MAX_SPEED:g}",
                           MIN_SPEED, MAX_SPEED)
    start = doc.get("start", "standing")
    if start not in STARTS:
        raise MotionFileError(path, "start", f"expected one of {', '.join(STARTS)}, found {shown(start)}")
    return KeyframeMotion(order, keyframes, rest, loop, duration, speed,
                          checked_text(doc.get("robot") or "", path, "robot", "a robot name"),
                          checked_text(doc.get("name") or path.stem, path, "name", "a motion name"), start)
