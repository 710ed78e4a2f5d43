"""TeachController: the pedal key, the evdev foot pedal and the user dialogs, in Qt; what they do
is the editor core's (``Editor.pedal_down`` / ``pedal_up``, ``Teaching``).

The pedal is a key held down (default F9; most USB foot pedals emulate a key): key down enters
touch-meaning provision mode, key up leaves it.  The key is read by an application-wide event
filter, so it works whichever widget has the focus.  A held key auto-repeats, and Qt marks only
some repeats as repeats: a release followed by a press within ``REPEAT_GAP_MS`` is the key still
held, so the pedal goes up only when the key has stayed up that long.  A short tap of the pedal (held
less than ``PEDAL_TAP_S`` by the window system's times of the key events when it gives them, else
by the editor's clock; moving nothing) shows the next alternative meaning of the last touch instead
(``Editor.next_alternative``); the release of a longer press, or of one during which the sliders
moved, keeps what is on show.

A user's meanings (up to 100k examples) are loaded on a worker thread, with the progress in the
status bar; the pedal waits until they are in.  Importing and exporting meanings run on a file
worker of their own (``app.gui.file_worker``; a 100k import takes seconds, and a motion save should
not wait behind it): the store's connection may be used from there, as its statements run under
its lock, and an import holds that lock for one chunk of rows at a time, so teaching on the GUI
thread goes on and each taught meaning is committed as it is taught (``MeaningStore.import_user``).

Starting from other users' meanings (Users menu): the choice is remembered in the store for the
user (``Teaching.choose_prior``) and the user loaded again; the users nearest to the user are
ranked on a worker thread (``Teaching.rank_nearest``), and what was chosen is told with the errors
that chose it.

Signals:
    message(str)
    loading(int, int)   meanings loaded so far and in all (0, 0 when done)
"""

from __future__ import annotations

import contextlib
import threading
from pathlib import Path

from PySide6.QtCore import QEvent, QObject, QSettings, QTimer, Signal
from PySide6.QtGui import QKeySequence
from PySide6.QtWidgets import QFileDialog, QInputDialog, QMenu, QMessageBox, QWidget

from app.core.editor import Editor
from app.core.teaching import DEFAULT_METHOD, DEFAULT_USER
from app.gui.file_worker import FileJob, FileWorker
from interpret.methods import METHODS
from interpret.shared_meanings import NEAREST_MIN_EXAMPLES, PriorChoice
from interpret.store import MeaningStoreError
from interpret.taught_example import meanings
from robot.pedal import EvdevPedal

DEFAULT_PEDAL_KEY = "F9"
REPEAT_GAP_MS = 120  # longer than any keyboard's auto-repeat interval (typically 25-50 ms)


def pedal_key_from_settings(settings: QSettings) -> int:
    key = QKeySequence(str(settings.value("teach/pedal_key", DEFAULT_PEDAL_KEY) or DEFAULT_PEDAL_KEY))
    return key[0].key() if key.count() else QKeySequence(DEFAULT_PEDAL_KEY)[0].key()


def method_key(user: str) -> str:
    return f"teach/method/{user}"


def method_from_settings(settings: QSettings, user: str) -> str:
    method = str(settings.value(method_key(user), DEFAULT_METHOD) or DEFAULT_METHOD)
    return method if method in METHODS else DEFAULT_METHOD


class TeachController(QObject):
    message = Signal(str)
    loading = Signal(int, int)
    pedal_problem = Signal(str)  # why the pedal device cannot be read ("" when it can, or none is set)
    _pedal_event = Signal(bool)  # from the evdev reader's thread to the GUI thread (queued)
    _pedal_error = Signal(str)
    _loaded = Signal(object)  # (token, LoadedUser) from the loader thread
    _progress = Signal(int, int)
    _ranked = Signal(object)  # (token, user, NearestRanking or the MeaningStoreError) from the ranking thread

    def __init__(self, window: QWidget, editor: Editor, settings: QSettings):
        super().__init__(window)
        self.window = window
        self.editor = editor
        self.settings = settings
        self.pedal_key = pedal_key_from_settings(settings)
        self.key_held = False
        self._release = QTimer(self)
        self._release.setSingleShot(True)
        self._release.setInterval(REPEAT_GAP_MS)
        self._release.timeout.connect(self._on_key_really_released)
        self._pedal_event.connect(self._on_pedal)
        self._pressed_s = 0.0  # when the pedal (key or device) went down, by the editor's clock
        self._key_pressed_ms = self._key_released_ms = 0  # the pedal key's events, by the window system's clock
        self._pedal_error.connect(self._on_pedal_error)
        self._loaded.connect(self._on_loaded)
        self._progress.connect(self.loading.emit)
        self._ranked.connect(self._on_ranked)
        self.ranking = False  # the users nearest to the current user are being ranked
        self._rank_token = 0
        self._prior_actions: dict = {}  # the Users menu's (add_prior_actions)
        self._load_token = 0
        self.files = FileWorker(self)  # meanings import and export
        self.pedal_device: EvdevPedal | None = None
        self.open_pedal_device(str(settings.value("teach/pedal_device", "") or ""))

    # -- the pedal ---------------------------------------------------------------------------

    def open_pedal_device(self, device: str) -> None:
        """Read the pedal from a Linux input device (e.g. /dev/input/by-id/...-event-kbd); '' = none."""
        if self.pedal_device is not None:
            self.pedal_device.stop()
            self.pedal_device = None
        self.pedal_problem.emit("")
        if device:
            self.pedal_device = EvdevPedal(device, lambda: self._pedal_event.emit(True),
                                           lambda: self._pedal_event.emit(False),
                                           on_error=self._pedal_error.emit).start()
            if self.pedal_device.error:
                self.pedal_problem.emit(self.pedal_device.error)

    def set_pedal_key(self, key: int) -> None:
        if self.key_held:
            self._on_key_really_released()
        self.pedal_key = key

    def pedal_device_error(self) -> str:
        return self.pedal_device.error if self.pedal_device is not None else ""

    def _on_pedal_error(self, text: str) -> None:
        self.message.emit(f"Pedal: {text}")
        self.pedal_problem.emit(text)

    def eventFilter(self, watched, event) -> bool:
        kind = event.type()
        if kind in (QEvent.Type.KeyPress, QEvent.Type.KeyRelease) and event.key() == self.pedal_key:
            if kind == QEvent.Type.KeyPress:
                self._release.stop()  # a repeat (marked or not): still held
                if not self.key_held:
                    self.key_held = True
                    self._key_pressed_ms, self._key_released_ms = event.timestamp(), 0
                    self._on_pedal(True)
            elif not event.isAutoRepeat():
                self._key_released_ms = event.timestamp()
                self._release.start()
            return True
        return False

    def _on_key_really_released(self) -> None:
        self.key_held = False
        pressed_ms, released_ms = self._key_pressed_ms, self._key_released_ms
        # the window system's times of the key events: a busy GUI thread does not lengthen the press
        held_s = (released_ms - pressed_ms) / 1000 if 0 < pressed_ms <= released_ms else None
        self._on_pedal(False, REPEAT_GAP_MS / 1000, held_s)

    def _on_pedal(self, down: bool, late_s: float = 0.0, held_s: float | None = None) -> None:
        """The pedal went down, or up ``late_s`` ago (after ``held_s``, when known): a tap shows
        the next alternative, the end of a longer press leaves provision."""
        now_s = self.editor.clock()
        if down:
            self._pressed_s = now_s
            self.editor.pedal_down()
            return
        self.editor.pedal_released(now_s - late_s - self._pressed_s if held_s is None else held_s)

    def set_teach(self, on: bool) -> None:
        """Pedal down (True) or up: the Teach toggle, and the evdev pedal's events."""
        if on:
            self.editor.pedal_down()
        else:
            self.editor.pedal_up()

    def toggle_teach(self) -> None:
        self.set_teach(not self.editor.teaching.active)

    # -- users -------------------------------------------------------------------------------

    def load_user(self, user: str, method: str | None = None) -> None:
        """Load ``user``'s meanings (with ``method``, else the one remembered for them) on a worker
        thread; the editor switches to them when they are in."""
        if self.editor.teaching.active:
            self.editor.pedal_up()
        self._load_token += 1
        token, teaching = self._load_token, self.editor.teaching
        method = method or method_from_settings(self.settings, user)
        teaching.loading = True
        self.loading.emit(0, 1)

        def progress(done: int, total: int) -> None:
            with contextlib.suppress(RuntimeError):  # the window closed while the meanings loaded
                self._progress.emit(done, total)

        def run() -> None:
            loaded = teaching.load_user(user, method, progress=progress)
            with contextlib.suppress(RuntimeError):  # the window closed meanwhile: nobody to tell
                self._loaded.emit((token, loaded))

        threading.Thread(target=run, name="load meanings", daemon=True).start()

    def _on_loaded(self, payload) -> None:
        token, loaded = payload
        if token != self._load_token:
            return  # a later choice superseded this load
        teaching = self.editor.teaching
        teaching.loading = False
        teaching.use_user(loaded)
        self.loading.emit(0, 0)
        known = meanings(loaded.interpreter.n_examples)
        note = teaching.prior_note()
        self.message.emit(f"User {loaded.user}: {known} ({loaded.method} interpreter)" + (f". {note}" if note else ""))

    def select_user(self, user: str) -> None:
        self.settings.setValue("teach/user", user)
        self.load_user(user)

    def set_method(self, method: str) -> None:
        """The current user's interpreter method, remembered for them."""
        user = self.editor.teaching.user
        self.settings.setValue(method_key(user), method)
        if method != self.editor.teaching.method:
            self.load_user(user, method)

    def new_user(self) -> None:
        name, ok = QInputDialog.getText(self.window, "New user", "Name of the new user:")
        if ok and name.strip() and self._guard(lambda: self.editor.teaching.store.create_user(name.strip())):
            self.select_user(name.strip())

    def rename_user(self) -> None:
        teaching = self.editor.teaching
        old = teaching.user
        name, ok = QInputDialog.getText(self.window, "Rename user", f"New name for {old}:", text=old)
        if ok and name.strip() and name.strip() != old and self._guard(
                lambda: teaching.store.rename_user(old, name.strip())):
            teaching.user = name.strip()
            self.settings.setValue("teach/user", teaching.user)
            teaching.user_changed.emit(teaching.user)

    def delete_user(self) -> None:
        teaching = self.editor.teaching
        user = teaching.user
        count = teaching.interpreter.n_examples
        answer = QMessageBox.question(self.window, "Delete user",
                                      f"Delete {user} and their {count} taught meanings? This cannot be undone.")
        if answer == QMessageBox.StandardButton.Yes and self._guard(lambda: teaching.store.delete_user(user)):
            remaining = teaching.users()
            self.select_user(remaining[0] if remaining else DEFAULT_USER)

    def export_user(self) -> None:
        teaching = self.editor.teaching
        name, _ = QFileDialog.getSaveFileName(self.window, "Export meanings", f"{teaching.user}.json",
                                              "JSON (*.json);;CSV (*.csv)")
        if name:
            self.export_to(teaching.user, Path(name))

    def export_to(self, user: str, path: Path) -> FileJob:
        """Write ``user``'s meanings to ``path`` on the file worker; told when written."""
        store = self.editor.teaching.store
        self.message.emit(f"Exporting the meanings of {user} to {path}…")
        job = self.files.submit(FileJob("export meanings", path), lambda: store.export_user(user, path))
        return job.then(self._on_exported)

    def _on_exported(self, job: FileJob) -> None:
        if job.ok:
            self.message.emit(f"Exported {meanings(job.result)} to {job.path}")
        elif isinstance(job.error, (MeaningStoreError, ValueError, OSError)):
            QMessageBox.warning(self.window, "Export meanings", str(job.error))
        else:
            raise job.error

    def import_user(self) -> None:
        """Users → Import meanings…: a file, then whose meanings they become (asked: the current
        user's, or the user the file names, a CSV's file name)."""
        name, _ = QFileDialog.getOpenFileName(self.window, "Import meanings", "", "JSON (*.json);;CSV (*.csv)")
        if not name:
            return
        current = self.editor.teaching.user
        choices = [f"the user the file names (for a CSV: {Path(name).stem})", f"{current} (the current user)"]
        choice, ok = QInputDialog.getItem(self.window, "Import meanings", "Add the meanings to:", choices, 0, False)
        if ok:
            self.import_from(Path(name), current if choice == choices[1] else None)

    def import_from(self, path: Path, user: str | None = None) -> FileJob:
        """Add the meanings of ``path`` to ``user`` (None: the file's own) on the file worker; their
        user is selected once they are in."""
        store = self.editor.teaching.store
        self.message.emit(f"Importing the meanings of {path}…")
        job = self.files.submit(FileJob("import meanings", path), lambda: store.import_user(path, user))
        return job.then(self._on_imported)

    def _on_imported(self, job: FileJob) -> None:
        if job.ok:
            user, count = job.result
            if user != self.editor.teaching.user:
                self.select_user(user)
            else:
                self.load_user(user, self.editor.teaching.method)  # its interpreter, with the new meanings
            self.message.emit(f"Imported {meanings(count)} for {user}")
        elif isinstance(job.error, (MeaningStoreError, OSError)):
            self.message.emit(f"Meanings not imported: {job.error}")  # in View → Messages too
            QMessageBox.warning(self.window, "Import meanings", str(job.error))
        else:
            raise job.error

    # -- other users' meanings -------------------------------------------------------------

    def add_prior_actions(self, menu: QMenu) -> None:
        """The Users menu's actions for starting from other users' meanings (``update_prior_actions``
        enables them as things are when the menu opens)."""
        self._prior_actions = {
            "user": menu.addAction("&Start from another user's meanings…", self.start_from_user),
            "nearest": menu.addAction("Start from the users &nearest to me", self.start_from_nearest),
            "none": menu.addAction("Use &no other user's meanings", self.use_no_prior),
        }
        self._prior_actions["nearest"].setToolTip(f"Once you have taught {NEAREST_MIN_EXAMPLES} meanings: the other "
                                                  "users whose meanings best predict yours (their errors are told)")
        self.update_prior_actions()

    def update_prior_actions(self) -> None:
        teaching = self.editor.teaching
        actions = self._prior_actions
        others = bool(teaching.prior_candidates())
        actions["user"].setEnabled(others)
        actions["nearest"].setEnabled(others and teaching.can_rank_nearest() and not self.ranking)
        actions["none"].setEnabled(teaching.prior is not None)
        actions["none"].setText("Use &no other user's meanings" + (
            f" (now {', '.join(teaching.prior.users)})" if teaching.prior is not None else ""))

    def start_from_user(self) -> None:
        """Users → Start from another user's meanings…: pick a user of the same robot."""
        teaching = self.editor.teaching
        others = teaching.prior_candidates()
        if not others:
            self.message.emit(f"No other user has meanings for {teaching.state.robot.name} to start from")
            return
        labels = [f"{user} ({meanings(count)})" for user, count in others]
        now = teaching.prior.users[0] if teaching.prior is not None and teaching.prior.how == "user" else None
        first = next((k for k, (user, _) in enumerate(others) if user == now), 0)
        label, ok = QInputDialog.getItem(
            self.window, "Start from another user's meanings",
            f"Whose meanings should answer the touches {teaching.user} has not taught?\n"
            f"Their meanings stay theirs: your own teaching takes over where it differs.", labels, first, False)
        if ok:
            self.start_from(PriorChoice("user", (others[labels.index(label)][0],)))

    def start_from(self, choice: PriorChoice | None) -> bool:
        """Remember ``choice`` for the current user (None: their own meanings only) and load them again."""
        teaching = self.editor.teaching
        if not teaching.choose_prior(choice):
            return False
        self.load_user(teaching.user, teaching.method)
        return True

    def use_no_prior(self) -> None:
        """Users → Use no other user's meanings."""
        if self.start_from(None):
            self.message.emit(f"{self.editor.teaching.user}: only your own meanings interpret your touches")

    def start_from_nearest(self) -> None:
        """Users → Start from the users nearest to me: rank the other users on a worker thread."""
        teaching = self.editor.teaching
        if not teaching.can_rank_nearest():
            self.message.emit(f"Teach at least {NEAREST_MIN_EXAMPLES} meanings first: the users nearest to you are "
                              "those whose meanings best predict yours")
            return
        self._rank_token += 1
        token, user, method = self._rank_token, teaching.user, teaching.method
        self.ranking = True
        self.message.emit(f"Finding the users whose meanings best predict those of {user}…")
        self.loading.emit(0, 1)

        def run() -> None:
            try:
                result = teaching.rank_nearest(user, method, progress=self._progress.emit)
            except MeaningStoreError as exc:
                result = exc
            self._ranked.emit((token, user, result))

        threading.Thread(target=run, name="rank nearest users", daemon=True).start()

    def _on_ranked(self, payload) -> None:
        token, user, result = payload
        self.ranking = token != self._rank_token
        self.loading.emit(0, 0)
        if token != self._rank_token or user != self.editor.teaching.user:
            return  # another ranking, or another user, was asked for meanwhile
        if isinstance(result, MeaningStoreError):
            self.message.emit(f"Meaning database: {result}")
            return
        self.message.emit(result.describe())
        choice = result.choice()
        if choice is not None:
            self.start_from(choice)

    def close(self) -> None:
        """Finish the meanings import or export under way (the window closes)."""
        self.files.close()

    def _guard(self, change) -> bool:
        try:
            change()
        except (ValueError, OSError) as exc:
            QMessageBox.warning(self.window, "Users", str(exc))
            return False
        return True
