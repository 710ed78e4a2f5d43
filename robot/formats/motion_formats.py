"""Webots .motion and CSV import/export.

Webots .motion (the format of Webots' ``Motion`` class)::

    #WEBOTS_MOTION,V1.0,neck,neckYaw,...
    00:00:000,Pose1,0.0,*,...

time as minutes:seconds:milliseconds, a pose name, then one angle (rad) per joint; ``*`` means
"not set in this pose", which is our per-joint keyframe mask.

CSV: a header ``time_s,<joint>_rad,...`` (``<joint>_deg`` columns are read as degrees), then one
row per keyframe; an empty cell is a joint that keyframe does not set.
"""

from __future__ import annotations

import csv
import io
import math
import re
from pathlib import Path

import numpy as np

from robot.errors import MotionFileError
from robot.formats.file_fields import MAX_ANGLE_RAD, MAX_TIME_S, match_joints, shown
from robot.motion import Keyframe, KeyframeMotion

WEBOTS_HEADER = "#WEBOTS_MOTION"
_WEBOTS_TIME = re.compile(r"^(\d{1,4}):(\d{1,2}):(\d{1,3})$")


def _rows_to_motion(path: Path, file_joints: list[str], joint_names: list[str] | None,
                    rows: list[tuple[int, float, str, list[float | None]]]) -> KeyframeMotion:
    order = match_joints(path, file_joints, joint_names, "header")
    index = [order.index(j) for j in file_joints]
    keyframes = []
    for line, time_s, name, values in rows:
        posture = np.zeros(len(order))
        mask = np.zeros(len(order), dtype=bool)
        for k, value in enumerate(values):
            if value is not None:
                posture[index[k]] = value
                mask[index[k]] = True
        if keyframes and time_s <= keyframes[-1].time_s + 1e-6:
            raise MotionFileError(path, f"line {line}", f"time {time_s:.3f} s is not after the previous row's")
        if time_s > MAX_TIME_S:
            raise MotionFileError(path, f"line {line}", f"expected a time up to {MAX_TIME_S:g} s, found {time_s:g}")
        keyframes.append(Keyframe(time_s, posture, mask, "linear" if path.suffix == ".motion" else "smooth", name))
    return KeyframeMotion(order, keyframes, name=path.stem)


def _cell_angle(cell: str, path: Path, line: int, joint: str, scale: float) -> float | None:
    cell = cell.strip()
    if cell in ("", "*"):
        return None
    try:
        value = float(cell)
    except ValueError:
        raise MotionFileError(path, f"line {line}, joint {joint}", f"expected an angle, found {shown(cell)}") from None
    if not (math.isfinite(value) and abs(value * scale) <= MAX_ANGLE_RAD):
        raise MotionFileError(path, f"line {line}, joint {joint}",
                              f"expected a finite angle within ±{MAX_ANGLE_RAD:g} rad, found {shown(cell)}")
    return value * scale


def parse_webots(text: str, path: Path, joint_names: list[str] | None = None) -> KeyframeMotion:
    lines = text.splitlines()
    if not lines or not lines[0].startswith(WEBOTS_HEADER):
        raise MotionFileError(path, "line 1", f"expected a header starting with {WEBOTS_HEADER},V1.0")
    header = [h.strip() for h in lines[0].split(",")]
    if len(header) < 3 or header[1] != "V1.0":
        raise MotionFileError(path, "line 1", "expected '#WEBOTS_MOTION,V1.0,' followed by joint names")
    joints = header[2:]
    rows = []
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip() or line.startswith("#"):
            continue
        cells = line.split(",")
        if len(cells) != len(joints) + 2:
            raise MotionFileError(path, f"line {number}",
                                  f"expected {len(joints) + 2} fields (time, pose name, {len(joints)} angles), "
                                  f"found {len(cells)}")
        match = _WEBOTS_TIME.match(cells[0].strip())
        if not match:
            raise MotionFileError(path, f"line {number}", f"expected a time mm:ss:mmm, found {shown(cells[0])}")
        minutes, seconds, millis = (int(g) for g in match.groups())
        time_s = minutes * 60 + seconds + millis / 1000
        values = [_cell_angle(c, path, number, j, 1.0) for c, j in zip(cells[2:], joints, strict=True)]
        rows.append((number, time_s, cells[1].strip(), values))
    return _rows_to_motion(path, joints, joint_names, rows)


def _webots_time(t: float) -> str:
    millis = round(t * 1000)
    return f"{millis // 60000:02d}:{(millis // 1000) % 60:02d}:{millis % 1000:03d}"


def format_webots(motion: KeyframeMotion) -> str:
    lines = [",".join([WEBOTS_HEADER, "V1.0", *motion.joint_names])]
    for k, key in enumerate(motion.keyframes):
        values = [f"{v:.6g}" if on else "*" for v, on in zip(key.posture, key.mask, strict=True)]
        name = re.sub(r"[,\s]+", " ", key.name).strip() or f"Pose{k + 1}"  # one field on one line
        lines.append(",".join([_webots_time(key.time_s), name, *values]))
    return "\n".join(lines) + "\n"


def parse_csv(text: str, path: Path, joint_names: list[str] | None = None) -> KeyframeMotion:
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        return _parse_csv_rows(reader, path, joint_names)
    except csv.Error as exc:  # a field over the size limit, a NUL byte, an unmatched quote
        raise MotionFileError(path, f"line {reader.line_num}", f"not valid CSV ({exc})") from None


def _parse_csv_rows(reader, path: Path, joint_names: list[str] | None) -> KeyframeMotion:
    try:
        header = next(reader)
    except StopIteration:
        raise MotionFileError(path, "line 1", "expected a header time_s,<joint>_rad,...; the file is empty") from None
    header = [h.strip() for h in header]
    if not header or header[0] not in ("time_s", "time"):
        raise MotionFileError(path, "line 1, column 1",
                              f"expected 'time_s', found {shown(header[0] if header else '')}")
    joints, scales = [], []
    for column, name in enumerate(header[1:], start=2):
        if name.endswith("_rad"):
            joints.append(name[:-4])
            scales.append(1.0)
        elif name.endswith("_deg"):
            joints.append(name[:-4])
            scales.append(math.pi / 180)
        else:
            raise MotionFileError(path, f"line 1, column {column}",
                                  f"expected <joint>_rad or <joint>_deg, found {shown(name)}")
    rows = []
    for cells in reader:
        number = reader.line_num
        if not cells or all(not c.strip() for c in cells):
            continue
        if len(cells) != len(header):
            raise MotionFileError(path, f"line {number}", f"expected {len(header)} columns, found {len(cells)}")
        try:
            time_s = float(cells[0])
        except ValueError:
            raise MotionFileError(path, f"line {number}, column time_s",
                                  f"expected a time in seconds, found {shown(cells[0])}") from None
        if not (math.isfinite(time_s) and time_s >= 0):
            raise MotionFileError(path, f"line {number}, column time_s",
                                  f"expected a time >= 0, found {shown(cells[0])}")
        values = [_cell_angle(c, path, number, j, s) for c, j, s in zip(cells[1:], joints, scales, strict=True)]
        rows.append((number, time_s, "", values))
    return _rows_to_motion(path, joints, joint_names, rows)


def format_csv(motion: KeyframeMotion) -> str:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["time_s", *(f"{j}_rad" for j in motion.joint_names)])
    for key in motion.keyframes:
        writer.writerow([f"{key.time_s:.6g}",
                         *(f"{v:.6g}" if on else "" for v, on in zip(key.posture, key.mask, strict=True))])
    return out.getvalue()
