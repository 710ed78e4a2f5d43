"""Typed errors for bad input: each names the file, the element or field, and what was expected."""

from __future__ import annotations

from pathlib import Path


class InputError(ValueError):
    """Bad input from a file; ``str()`` is the message a user sees.

    Parameters
    ----------
    path : the file (or None when the input did not come from a file)
    where : the element, field, line or byte that is wrong
    expected : what was expected there, and what was found
    """

    def __init__(self, path: str | Path | None, where: str, expected: str):
        self.path = Path(path) if path is not None else None
        self.where = where
        self.expected = expected
        prefix = f"{self.path}: " if self.path is not None else ""
        super().__init__(f"{prefix}{where}: {expected}")


class RobotDescriptionError(InputError):
    """A robot.xml / robot.toml / URDF that cannot be used."""


class MotionFileError(InputError):
    """A motion file (JSON, Webots .motion, CSV) that cannot be read or does not fit the robot."""


class UnsafeCommand(ValueError):
    """A command the safety layer refuses before it reaches a backend (a target or a duration that
    is not a finite number, a posture of the wrong length); ``str()`` names the field."""
