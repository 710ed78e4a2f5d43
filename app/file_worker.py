"""The window's file work on one worker thread, so that nothing written or read holds up the GUI
thread (and with it the emergency stop on Esc and the robot's watchdog in the tick).

Jobs run one at a time in the order they were asked for, so a later save is never overwritten by
an earlier one that finishes late, and an open of a file being saved reads what was written.  The
work is a plain function; its result (or the exception it raised) comes back to the GUI thread
as a queued Qt signal, where the job's ``done`` callback runs.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from PySide6.QtCore import QObject, Qt, Signal

from app.worker_job import WorkerJob


class FileJob(WorkerJob):
    """One piece of file work: ``what`` it is (for messages) and the ``path`` it is about.

    ``done`` is set once its result is back on the GUI thread; ``ok`` says whether it succeeded,
    ``result`` holds what the work returned and ``error`` what it raised.
    """

    def __init__(self, what: str, path: Path | None = None):
        super().__init__()
        self.what = what
        self.path = path
        self.result: object = None
        self.error: Exception | None = None

    def wait(self, timeout_s: float = 60.0) -> bool:
        return super().wait(timeout_s)

    def finish(self, result: object, error: Exception | None) -> None:
        """Done with ``result`` or ``error`` (by the worker, or for a job made of other jobs)."""
        self.done, self.ok, self.result, self.error = True, error is None, result, error
        callbacks = self._take_callbacks()
        raised: Exception | None = None
        for callback in callbacks:  # every one runs (a waiter among them), the first error is raised after
            try:
                callback(self)
            except Exception as exc:  # raised again below
                raised = raised or exc
        if raised is not None:
            raise raised


class FileWorker(QObject):
    """Runs file jobs on one thread, in order; ``drained`` is emitted when none is left.

    Signals: ``drained()`` on the GUI thread once the last pending job's callbacks ran.
    """

    drained = Signal()
    _finished = Signal(object, object, object)  # job, result, error: from the worker thread

    def __init__(self, parent: QObject | None = None):
        super().__init__(parent)
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="window-files")
        self._pending: list[FileJob] = []
        self._finished.connect(self._on_finished, Qt.ConnectionType.QueuedConnection)

    @property
    def pending(self) -> list[FileJob]:
        """The jobs asked for and not yet done, oldest first."""
        return list(self._pending)

    def submit(self, job: FileJob, work: Callable[[], object]) -> FileJob:
        """Run ``work()`` on the worker thread after every job submitted before it."""
        self._pending.append(job)
        self._pool.submit(self._run, job, work)
        return job

    def _run(self, job: FileJob, work: Callable[[], object]) -> None:
        try:
            result, error = work(), None
        except Exception as exc:  # handed to the job's callbacks on the GUI thread, which tell or raise it
            result, error = None, exc
        self._finished.emit(job, result, error)

    def _on_finished(self, job: FileJob, result: object, error: Exception | None) -> None:
        self._pending.remove(job)
        try:
            job.finish(result, error)
        finally:
            if not self._pending:
                self.drained.emit()

    def close(self) -> None:
        """Finish what is queued and end the thread (the window closes once its saves are done)."""
        self._pool.shutdown(wait=True)
