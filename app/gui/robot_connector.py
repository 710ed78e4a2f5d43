"""The window's robot connections, opened and closed on one worker thread, so that a serial port's
open or a MuJoCo model's compile never holds up the GUI thread (and with it the emergency stop on
Esc and the robot's watchdog in the tick).

Connecting: the editor core makes a ``Connecting`` (``Editor.begin_connect``); the worker opens
it; its result comes back to the GUI thread as a queued Qt signal, where the core swaps it in
(``Editor.finish_connect``) and the robot it replaces is closed on the worker.  Until then the
connected robot keeps its safety layer, and Esc stops it and cancels the connection: what it
opened is closed, never used.  Disconnecting detaches the robot at once and closes it on the
worker.  Jobs run in the order asked for, so a robot is closed before a later one opens its port.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

from PySide6.QtCore import QCoreApplication, QEvent, QObject, Qt, Signal

from app.core.editor import Editor
from app.core.robot_session import Connecting
from app.gui.worker_job import WorkerJob
from robot.backend import BackendError


class ConnectJob(WorkerJob):
    """One connection asked for: ``done`` once it is over, then ``ok`` when its robot is the one
    connected, else ``error`` says why not (cancelled, or the backend's error)."""

    def __init__(self, connecting: Connecting):
        super().__init__()
        self.connecting = connecting
        self.error = ""

    def wait(self, timeout_s: float = 30.0) -> bool:
        return super().wait(timeout_s)

    def finish(self, ok: bool, error: str) -> None:
        self.error = error
        self._finished(ok)


class RobotConnector(QObject):
    """Connects and disconnects the editor's robot on a worker thread.

    Signals: ``failed(str)`` on the GUI thread when a connection could not be made (the reason).
    """

    failed = Signal(str)
    _opened = Signal(object, object, object)  # job, safety layer or None, BackendError or None: from the worker
    _ran = Signal(object)  # a callback to run on the GUI thread: from the worker

    def __init__(self, editor: Editor, parent: QObject | None = None):
        super().__init__(parent)
        self.editor = editor
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="robot-connect")
        self._closed = False
        self._opened.connect(self._on_opened, Qt.ConnectionType.QueuedConnection)
        self._ran.connect(self._on_ran, Qt.ConnectionType.QueuedConnection)

    def connect(self, spec: str) -> ConnectJob:
        """Start connecting ``spec``; BackendError at once for a wrong spec."""
        job = ConnectJob(self.editor.begin_connect(spec))
        self._pool.submit(self._open, job)
        return job

    def disconnect(self) -> None:
        """Disconnect the robot now (and cancel a connection under way); it is closed on the worker."""
        self._close_later(self.editor.robot_session.detach())

    def after_pending(self, callback: Callable[[], object]) -> None:
        """Call ``callback()`` on the GUI thread once every job asked for so far is done (a robot
        being closed has let go of its port)."""
        self._pool.submit(self._ran.emit, callback)

    def _on_ran(self, callback: Callable[[], object]) -> None:
        callback()

    def _open(self, job: ConnectJob) -> None:
        """(on the worker) Open the connection; the result goes to the GUI thread."""
        try:
            safety, error = job.connecting.open(), None
        except BackendError as exc:
            safety, error = None, exc
        self._opened.emit(job, safety, error)

    def _on_opened(self, job: ConnectJob, safety, error: BackendError | None) -> None:
        self._close_later(self.editor.finish_connect(job.connecting, safety))
        if error is not None:
            job.finish(False, str(error))
            if not job.connecting.cancelled.is_set():
                self.failed.emit(str(error))
        elif safety is None or job.connecting.cancelled.is_set():
            job.finish(False, f"connecting {job.connecting.spec} was cancelled")
        else:
            job.finish(True, "")

    def _close_later(self, safety) -> None:
        if safety is None:
            return
        if self._closed:  # the window is closing: no worker left
            safety.close()
        else:
            self._pool.submit(safety.close)

    def close(self) -> None:
        """Cancel a connection under way, finish what is queued (every robot opened is closed)."""
        self.editor.robot_session.cancel_connect()
        self._pool.shutdown(wait=True)
        self._closed = True
        QCoreApplication.sendPostedEvents(self, QEvent.Type.MetaCall)  # results not yet handled
