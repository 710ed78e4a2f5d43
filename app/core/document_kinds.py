"""The kinds of document the editor opens, and the document of a motion.  Qt-free."""

from __future__ import annotations

from typing import Any

from app.core.cpg_document import CpgDocument
from app.core.document import Document
from app.core.keyframe_document import KeyframeDocument
from robot.collision import SelfCollision
from robot.model import RobotModel

KINDS: tuple[type, ...] = (KeyframeDocument, CpgDocument)  # tried in this order on a motion


def kind_of(motion: Any) -> type:
    """The document class that holds ``motion``; TypeError for a motion of no kind."""
    for kind in KINDS:
        if kind.holds(motion):
            return kind
    raise TypeError(f"not a motion the editor opens: {type(motion).__name__}")


def open_document(robot: RobotModel, motion: Any, collisions: SelfCollision | None = None) -> Document:
    """The document of ``motion`` (``collisions``: the robot's self-collision model, shared)."""
    return kind_of(motion)(robot, motion, collisions)
