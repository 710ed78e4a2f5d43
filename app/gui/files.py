"""Document files of one editor window: new, open, save, save as, import/export (Webots .motion,
CSV), recent files, the unsaved-changes prompt, and autosave with crash recovery.

Nothing here reads or writes a file on the GUI thread, so a save or an open never holds up the
emergency stop (Esc) or the robot's watchdog: the GUI thread takes the editor's copy of the
document (``Editor.save_copy``, microseconds whatever its length) and a ``FileWorker`` writes it,
one job at a time in the order asked (a later save is never overwritten by an earlier one).  The
document is marked saved for the copy that was written (``Editor.saved``): edits made meanwhile
keep it unsaved, and a failed write leaves it unsaved and says which file could not be written.
Motion files are read and written in the server's file worker process
(``app.server.files.MotionFiles``: parsing or formatting a large JSON file here would hold the
interpreter lock for a long time), files larger than ``max_open_bytes`` refused by their size.
Closing waits for a pending save.

Autosave writes the motion every minute, while it has unsaved changes, to
``<data dir>/autosave/<name>.json``; a clean save or a clean exit removes it, so a file found
there at start-up is the work of a session that did not end cleanly, and recovery is offered.

Signals: ``message(str)`` for the status bar; ``recent_changed()`` when the recent files change.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING

from PySide6.QtCore import QObject, QSettings, Qt, QTimer, Signal
from PySide6.QtWidgets import QFileDialog, QMessageBox, QWidget

from app.core.editor import Editor, SaveCopy
from app.gui.file_worker import (
    FileJob,
    FileWorker,
    existing,
    read_autosave,
    read_motion,
    remove_files,
    write_autosave,
    write_copy,
)
from robot.recording import is_bundled

if TYPE_CHECKING:
    from app.server.files import MotionFiles

AUTOSAVE_MS = 60_000
MAX_RECENT = 10
MOTION_FILTER = ("Motions (*.json);;Webots motions (*.motion);;CSV (*.csv);;MuJoCo keyframes (*.xml);;"
                 "All files (*)")
EXPORT_FILTER = ("Webots motion (*.motion);;CSV (*.csv);;MuJoCo keyframes (*.xml);;"
                 "ROS 2 play_motion2 (*.yaml)")
IMPORT_FILTER = "Webots motion (*.motion);;CSV (*.csv);;MuJoCo keyframes (*.xml)"
TOLD = (OSError, ValueError)  # what a file job tells the user (InputError, the file worker's errors are ValueErrors)



def with_suffix(name: str, suffix: str) -> str:
    """``name`` ending in the document's ``suffix`` (".json", ".cpg.json"): "walk", "walk.json" and
    "walk.cpg" all become "walk.cpg.json" for a CPG."""
    stem = name.removesuffix(".json")
    return stem.removesuffix(suffix.removesuffix(".json")) + suffix

class DocumentFiles(QObject):
    message = Signal(str)
    recent_changed = Signal()

    def __init__(self, window: QWidget, editor: Editor, settings: QSettings, data_dir: Path,
                 ask: Callable[[str, str], QMessageBox.StandardButton] | None = None,
                 max_open_bytes: int | None = None):
        super().__init__(window)
        self.window = window
        self.editor = editor
        self.state = editor.state
        self.settings = settings
        self.autosave_dir = Path(data_dir) / "autosave"
        self.ask = ask or self._ask
        self.worker = FileWorker(self)
        self.worker.drained.connect(self._on_drained)
        self._max_open_bytes = max_open_bytes  # None: app.server.files.MAX_OPEN_BYTES
        self._motion_files: MotionFiles | None = None
        self._close_when_written = False
        self._recent = self._stored_recent()  # checked for files that are gone on the worker
        checked = list(self._recent)
        self._run(FileJob("recent files"), lambda: existing(checked),
                  lambda job: self._on_recent_checked(job, checked))
        self._timer = QTimer(self)
        self._timer.setInterval(AUTOSAVE_MS)
        self._timer.timeout.connect(self.autosave)
        self._timer.start()

    @property
    def motion_files(self) -> MotionFiles:
        """The reader and writer of motion files, made at the first file work (on the GUI thread:
        the jobs are given it made), so the window opens without importing it."""
        if self._motion_files is None:
            from app.server.files import MAX_OPEN_BYTES, MotionFiles

            limit = MAX_OPEN_BYTES if self._max_open_bytes is None else self._max_open_bytes
            self._motion_files = MotionFiles(limit)
        return self._motion_files

    def _run(self, job: FileJob, work: Callable[[], object], done: Callable[[FileJob], None]) -> FileJob:
        self.worker.submit(job, work)
        return job.then(done)

    # -- prompts -----------------------------------------------------------------------------

    def _ask(self, title: str, text: str) -> QMessageBox.StandardButton:
        buttons = QMessageBox.StandardButton
        return QMessageBox.question(self.window, title, text, buttons.Save | buttons.Discard | buttons.Cancel,
                                    buttons.Save)

    def _error(self, text: str) -> None:
        """Told in the status bar and in a box that does not take the keyboard: a failure that
        comes while the user works must not catch the Esc meant for the robot."""
        self.message.emit(text)
        box = QMessageBox(QMessageBox.Icon.Warning, "touchmotion", text, QMessageBox.StandardButton.Ok, self.window)
        box.setObjectName("file_error")
        box.setModal(False)
        box.setAttribute(Qt.WidgetAttribute.WA_ShowWithoutActivating)
        box.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose)
        box.show()

    def _failed(self, job: FileJob, doing: str) -> bool:
        """True (and the user told) when ``job`` failed as files can; other errors are raised."""
        if job.ok:
            return False
        if not isinstance(job.error, TOLD):
            raise job.error
        self._close_when_written = False
        exc = job.error
        detail = (exc.strerror or str(exc)) if isinstance(exc, OSError) else str(exc)
        where = "" if str(job.path) in detail else f" {job.path}"
        kept = " (the motion is kept in the window, unsaved)" if doing == "save" else ""
        self._error(f"Could not {doing}{where}: {detail}{kept}")
        return True

    @property
    def dirty(self) -> bool:
        return self.editor.dirty

    def maybe_save(self, then: Callable[[], object]) -> None:
        """Call ``then()`` once it is fine to drop the document: it has no unsaved changes, the user
        said discard, or the save the user asked for here was written (edits made while it was
        written are asked about again)."""
        if not self.dirty:
            then()
            return
        answer = self.ask("Unsaved changes", f"Save the changes to {self.display_name()}?")
        if answer == QMessageBox.StandardButton.Discard:
            then()
        elif answer == QMessageBox.StandardButton.Save:
            job = self.save()
            if job is not None:
                job.then(lambda done: done.ok and self.maybe_save(then))

    def display_name(self) -> str:
        return self.state.path.name if self.state.path else "untitled"

    # -- document ----------------------------------------------------------------------------

    def new(self) -> None:
        self.maybe_save(lambda: self._new(self.editor.new))

    def new_cpg(self) -> None:
        """File → New CPG motion: the resting network of the robot, to be shaped by touches."""
        self.maybe_save(lambda: self._new(self.editor.new_cpg))

    def _new(self, make: Callable[[], None]) -> None:
        self.remove_autosave()
        make()

    def open_dialog(self) -> None:
        self.maybe_save(lambda: self._open_chosen("Open motion", MOTION_FILTER))

    def import_dialog(self) -> None:
        self.maybe_save(lambda: self._open_chosen("Import motion", IMPORT_FILTER))

    def open_recent(self, path: str) -> None:
        self.maybe_save(lambda: self.open_path(Path(path)))

    def _open_chosen(self, title: str, kinds: str) -> None:
        name, _ = QFileDialog.getOpenFileName(self.window, title, self._last_dir(), kinds)
        if name:
            self.open_path(Path(name))

    def open_path(self, path: Path) -> FileJob:
        """Read ``path`` (JSON, Webots, CSV or MuJoCo keyframes) for this robot on the worker and
        make it the document; errors are shown, not raised.  Imported formats become a new JSON
        document."""
        path = Path(path)
        before = self.state.revision
        self.message.emit(f"Opening {path.name}…")
        return self._run(FileJob("open", path), partial(read_motion, self.motion_files, path, self.state.robot),
                         lambda job: self._on_read(job, before))

    def _on_read(self, job: FileJob, before: tuple[int, int]) -> None:
        if self._failed(job, "open"):
            return
        motion, resolved = job.result
        if self.state.revision != before:  # changed while the file was read: asked about again
            self.maybe_save(lambda: self._open_loaded(job.path, motion, resolved))
        else:
            self._open_loaded(job.path, motion, resolved)

    def _open_loaded(self, path: Path, motion, resolved: str) -> None:
        previous = self.autosave_path()
        self.editor.open_loaded(path, motion)
        self.remove_autosave(previous)
        self.add_recent(resolved)
        self.message.emit(f"Opened {path.name}")

    def save(self) -> FileJob | None:
        """Save to the document's file (Save As for a new one); None when no file was chosen."""
        if self.state.path is None:
            return self.save_as()
        return self.save_to(self.state.path)

    def save_as_start(self) -> str:
        """Where Save As starts: the document's file name in its folder (a bundled motion's name
        in the last folder used, not among the program's files); a new document's motion name."""
        path = self.state.path
        if path is not None:
            folder = self._last_dir(users_only=True) if is_bundled(path) else str(path.parent)
            return str(Path(folder) / path.name)
        suffix = self.state.document.suffix
        name = str(getattr(self.state.motion, "name", "") or "untitled")
        return str(Path(self._last_dir(users_only=True)) / f"{name}{suffix}")

    def save_as(self) -> FileJob | None:
        document = self.state.document
        name, _ = QFileDialog.getSaveFileName(self.window, "Save motion", self.save_as_start(),
                                              f"{document.files} (*{document.suffix})")
        if not name:
            return None
        return self.save_to(Path(with_suffix(name, document.suffix)))

    def save_to(self, path: Path) -> FileJob:
        """Write the document as it is now to ``path`` on the worker; once written, it is saved
        there (unless it was edited meanwhile)."""
        copy = self.editor.save_copy(path)
        autosaved = self.autosave_path()
        self.message.emit(f"Saving {copy.target.name}…")
        return self._run(FileJob("save", copy.target), partial(write_copy, self.motion_files, copy),
                         lambda job: self._on_written(job, copy, autosaved))

    def _on_written(self, job: FileJob, copy: SaveCopy, autosaved: Path) -> None:
        if self._failed(job, "save"):
            return
        self.editor.saved(copy.target, copy.revision, copy.document)
        self.add_recent(job.result)
        if not self.dirty:
            self.remove_autosave(autosaved)
        self.message.emit(f"Saved {copy.target.name}" + (" (edited since: unsaved)" if self.dirty else ""))

    def export_dialog(self) -> None:
        name, chosen = QFileDialog.getSaveFileName(self.window, "Export motion", self._last_dir(), EXPORT_FILTER)
        if name:
            suffix = next((s for key, s in ((".csv", ".csv"), ("keyframes", ".xml"), ("ros", ".yaml"))
                           if key in chosen.lower()), ".motion")
            self.export_to(Path(name) if Path(name).suffix else Path(name + suffix))

    def export_to(self, path: Path) -> FileJob:
        copy, robot = self.editor.save_copy(path), self.state.robot
        return self._run(FileJob("export", path), partial(write_copy, self.motion_files, copy, robot),
                         self._on_exported)

    def _on_exported(self, job: FileJob) -> None:
        if not self._failed(job, "export"):
            self.message.emit(f"Exported {job.path.name}")

    # -- recent files ------------------------------------------------------------------------

    def _stored_recent(self) -> list[str]:
        value = self.settings.value("recent_files", [])
        return [value] if isinstance(value, str) else list(value or [])

    def _on_recent_checked(self, job: FileJob, checked: list[str]) -> None:
        if not self._failed(job, "check the recent files"):
            self._recent = [p for p in self._recent if p in job.result or p not in checked]
            self.recent_changed.emit()

    def recent(self) -> list[str]:
        """The recent files, newest first (those found gone at start-up left out)."""
        return list(self._recent)

    def add_recent(self, resolved: str) -> None:
        """Put the file ``resolved`` (an absolute path) first among the recent files."""
        self._recent = ([resolved] + [p for p in self._recent if p != resolved])[:MAX_RECENT]
        self.settings.setValue("recent_files", self._recent)
        self.recent_changed.emit()

    def _last_dir(self, users_only: bool = False) -> str:
        """The folder of the last file opened or saved (``users_only``: of the user's, not a bundled one)."""
        recent = [p for p in self.recent() if not (users_only and is_bundled(Path(p)))]
        return str(Path(recent[0]).parent) if recent else str(Path.cwd())

    # -- autosave and recovery ---------------------------------------------------------------

    def autosave_path(self) -> Path:
        name = self.state.path.name if self.state.path else f"untitled{self.state.document.suffix}"
        return self.autosave_dir / name  # the suffix says which kind it is when it is recovered

    def autosave(self) -> FileJob | None:
        """Write the unsaved motion to the autosave folder on the worker; None when there is nothing
        to save, or an autosave is still being written."""
        if not self.dirty or any(job.what == "autosave" for job in self.worker.pending):
            return None
        copy = self.editor.save_copy(self.autosave_path())
        origin = self.state.path  # where the work belongs, for the recovery
        return self._run(FileJob("autosave", copy.target), partial(write_autosave, self.motion_files, copy, origin),
                         self._on_autosaved)

    def _on_autosaved(self, job: FileJob) -> None:
        if not job.ok and isinstance(job.error, TOLD):
            self.message.emit(f"Autosave failed: {getattr(job.error, 'strerror', None) or job.error}")
        elif not job.ok:
            raise job.error

    def remove_autosave(self, path: Path | None = None) -> FileJob:
        """Remove the autosave (of the document now, or ``path``), after what is being written."""
        path = path or self.autosave_path()
        return self._run(FileJob("remove autosave", path),
                         lambda: remove_files(path, path.with_suffix(".origin")), self._on_removed)

    def _on_removed(self, job: FileJob) -> None:
        self._failed(job, "remove the autosave")

    def recoverable(self) -> list[Path]:
        return sorted(self.autosave_dir.glob("*.json")) if self.autosave_dir.exists() else []

    def offer_recovery(self) -> bool:
        """At start-up: offer to restore an autosaved motion from a session that did not end cleanly."""
        for path in self.recoverable():
            buttons = QMessageBox.StandardButton
            answer = QMessageBox.question(
                self.window, "Recover unsaved work",
                f"A previous session ended with unsaved changes ({path.name}). Restore them?",
                buttons.Yes | buttons.No, buttons.Yes)
            if answer == buttons.Yes:
                self.recover(path)
                return True
            self.remove_autosave(path)
        return False

    def recover(self, path: Path) -> FileJob:
        """Read the autosave ``path`` on the worker and restore it as unsaved work of its file; the
        job returned is done once the autosave is removed (only after the work is in the window)."""
        recovered = FileJob("recover", path)
        self._run(FileJob("read the autosave", path), partial(read_autosave, self.motion_files, path, self.state.robot),
                  lambda job: self._on_recovered(job, recovered))
        return recovered

    def _on_recovered(self, job: FileJob, recovered: FileJob) -> None:
        if self._failed(job, "recover"):
            recovered.finish(None, job.error)
            return
        motion, original = job.result
        self.editor.restore_document(motion, original)  # the work of that file, unsaved
        self.remove_autosave(job.path).then(lambda removed: recovered.finish(original, removed.error))

    # -- closing -----------------------------------------------------------------------------

    def ready_to_close(self) -> bool:
        """True when the window may close now.  A save still being written is waited for (the
        status bar says so, and the window closes once it is written); unsaved changes are asked
        about first."""
        writing = [job for job in self.worker.pending if job.what in ("save", "autosave", "export")]
        if writing:
            self._close_when_written = True
            self.message.emit(f"Closing once {writing[-1].path.name} is written…")
            return False
        if not self.dirty:
            return True
        answer = self.ask("Unsaved changes", f"Save the changes to {self.display_name()}?")
        if answer == QMessageBox.StandardButton.Discard:
            return True
        if answer == QMessageBox.StandardButton.Save and self.save() is not None:
            self._close_when_written = True
            self.message.emit(f"Closing once {self.display_name()} is saved…")
        return False

    def _on_drained(self) -> None:
        if self._close_when_written:  # cleared by a failure: the user decides what to do then
            self._close_when_written = False
            QTimer.singleShot(0, self.window.close)

    def close(self) -> None:
        """The window closes: finish the queued jobs (removing files), end the worker and reader."""
        self._timer.stop()
        self.worker.close()
        if self._motion_files is not None:
            self._motion_files.close()
