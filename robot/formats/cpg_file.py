"""The ``.cpg.json`` file format (docs/cpg-format.md): reading, where every bad field is a
``MotionFileError`` naming the file and the field (``oscillators.RkneePitch1.multiple``) and what
was expected, and writing, atomically."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from robot.cpg import (
    MAX_AMPLITUDE,
    MAX_ANGLE_RAD,
    MAX_BASE_FREQUENCY,
    MAX_MULTIPLE,
    MAX_SPEED,
    RESTS,
    STARTS,
    CpgMotion,
    Oscillator,
)
from robot.errors import MotionFileError
from robot.formats.atomic import write_atomic
from robot.formats.file_fields import (
    check_target,
    checked_number,
    checked_text,
    json_document,
    match_joints,
    read_text,
    shown,
)

FORMAT_NAME = "touchmotion-cpg"
FORMAT_VERSION = 2  # 2 added "rest"; a motion whose rest is the thesis's is written as version 1
SUFFIX = ".cpg.json"
FIELDS = ("offset_rad", "amplitude", "phase_rad", "multiple")


def read_cpg(path: Path, joint_names: list[str] | None) -> CpgMotion:
    return parse_cpg(read_text(path, "a .cpg.json file"), path, joint_names)


def parse_cpg(text: str, path: Path, joint_names: list[str] | None = None) -> CpgMotion:
    return _from_doc(json_document(text, path, "CPG motion"), path, joint_names)


def _from_doc(doc: Any, path: Path, joint_names: list[str] | None) -> CpgMotion:
    if not isinstance(doc, dict):
        raise MotionFileError(path, "top level", f"expected a JSON object, found {type(doc).__name__}")
    if doc.get("format") != FORMAT_NAME:
        raise MotionFileError(path, "format", f"expected {FORMAT_NAME!r}, found {shown(doc.get('format'))}")
    version = doc.get("version")
    if isinstance(version, bool) or not isinstance(version, int):
        raise MotionFileError(path, "version", f"expected an integer format version, found {shown(version)}")
    if version > FORMAT_VERSION:
        raise MotionFileError(path, "version",
                              f"version {version} is newer than this program reads ({FORMAT_VERSION}); update it")
    if version < 1:
        raise MotionFileError(path, "version", f"expected a version from 1 to {FORMAT_VERSION}, found {version}")
    file_joints = doc.get("joints")
    if not isinstance(file_joints, list) or not file_joints:
        raise MotionFileError(path, "joints", f"expected a non-empty list of joint names, found {shown(file_joints)}")
    for k, name in enumerate(file_joints):
        checked_text(name, path, f"joints[{k}]", "a joint name")
    order = match_joints(path, file_joints, joint_names, "joints")
    base = checked_number(doc.get("base_frequency_rad_s"), path, "base_frequency_rad_s",
                          f"a base frequency above 0, up to {MAX_BASE_FREQUENCY:g} rad/s", 1e-6, MAX_BASE_FREQUENCY)
    speed = checked_number(doc.get("speed", 1.0), path, "speed", f"a speed factor above 0, up to {MAX_SPEED:g}",
                           1e-6, MAX_SPEED)
    start = doc.get("start", "standing")
    if start not in STARTS:
        raise MotionFileError(path, "start", f"expected one of {', '.join(STARTS)}, found {shown(start)}")
    rest = doc.get("rest", "follows") if version >= 2 else "follows"
    if rest not in RESTS:
        raise MotionFileError(path, "rest", f"expected one of {', '.join(RESTS)}, found {shown(rest)}")
    table = doc.get("oscillators", {})
    if not isinstance(table, dict):
        raise MotionFileError(path, "oscillators", "expected an object {joint: {offset_rad, amplitude, "
                                                   "phase_rad, multiple}}")
    for joint in table:
        if joint not in order:
            raise MotionFileError(path, f"oscillators.{joint}", "not a joint listed in 'joints'")
    oscillators = tuple(_oscillator(table.get(joint, {}), path, f"oscillators.{joint}") for joint in order)
    return CpgMotion(tuple(order), oscillators, base, speed,
                     checked_text(doc.get("robot") or "", path, "robot", "a robot name"),
                     checked_text(doc.get("name") or path.name.removesuffix(".cpg.json"), path, "name",
                                  "a motion name"), start, rest)


def _oscillator(entry: Any, path: Path, where: str) -> Oscillator:
    if not isinstance(entry, dict):
        raise MotionFileError(path, where, f"expected an object {{{', '.join(FIELDS)}}}, found {shown(entry)}")
    unknown = [key for key in entry if key not in FIELDS]
    if unknown:
        raise MotionFileError(path, f"{where}.{unknown[0]}", f"unknown field; expected one of {', '.join(FIELDS)}")
    offset = checked_number(entry.get("offset_rad", 0.0), path, f"{where}.offset_rad",
                            f"an angle within ±{MAX_ANGLE_RAD:g} rad", -MAX_ANGLE_RAD, MAX_ANGLE_RAD)
    amplitude = checked_number(entry.get("amplitude", 0.0), path, f"{where}.amplitude",
                               f"mu, the squared radius, from 0 to {MAX_AMPLITUDE:g} rad^2", 0.0, MAX_AMPLITUDE)
    phase = checked_number(entry.get("phase_rad", 0.0), path, f"{where}.phase_rad", "a finite phase (rad)",
                           -1e6, 1e6)
    multiple = entry.get("multiple", 1)
    if isinstance(multiple, bool) or not isinstance(multiple, int) or not 1 <= multiple <= MAX_MULTIPLE:
        raise MotionFileError(path, f"{where}.multiple",
                              f"expected a whole number from 1 to {MAX_MULTIPLE}, found {shown(multiple)}")
    return Oscillator(offset, amplitude, phase, multiple)


def cpg_document(motion: CpgMotion, digits: int | None = 6) -> dict:
    """The content of a ``.cpg.json`` file (``digits=None``: every digit, for an exact replay)."""

    def r(value: float) -> float:
        return float(value) if digits is None else round(float(value), digits)

    holds = motion.rest != "follows"
    return {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION if holds else 1,  # a thesis network reads in every version
        "robot": motion.robot,
        "name": motion.name,
        "joints": list(motion.joint_names),
        "base_frequency_rad_s": r(motion.base_frequency),
        "speed": motion.speed,
        **({"start": motion.start} if motion.start != "standing" else {}),
        **({"rest": motion.rest} if holds else {}),
        "oscillators": {
            name: {"offset_rad": r(o.offset), "amplitude": r(o.amplitude), "phase_rad": r(o.phase),
                   "multiple": o.multiple}
            for name, o in zip(motion.joint_names, motion.oscillators, strict=True)
        },
    }


def format_cpg(motion: CpgMotion, digits: int | None = 6) -> str:
    return json.dumps(cpg_document(motion, digits), indent=1) + "\n"


def save_cpg(motion: CpgMotion, path: str | Path) -> None:
    """Write ``motion`` atomically as a ``.cpg.json`` file."""
    path = Path(path)
    check_target(path)
    try:
        write_atomic(path, format_cpg(motion))
    except OSError as exc:
        raise MotionFileError(path, "file", f"cannot be written ({exc.strerror or exc})") from None


def load_cpg(path: str | Path, joint_names: Sequence[str] | None = None) -> CpgMotion:
    """Read a ``.cpg.json`` file; with ``joint_names`` (the robot's joints) it must name exactly
    those, and the motion comes back in that order.  Every bad field is a ``MotionFileError``."""
    return read_cpg(Path(path), None if joint_names is None else list(joint_names))
