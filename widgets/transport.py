"""Transport bar: play/pause, stop, previous/next keyframe, loop, speed (0.1 .. 2) and the time
readout.  Each control calls the editor core; loop and speed changes are undo steps there."""

from __future__ import annotations

from PySide6.QtWidgets import QCheckBox, QHBoxLayout, QLabel, QStyle, QToolButton, QWidget

from widgets.fine_controls import NumberBox
from widgets.models import Shown, TransportEdits
from widgets.qt_utils import signals_blocked


class Transport(QWidget):
    def __init__(self, state: Shown, editor: TransportEdits, parent=None):
        super().__init__(parent)
        self.editor = editor
        self.state = state
        row = QHBoxLayout(self)
        row.setContentsMargins(4, 2, 4, 2)
        icon = QStyle.StandardPixmap
        self.previous = self._button(icon.SP_MediaSkipBackward, "Previous keyframe (Page Up)",
                                     lambda: editor.step(-1))
        self.play = self._button(icon.SP_MediaPlay, "Play / pause (Space)", editor.toggle_play)
        self.stop = self._button(icon.SP_MediaStop, "Stop (Ctrl+.)", editor.stop)
        self.next = self._button(icon.SP_MediaSkipForward, "Next keyframe (Page Down)", lambda: editor.step(1))
        for button in (self.previous, self.play, self.stop, self.next):
            row.addWidget(button)
        self.loop = QCheckBox("Loop")
        self.loop.toggled.connect(self._on_loop_toggled)
        row.addWidget(self.loop)
        row.addWidget(QLabel("Speed"))
        self.speed = NumberBox()
        self.speed.setRange(0.1, 2.0)
        self.speed.setSingleStep(0.1)
        self.speed.setDecimals(2)
        self.speed.setSuffix("×")
        self.speed.valueChanged.connect(self._on_speed_value_changed)
        row.addWidget(self.speed)
        self.readout = QLabel()
        self.readout.setObjectName("time_readout")
        row.addStretch(1)
        row.addWidget(self.readout)
        state.cursor_changed.connect(self._on_cursor_changed)
        state.document_changed.connect(self._on_document_changed)
        editor.playing_changed.connect(self.set_playing)
        self._on_document_changed()

    def _on_loop_toggled(self, on: bool) -> None:
        self.editor.set_loop(on)

    def _on_speed_value_changed(self, value: float) -> None:
        self.editor.set_speed(value)

    def _button(self, icon: QStyle.StandardPixmap, tip: str, slot) -> QToolButton:
        button = QToolButton()
        button.setIcon(self.style().standardIcon(icon))
        button.setToolTip(tip)
        button.clicked.connect(slot)
        return button

    def set_playing(self, playing: bool) -> None:
        icon = QStyle.StandardPixmap.SP_MediaPause if playing else QStyle.StandardPixmap.SP_MediaPlay
        self.play.setIcon(self.style().standardIcon(icon))

    def _on_cursor_changed(self, t: float) -> None:
        self._update_readout()

    def _on_document_changed(self) -> None:
        motion = self.state.motion
        with signals_blocked(self.loop), signals_blocked(self.speed):
            self.loop.setChecked(motion.loop)
            self.speed.setValue(motion.speed)
        keyframes = self.state.document.has_keyframes  # a CPG always loops and has no keyframes to step to
        for widget in (self.loop, self.previous, self.next):
            widget.setEnabled(keyframes)
        self._update_readout()

    def _update_readout(self) -> None:
        self.readout.setText(self.state.document.readout(self.state.cursor_s))
