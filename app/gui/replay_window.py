"""Replaying a session in the editor window: the replay bar steps the Replayer (the same code as
``main.py replay --headless``, feeding the window's own editor core) through the events at the
recorded pace times a speed factor; jumping to an event replays from the start up to it.  At the
end the status bar says whether the result matches the recording.

Signals:
    finished(bool)   the replay reached the end (matches the recording or not)
    failed(str)      a damaged event stopped the replay (the message names the file, line and field)
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from PySide6.QtCore import QSettings, Qt, QTimer, Signal
from PySide6.QtWidgets import QDockWidget, QDoubleSpinBox, QHBoxLayout, QLabel, QPushButton, QSlider, QWidget

from app.core.editor import Editor
from app.core.session_log import Replayer
from app.gui.main_window import MainWindow
from interpret.taught_example import meanings
from robot.errors import InputError
from robot.model import RobotModel

MAX_GAP_S = 1.0  # long pauses in the recording are shortened to this


class ReplayBar(QWidget):
    finished = Signal(bool)
    failed = Signal(str)

    def __init__(self, events: list[dict], robot: RobotModel, path: Path, editor: Editor, parent=None):
        super().__init__(parent)
        self.events, self.robot, self.path = events, robot, path
        self.replayer = Replayer(events, robot, path, editor)
        self.error: str | None = None  # what stopped the replay: a damaged event (file, line, field)
        row = QHBoxLayout(self)
        self.play = QPushButton("Play")
        self.play.setCheckable(True)
        self.play.toggled.connect(self._on_play_toggled)
        self.speed = QDoubleSpinBox()
        self.speed.setRange(0.1, 20.0)
        self.speed.setValue(1.0)
        self.speed.setSuffix("×")
        self.slider = QSlider(Qt.Orientation.Horizontal)
        self.slider.setRange(1, len(events) - 1)
        self.slider.sliderReleased.connect(self._on_jump)
        self.label = QLabel()
        for widget in (self.play, QLabel("Speed"), self.speed, self.slider, self.label):
            row.addWidget(widget)
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.timeout.connect(self.step)
        self._update_label()

    def step(self) -> None:
        """Replay the next event; a damaged one stops the replay and says which line of which file."""
        try:
            event = self.replayer.step()
        except InputError as exc:
            self._stop(exc)
            return
        self._show_position()
        self._update_label(event)
        if self.replayer.done:
            self.play.setChecked(False)
            result = self.replayer.finish()
            self.label.setText(f"end: {result.touches} touches, {meanings(len(result.examples))}; "
                               + ("matches the recording" if result.matches_recording else
                                  "DIFFERS: " + "; ".join(result.mismatches[:2])))
            self.finished.emit(result.matches_recording)
            return
        if self.play.isChecked():
            self._timer.start(self._gap_ms())

    def _show_position(self) -> None:
        """The slider at the event replayed last (without replaying again)."""
        self.slider.blockSignals(True)
        self.slider.setValue(self.replayer.index)
        self.slider.blockSignals(False)

    def _gap_ms(self) -> int:
        i = self.replayer.index
        gap = self.events[i].get("wall_s", 0) - self.events[i - 1].get("wall_s", 0)
        return int(1000 * min(MAX_GAP_S, max(0.0, gap)) / self.speed.value())

    def _on_play_toggled(self, on: bool) -> None:
        self.play.setText("Pause" if on else "Play")
        if on and not self.replayer.done:
            self._timer.start(0)
        else:
            self._timer.stop()

    def jump(self, index: int) -> None:
        """Replay from the start up to event ``index``, into the state the window shows."""
        self._timer.stop()
        self.replayer.close()
        self.replayer = Replayer(self.events, self.robot, self.path, self.replayer.editor)
        try:
            while self.replayer.index < index and not self.replayer.done:
                self.replayer.step()
        except InputError as exc:
            self._stop(exc)
            return
        self._show_position()
        self._update_label()
        if self.play.isChecked():
            self._timer.start(0)

    def _stop(self, problem: InputError) -> None:
        self._timer.stop()
        self.play.setChecked(False)
        self.error = str(problem)
        self.label.setText(f"stopped: {problem}")
        self.failed.emit(str(problem))

    def _on_jump(self) -> None:
        self.jump(self.slider.value())

    def _update_label(self, event: dict | None = None) -> None:
        kind = event.get("type") if event else "start"
        self.label.setText(f"event {self.replayer.index}/{len(self.events) - 1}: {kind}")


def open_replay_window(events: list[dict], robot: RobotModel, path: Path) -> tuple[MainWindow, ReplayBar]:
    """The editor on the replayed state (own settings and data: the user's are not touched)."""
    scratch = Path(tempfile.mkdtemp(prefix="touchmotion-replay-"))
    editor = Editor(robot, None, str(events[0].get("user") or "replay"))
    window = MainWindow(editor, QSettings(str(scratch / "settings.ini"), QSettings.Format.IniFormat), scratch,
                        record_session=False)
    editor.animate_touches = False  # replayed touches show their result at once
    bar = ReplayBar(events, robot, path, editor)
    window.setWindowTitle(f"Replay of {path.name} — touchmotion")
    dock = QDockWidget("Replay", window)
    dock.setObjectName("dock_Replay")
    dock.setWidget(bar)
    window.addDockWidget(Qt.DockWidgetArea.TopDockWidgetArea, dock)
    bar.finished.connect(lambda ok: window.statusBar().showMessage(
        "Replay matches the recording" if ok else "Replay DIFFERS from the recording", 0))
    bar.failed.connect(lambda message: window.statusBar().showMessage(f"Replay stopped: {message}", 0))
    return window, bar
