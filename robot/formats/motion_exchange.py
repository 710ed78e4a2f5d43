"""Motions in the formats of other tools: MuJoCo ``<key>`` keyframes (MJCF, written and read) and
a ROS 2 ``JointTrajectory`` in the layout of play_motion2's YAML (written).  Qt-free.

MJCF keys need the robot: a ``<key>``'s ``qpos`` is the whole model's (the free base too, as the
model's ``qpos0`` has it), so the file can be pasted into the robot's MJCF or ``<include>``d.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np

from robot.errors import MotionFileError
from robot.model import RobotModel
from robot.motion import Keyframe, KeyframeMotion

MAX_KEYS = 100_000


def format_mjcf_keys(motion: KeyframeMotion, robot: RobotModel) -> str:
    """``<mujoco><keyframe><key name time qpos/>…`` for every keyframe (unset joints as sampled)."""
    if motion.joint_names != robot.joint_names:
        raise MotionFileError(None, "joints", f"the motion is not in the joints of {robot.name}")
    lines = [f'<mujoco model="{_attr(robot.name)} keyframes of {_attr(motion.name)}">', "  <keyframe>"]
    used: set[str] = set()
    for k, key in enumerate(motion.keyframes):
        posture = np.where(key.mask, key.posture, motion.sample(key.time_s))
        qpos = " ".join(f"{v:.6g}" for v in robot.qpos(posture))
        name = key.name or f"{motion.name} {k + 1}"
        if name in used:  # MuJoCo wants every key's name once
            name = f"{name} ({k + 1})"
        used.add(name)
        name = _attr(name)
        lines.append(f'    <key name="{name}" time="{key.time_s:.6g}" qpos="{qpos}"/>')
    lines += ["  </keyframe>", "</mujoco>", ""]
    return "\n".join(lines)


def _attr(text: str) -> str:
    return text.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;")


def parse_mjcf_keys(text: str, path: Path, robot: RobotModel) -> KeyframeMotion:
    """The ``<key>`` elements of an MJCF (a robot file or keys alone) as a keyframe motion of
    ``robot``: times from ``time`` (or one second apart), postures from ``qpos``."""
    if "<!ENTITY" in text or "<!DOCTYPE" in text:
        raise MotionFileError(path, "file", "expected MJCF without a DOCTYPE or entities")
    try:
        root = ElementTree.fromstring(text)
    except ElementTree.ParseError as exc:
        raise MotionFileError(path, f"line {exc.position[0]} column {exc.position[1]}", "expected XML (MJCF)") from None
    keys = root.findall(".//keyframe/key")
    if not keys:
        raise MotionFileError(path, "keyframe", "expected <keyframe><key …/></keyframe> elements")
    if len(keys) > MAX_KEYS:
        raise MotionFileError(path, "keyframe", f"expected at most {MAX_KEYS} keys, found {len(keys)}")
    nq = robot.mj_model.nq
    keyframes, times = [], set()
    for k, element in enumerate(keys):
        where = f"key {k + 1}"
        try:
            qpos = np.array([float(v) for v in element.get("qpos", "").split()])
            time_s = float(element.get("time", k))
        except ValueError:
            raise MotionFileError(path, where, "expected numbers in qpos and time") from None
        if qpos.shape != (nq,):
            raise MotionFileError(path, f"{where}.qpos", f"expected {nq} numbers (the robot's qpos), found {len(qpos)}")
        if not (np.all(np.isfinite(qpos)) and math.isfinite(time_s) and 0 <= time_s <= 86_400):
            raise MotionFileError(path, where, "expected finite qpos and a time from 0 to 86400 s")
        time_s = round(time_s, 6)
        if time_s in times:
            raise MotionFileError(path, f"{where}.time", f"two keys at {time_s} s")
        times.add(time_s)
        keyframes.append(Keyframe(time_s, robot.clamp(robot.posture_from_qpos(qpos)), name=element.get("name", "")))
    return KeyframeMotion(list(robot.joint_names), keyframes, robot.default_posture.copy(), robot=robot.name,
                          name=path.stem)


def format_ros2_yaml(motion: KeyframeMotion, motion_key: str | None = None) -> str:
    """The motion as play_motion2 reads it: ``/**: ros__parameters: motions: NAME: {joints,
    positions (row after row), times_from_start, meta}``; a keyframe's unset joints are sampled."""
    key = _yaml_key(motion_key or motion.name or "motion")
    times = [k.time_s for k in motion.keyframes]
    rows = [np.where(k.mask, k.posture, motion.sample(k.time_s)) for k in motion.keyframes]
    if times and times[0] <= 0.0:  # play_motion2 wants times after the start: the first pose at 0 s moves at once
        times = [max(t, 1e-3) for t in times]
    positions = ", ".join(f"{v:.6g}" for row in rows for v in row)
    return "\n".join([
        "/**:",
        "  ros__parameters:",
        "    motions:",
        f"      {key}:",
        f"        joints: [{', '.join(motion.joint_names)}]",
        f"        positions: [{positions}]",
        f"        times_from_start: [{', '.join(f'{t:.6g}' for t in times)}]",
        "        meta:",
        f"          name: {_yaml_text(motion.name or key)}",
        "          usage: demo",
        f"          description: {_yaml_text(f'exported by touchmotion ({len(times)} keyframes, rad)')}",
        "",
    ])


def _yaml_key(text: str) -> str:
    key = "".join(c if c.isalnum() or c == "_" else "_" for c in text.strip()).strip("_")
    return key or "motion"


def _yaml_text(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'
