"""Robot → Build motion graph and Play → Robust playback: the Qt side of
``app.core.robust_playback``.  The build runs on a worker thread (``robot.worker.Worker``) with a
cancellable progress dialog; its progress and result reach the GUI thread through queued signals.
A permanent status-bar label says which player runs."""

from __future__ import annotations

import threading

from PySide6.QtCore import QObject, Qt, Signal
from PySide6.QtWidgets import QLabel, QMainWindow, QProgressDialog

from app.core.backends import BackendError
from app.core.editor import Editor
from app.core.robust_playback import RobustPlayback
from robot.errors import InputError
from robot.worker import Worker


class RobustController(QObject):
    """Signals: ``built(str)`` the graph file written (or "" when the build failed or was cancelled)."""

    built = Signal(str)
    _progress = Signal(int, int)
    _finished = Signal(object)  # (path or None, message) from the build thread

    def __init__(self, window: QMainWindow, editor: Editor, robust: RobustPlayback | None = None):
        super().__init__(window)
        self.window = window
        self.editor = editor
        self.robust = robust or RobustPlayback(editor.robot_session, editor.robot)
        self.label = QLabel()
        self.label.setObjectName("player_label")
        window.statusBar().addPermanentWidget(self.label)
        self.dialog: QProgressDialog | None = None
        self.worker: Worker | None = None
        self._cancel = threading.Event()
        self._progress.connect(self._on_progress)
        self._finished.connect(self._on_finished)
        self.robust.changed.connect(self._on_changed)
        self.robust.follow(editor)  # Stop (or Play) stops it
        editor.robot_session.connection_changed.connect(lambda name: self._on_changed(self.robust.status()))
        editor.robot_session.stopped.connect(lambda reason: self._on_changed(self.robust.status()))
        editor.state.document_changed.connect(lambda: self._on_changed(self.robust.status()))
        self._on_changed(self.robust.status())

    # -- Robot → Build motion graph ----------------------------------------------------------

    def build_graph(self) -> bool:
        """Start building the open motion's graph on a worker thread; False when it cannot start."""
        if self.worker is not None and self.worker.alive:
            return False
        path = self.editor.path
        if path is None or self.editor.dirty:
            self._say("Save the motion first: the motion graph is built from its file and saved beside it")
            return False
        self._cancel.clear()
        self.dialog = QProgressDialog(f"Building the motion graph of {path.name} "
                                      f"({self.robust.runs} simulated runs)…", "Cancel", 0, self.robust.runs,
                                      self.window)
        self.dialog.setObjectName("graph_progress")
        self.dialog.setWindowModality(Qt.WindowModality.WindowModal)
        self.dialog.setMinimumDuration(0)
        self.dialog.canceled.connect(self._cancel.set)
        self.dialog.show()

        def run() -> None:
            from sim.runner import Cancelled, RunnerError

            try:
                written, graph = self.robust.build(path, progress=self._progress.emit, cancelled=self._cancel.is_set)
            except Cancelled:
                self._finished.emit((None, "Building the motion graph: cancelled"))
            except (InputError, RunnerError, OSError) as exc:
                self._finished.emit((None, f"Motion graph not built: {exc}"))
            else:
                self._finished.emit((written, f"Motion graph: {graph.n_nodes} nodes, {graph.n_edges} edges "
                                              f"from {graph.runs} runs, saved as {written.name}"))

        self.worker = Worker(run, "build motion graph").start()
        return True

    def _on_progress(self, done: int, total: int) -> None:
        if self.dialog is not None:
            self.dialog.setMaximum(total)
            self.dialog.setValue(done)

    def _on_finished(self, payload) -> None:
        written, text = payload
        if self.dialog is not None:
            self.dialog.canceled.disconnect(self._cancel.set)
            self.dialog.close()
            self.dialog = None
        self._say(text)
        self.built.emit(str(written) if written else "")

    # -- Play → Robust playback --------------------------------------------------------------

    def toggle_robust(self) -> None:
        """Start robust playback of the open motion on the connected robot, or stop it."""
        if self.robust.running:
            self.robust.stop()
            self._say("Robust playback stopped")
            return
        if self.editor.playing:
            self.editor.pause()
        try:
            self.robust.start(self.editor.path, self.editor.motion)  # the status bar's label says which player
            self._say(f"Robust playback on {self.editor.robot_session.name} (Stop or Play ends it)")
        except (InputError, BackendError) as exc:
            self._say(f"Robust playback: {exc}")

    def _on_changed(self, text: str) -> None:
        """The player on show: the robust one while it plays, else the open document's kind."""
        kind = self.editor.document.label
        self.label.setText(text.split(" on ")[0] if text else f"Player: {kind}")
        self.label.setToolTip(text or f"Play plays the {kind} motion; Play → Robust playback plays the motion graph")

    def _say(self, text: str) -> None:
        self.editor.message.emit(text)
