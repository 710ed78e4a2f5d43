"""Motions of every kind of document (``app.core.document_kinds``) as the session log and the
files see them: one JSON document of either, read back by its ``format``, compared, and a new
CPG for a robot.  Qt-free.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from app.core.document_kinds import kind_of
from robot.cpg import CpgMotion
from robot.errors import InputError
from robot.formats.cpg_file import FORMAT_NAME as CPG_FORMAT
from robot.formats.cpg_file import SUFFIX as CPG_SUFFIX
from robot.formats.cpg_file import parse_cpg
from robot.formats.motion_io import parse_json
from robot.model import RobotModel

__all__ = ["CPG_SUFFIX", "document_of", "new_cpg_motion", "parse_document", "same_motion", "with_robot_name"]


def new_cpg_motion(robot: RobotModel) -> CpgMotion:
    """The resting CPG of ``robot`` (thesis 5.2: no amplitude, multiple 1, phase 0), its offsets
    at the robot's default posture and its oscillators with no amplitude holding them, so that it
    stands still until touched."""
    motion = CpgMotion.resting(robot.joint_names, robot=robot.name, name="untitled", rest="holds")
    oscillators = tuple(dataclasses.replace(o, offset=float(angle))
                        for o, angle in zip(motion.oscillators, robot.default_posture, strict=True))
    return dataclasses.replace(motion, oscillators=oscillators)


def with_robot_name(motion, robot: RobotModel):
    """``motion`` saying which robot it is for (a file that did not say is this robot's)."""
    if motion.robot:
        return motion
    return kind_of(motion).named_for(motion, robot.name)


def document_of(motion, digits: int | None = None) -> dict:
    """The motion's JSON document (every digit by default: a replay is exact)."""
    return kind_of(motion).json_of(motion, digits)


def parse_document(robot: RobotModel, doc, path: Path, where: str):
    """A motion from its JSON document, either kind; InputError naming ``where`` when it is not one."""
    if not isinstance(doc, dict):
        raise InputError(path, where, "expected the motion as a JSON object")
    text = json.dumps(doc)
    if doc.get("format") == CPG_FORMAT:
        return parse_cpg(text, path, robot.joint_names)
    return parse_json(text, path, robot.joint_names)


def same_motion(a, b, atol: float = 1e-5) -> bool:
    """Whether two motions are the same (the same kind, parameters within ``atol``)."""
    kind = kind_of(a)
    return kind.holds(b) and kind.same_motion(a, b, atol)
