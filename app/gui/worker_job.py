"""A job handed to a GUI-side worker thread (``app.gui.file_worker``, ``app.gui.robot_connector``): it is
``done`` once its result is back on the GUI thread, and callbacks wait for that.  Subclasses say
what a result is; their ``finish`` keeps it and calls ``_finished``.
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

    def _finished(self, ok: bool) -> None:
        """Done (``ok``: it succeeded): every callback waiting runs once, a waiter among them, even
        when one raises; the first error is raised after.  Later callbacks run at once."""
        self.done, self.ok = True, ok
        callbacks, self._then = self._then, []
        raised: Exception | None = None
        for callback in callbacks:
            try:
                callback(self)
            except Exception as exc:  # raised again below
                raised = raised or exc
        if raised is not None:
            raise raised
