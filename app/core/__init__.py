"""The editor core, Qt-free: the document, its undo history, touch interpretation and teaching
(the pedal protocol), the player told the time, the robot session and the session log.

The window, ``main.py replay``, scripts and tests all drive an :class:`Editor`.
"""

from app.core.backends import BackendError
from app.core.editor import Editor

__all__ = ["BackendError", "Editor"]
