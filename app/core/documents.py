"""The two kinds of editor document, keyframe motions and CPG motions (robot/cpg.py), as the
session log and the files see them: one JSON document of either, read back by its ``format``,
compared, and a new CPG for a robot.  Qt-free.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from app.core.state import is_keyframes
from robot.cpg import CpgMotion
from robot.cpg_file import FORMAT_NAME as CPG_FORMAT
from robot.cpg_file import SUFFIX as CPG_SUFFIX
from robot.cpg_file import cpg_document, parse_cpg
from robot.errors import InputError
from robot.model import RobotModel
from robot.motion_io import motion_document, parse_json

__all__ = ["CPG_SUFFIX", "document_of", "is_cpg_path", "new_cpg_motion", "parse_document", "same_motion",
           "with_robot_name"]


def is_cpg_path(path: str | Path) -> bool:
    return Path(path).name.lower().endswith(CPG_SUFFIX)


def new_cpg_motion(robot: RobotModel) -> CpgMotion:
    """The resting CPG of ``robot`` (thesis 5.2: no amplitude, multiple 1, phase 0), its offsets
    at the robot's default posture so that it stands still until touched."""
    motion = CpgMotion.resting(robot.joint_names, robot=robot.name, name="untitled")
    oscillators = tuple(dataclasses.replace(o, offset=float(angle))
                        for o, angle in zip(motion.oscillators, robot.default_posture, strict=True))
    return dataclasses.replace(motion, oscillators=oscillators)


def with_robot_name(motion, robot: RobotModel):
    """``motion`` saying which robot it is for (a file that did not say is this robot's)."""
    if motion.robot:
        return motion
    if is_keyframes(motion):
        motion.robot = robot.name
        return motion
    return dataclasses.replace(motion, robot=robot.name)


def document_of(motion, digits: int | None = None) -> dict:
    """The motion's JSON document (every digit by default: a replay is exact)."""
    return motion_document(motion, digits=digits) if is_keyframes(motion) else cpg_document(motion, digits)


def parse_document(robot: RobotModel, doc, path: Path, where: str):
    """A motion from its JSON document, either kind; InputError naming ``where`` when it is not one."""
    if not isinstance(doc, dict):
        raise InputError(path, where, "expected the motion as a JSON object")
    text = json.dumps(doc)
    if doc.get("format") == CPG_FORMAT:
        return parse_cpg(text, path, robot.joint_names)
    return parse_json(text, path, robot.joint_names)


def same_motion(a, b, atol: float = 1e-5) -> bool:
    """Whether two documents are the same motion (the same kind, parameters within ``atol``)."""
    if is_keyframes(a) != is_keyframes(b):
        return False
    if is_keyframes(a):
        return a.equals(b, atol=atol) and abs(a.speed - b.speed) < 1e-9
    if (a.joint_names, a.start) != (b.joint_names, b.start):
        return False
    if abs(a.base_frequency - b.base_frequency) > atol or abs(a.speed - b.speed) > 1e-9:
        return False
    table = np.array([[o.offset, o.amplitude, o.phase, o.multiple] for o in a.oscillators])
    other = np.array([[o.offset, o.amplitude, o.phase, o.multiple] for o in b.oscillators])
    return bool(np.allclose(table, other, rtol=0.0, atol=atol))
