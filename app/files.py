"""Document files of one editor window: new, open, save, save as, import/export (Webots .motion,
CSV), recent files, the unsaved-changes prompt, and autosave with crash recovery.

Autosave writes the motion every minute, while it has unsaved changes, to
``<data dir>/autosave/<name>.json``; a clean save or a clean exit removes it, so a file found
there at start-up is the work of a session that did not end cleanly, and recovery is offered.

The document itself (open, save, dirty) is the editor core's; this is its Qt face.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from PySide6.QtCore import QObject, QSettings, QTimer
from PySide6.QtWidgets import QFileDialog, QMessageBox, QWidget

from app.core.documents import CPG_SUFFIX
from app.core.editor import Editor
from robot.atomic import write_atomic
from robot.errors import InputError
from robot.motion_io import load_motion, save_motion
from robot.recording import is_bundled

AUTOSAVE_MS = 60_000
MAX_RECENT = 10
MOTION_FILTER = ("Motions (*.json);;Webots motions (*.motion);;CSV (*.csv);;MuJoCo keyframes (*.xml);;"
                 "All files (*)")
EXPORT_FILTER = ("Webots motion (*.motion);;CSV (*.csv);;MuJoCo keyframes (*.xml);;"
                 "ROS 2 play_motion2 (*.yaml)")
IMPORT_FILTER = "Webots motion (*.motion);;CSV (*.csv);;MuJoCo keyframes (*.xml)"


class DocumentFiles(QObject):
    def __init__(self, window: QWidget, editor: Editor, settings: QSettings, data_dir: Path,
                 ask: Callable[[str, str], QMessageBox.StandardButton] | None = None):
        super().__init__(window)
        self.window = window
        self.editor = editor
        self.state = editor.state
        self.settings = settings
        self.autosave_dir = Path(data_dir) / "autosave"
        self.ask = ask or self._ask
        self._timer = QTimer(self)
        self._timer.setInterval(AUTOSAVE_MS)
        self._timer.timeout.connect(self.autosave)
        self._timer.start()

    # -- prompts -----------------------------------------------------------------------------

    def _ask(self, title: str, text: str) -> QMessageBox.StandardButton:
        buttons = QMessageBox.StandardButton
        return QMessageBox.question(self.window, title, text, buttons.Save | buttons.Discard | buttons.Cancel,
                                    buttons.Save)

    def _error(self, text: str) -> None:
        QMessageBox.warning(self.window, "touchmotion", text)

    @property
    def dirty(self) -> bool:
        return self.editor.dirty

    def maybe_save(self) -> bool:
        """True when it is fine to drop the document (saved, or the user said discard)."""
        if not self.dirty:
            return True
        answer = self.ask("Unsaved changes", f"Save the changes to {self.display_name()}?")
        if answer == QMessageBox.StandardButton.Save:
            return self.save()
        return answer == QMessageBox.StandardButton.Discard

    def display_name(self) -> str:
        return self.state.path.name if self.state.path else "untitled"

    # -- document ----------------------------------------------------------------------------

    def new(self) -> None:
        if self.maybe_save():
            self.remove_autosave()
            self.editor.new()

    def new_cpg(self) -> None:
        """File → New CPG motion: the resting network of the robot, to be shaped by touches."""
        if self.maybe_save():
            self.remove_autosave()
            self.editor.new_cpg()

    def open_dialog(self) -> None:
        if not self.maybe_save():
            return
        name, _ = QFileDialog.getOpenFileName(self.window, "Open motion", self._last_dir(), MOTION_FILTER)
        if name:
            self.open_path(Path(name))

    def open_path(self, path: Path) -> bool:
        """Load ``path`` (JSON, Webots or CSV) for this robot; errors are shown, not raised."""
        previous = self.autosave_path()
        try:
            self.editor.open(path)  # imported formats become a new JSON document
        except InputError as exc:
            self._error(str(exc))
            return False
        previous.unlink(missing_ok=True)
        self.add_recent(path)
        return True

    def save(self) -> bool:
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
        suffix = CPG_SUFFIX if self.state.is_cpg else ".json"
        name = str(getattr(self.state.motion, "name", "") or "untitled")
        return str(Path(self._last_dir(users_only=True)) / f"{name}{suffix}")

    def save_as(self) -> bool:
        suffix, kind = (CPG_SUFFIX, "CPG motions") if self.state.is_cpg else (".json", "Motions")
        name, _ = QFileDialog.getSaveFileName(self.window, "Save motion", self.save_as_start(),
                                              f"{kind} (*{suffix})")
        if not name:
            return False
        if self.state.is_cpg:
            name = name.removesuffix(".json")
            name = name if name.endswith(".cpg") else name + ".cpg"
        path = Path(name) if name.endswith(".json") else Path(name + ".json")
        return self.save_to(path)

    def save_to(self, path: Path) -> bool:
        previous = self.autosave_path()
        try:
            self.editor.save(path)
        except (OSError, InputError) as exc:  # a CPG's writer names the file in an InputError
            self._error(f"{path}: could not save: {getattr(exc, 'strerror', None) or exc}")
            return False
        previous.unlink(missing_ok=True)
        self.remove_autosave()
        self.add_recent(path)
        return True

    def import_dialog(self) -> None:
        if not self.maybe_save():
            return
        name, _ = QFileDialog.getOpenFileName(self.window, "Import motion", self._last_dir(), IMPORT_FILTER)
        if name:
            self.open_path(Path(name))

    def export_dialog(self) -> None:
        name, chosen = QFileDialog.getSaveFileName(self.window, "Export motion", self._last_dir(), EXPORT_FILTER)
        if name:
            suffix = next((s for key, s in ((".csv", ".csv"), ("keyframes", ".xml"), ("ros", ".yaml"))
                           if key in chosen.lower()), ".motion")
            self.export_to(Path(name) if Path(name).suffix else Path(name + suffix))

    def export_to(self, path: Path) -> bool:
        try:
            save_motion(self.state.motion, path, self.state.robot)
        except (OSError, InputError) as exc:
            self._error(f"{path}: could not export: {getattr(exc, 'strerror', None) or exc}")
            return False
        return True

    # -- recent files ------------------------------------------------------------------------

    def recent(self) -> list[str]:
        value = self.settings.value("recent_files", [])
        items = [value] if isinstance(value, str) else list(value or [])
        return [p for p in items if Path(p).exists()]

    def add_recent(self, path: Path) -> None:
        items = [str(Path(path).resolve())] + [p for p in self.recent() if p != str(Path(path).resolve())]
        self.settings.setValue("recent_files", items[:MAX_RECENT])

    def _last_dir(self, users_only: bool = False) -> str:
        """The folder of the last file opened or saved (``users_only``: of the user's, not a bundled one)."""
        recent = [p for p in self.recent() if not (users_only and is_bundled(Path(p)))]
        return str(Path(recent[0]).parent) if recent else str(Path.cwd())

    # -- autosave and recovery ---------------------------------------------------------------

    def autosave_path(self) -> Path:
        if self.state.is_cpg:  # the suffix says which kind it is when it is recovered
            return self.autosave_dir / (self.state.path.name if self.state.path else f"untitled{CPG_SUFFIX}")
        stem = self.state.path.stem if self.state.path else "untitled"
        return self.autosave_dir / f"{stem}.json"

    def autosave(self) -> Path | None:
        """Write the unsaved motion to the autosave folder; None when there is nothing to save."""
        if not self.dirty:
            return None
        self.autosave_dir.mkdir(parents=True, exist_ok=True)
        path = self.autosave_path()
        try:
            save_motion(self.state.motion, path)
            if self.state.path is not None:  # where the work belongs, for the recovery
                write_atomic(path.with_suffix(".origin"), str(self.state.path.resolve()) + "\n")
        except (OSError, InputError) as exc:
            self.window.statusBar().showMessage(f"Autosave failed: {exc.strerror or exc}", 8000)
            return None
        return path

    def remove_autosave(self) -> None:
        path = self.autosave_path()
        path.unlink(missing_ok=True)
        path.with_suffix(".origin").unlink(missing_ok=True)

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
                return self.recover(path)
            path.unlink(missing_ok=True)
            path.with_suffix(".origin").unlink(missing_ok=True)
        return False

    def recover(self, path: Path) -> bool:
        try:
            motion = load_motion(path, self.state.robot.joint_names, self.state.robot)
        except InputError as exc:
            self._error(f"Could not recover: {exc}")
            return False
        origin = path.with_suffix(".origin")
        try:
            original = Path(origin.read_text(encoding="utf-8").strip()) if origin.exists() else None
        except (OSError, UnicodeDecodeError):
            original = None
        self.editor.restore_document(motion, original)  # the work of that file, unsaved
        path.unlink(missing_ok=True)
        origin.unlink(missing_ok=True)
        return True
