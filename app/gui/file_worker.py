"""The window's file work on one worker thread, so that nothing written or read holds up the GUI
thread (and with it the emergency stop on Esc and the robot's watchdog in the tick).

Jobs run one at a time in the order they were asked for, so a later save is never overwritten by
an earlier one that finishes late, and an open of a file being saved reads what was written.  The
work is a plain function (the window's motion file work is at the end of this module); its result
(or the exception it raised) comes back to the GUI thread as a queued Qt signal, where the job's
``done`` callback runs.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import TYPE_CHECKING

from PySide6.QtCore import QObject, Qt, Signal

from app.core.editor import SaveCopy
from app.gui.worker_job import WorkerJob
from robot.formats.atomic import write_atomic
from robot.motion import KeyframeMotion

if TYPE_CHECKING:
    from app.server.files import MotionFiles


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
        self.result, self.error = result, error
        self._finished(error is None)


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


# -- the work, on the worker thread ----------------------------------------------------------

def write_motion(files: MotionFiles, motion, path: Path, robot=None) -> None:
    """Write ``motion`` to ``path`` atomically in the file worker process, as the server does
    (formatting a long motion here would hold the interpreter lock, and with it the GUI thread,
    while it formats); MuJoCo keyframes, which need the robot model, here."""
    files.save_now(motion, path, robot)


def write_copy(files: MotionFiles, copy: SaveCopy, robot=None) -> str:
    """Write the copy of a document to its target; returns the target, resolved."""
    write_motion(files, copy.motion, copy.target, robot)
    return str(copy.target.resolve())


def write_autosave(files: MotionFiles, copy: SaveCopy, origin: Path | None) -> Path:
    """The autosave, and beside it the file the work belongs to (for the recovery)."""
    copy.target.parent.mkdir(parents=True, exist_ok=True)
    write_motion(files, copy.motion, copy.target)
    if origin is not None:
        write_atomic(copy.target.with_suffix(".origin"), str(origin.resolve()) + "\n")
    return copy.target


def remove_files(*paths: Path) -> None:
    for path in paths:
        path.unlink(missing_ok=True)


def read_motion(files: MotionFiles, path: Path, robot) -> tuple[object, str]:
    """(the motion in ``path`` for ``robot``, ready to be shown, the path resolved); a ValueError
    naming the file when it cannot be read, is too large or is not a motion for the robot."""
    motion = files.load_now(path, robot)
    if isinstance(motion, KeyframeMotion):  # its sampling table is built here, at its first sample: for
        motion.sample(0.0)  # 20k keyframes that is tens of milliseconds the GUI thread would spend
    return motion, str(path.resolve())


def read_autosave(files: MotionFiles, path: Path, robot) -> tuple[object, Path | None]:
    """(the autosaved motion, the file it belongs to or None)."""
    motion, _ = read_motion(files, path, robot)
    origin = path.with_suffix(".origin")
    try:
        original = Path(origin.read_text(encoding="utf-8").strip()) if origin.exists() else None
    except (OSError, UnicodeDecodeError):
        original = None
    return motion, original


def existing(paths: list[str]) -> list[str]:
    return [p for p in paths if Path(p).exists()]
