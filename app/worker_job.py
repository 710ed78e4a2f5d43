"""A job handed to a GUI-side worker thread (``app.file_worker``, ``app.robot_connector``): it is
``done`` once its result is back on the GUI thread, and callbacks wait for that.  Subclasses say
what a result is and how ``finish`` hands it to the callbacks.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Self

from PySide6.QtCore import QEventLoop, QTimer


class WorkerJob:
    """``done`` once the job is over, then ``ok`` says whether it succeeded."""

    def __init__(self):
        self.done = False
        self.ok = False
        self._then: list[Callable[[Self], None]] = []

    def then(self, callback: Callable[[Self], None]) -> Self:
        """Call ``callback(job)`` on the GUI thread once the job is done (at once if it is)."""
        if self.done:
            callback(self)
        else:
            self._then.append(callback)
        return self

    def wait(self, timeout_s: float) -> bool:
        """Run the event loop until the job is done (or ``timeout_s`` passed); returns ``ok``.
        The emergency stop and the tick go on meanwhile."""
        if not self.done:
            loop = QEventLoop()
            self._then.append(lambda job: loop.quit())
            QTimer.singleShot(int(timeout_s * 1000), loop.quit)
            loop.exec()
        return self.ok

    def _take_callbacks(self) -> list[Callable[[Self], None]]:
        """The callbacks waiting, handed over once (the job is done: later ones run at once)."""
        callbacks, self._then = self._then, []
        return callbacks
