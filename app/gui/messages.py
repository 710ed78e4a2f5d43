"""The window's messages: one line in the status bar, the whole text in its tooltip, and every
message of the session in a log (View → Messages).

A message cut short for the status bar ends "— more in the tooltip" and stays until the next
message, so there is time to read the tooltip; a whole one goes after ``SHOWN_MS``.  The line is
cut again to the room left whenever the status bar is laid out anew (a permanent label shown or
grown, the window resized), so its end is never hidden under a label.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass

from PySide6.QtCore import QEvent, QObject, Qt, QTimer
from PySide6.QtGui import QFontMetrics
from PySide6.QtWidgets import QDialog, QDialogButtonBox, QPlainTextEdit, QStatusBar, QVBoxLayout, QWidget

STATUS_CHARS = 90
SHOWN_MS = 5000
MORE = " — more in the tooltip"
LOG_LIMIT = 2000  # messages kept (a long session's oldest go first)


def short_message(text: str, fits: Callable[[str], bool] | None = None) -> str:
    """A status-bar line: the message up to its first detail in parentheses, or cut at a word;
    ``fits(line)`` says whether a line has room in the status bar (cut further, word by word, until
    it does)."""
    head = text.split(" (", 1)[0] if len(text) > STATUS_CHARS else text
    if len(head) > STATUS_CHARS:
        head = head[:STATUS_CHARS].rsplit(" ", 1)[0] + " …"
    line = head + (MORE if head != text else "")
    while fits is not None and not fits(line) and " " in head.rstrip(" …"):
        head = head.rstrip(" …").rsplit(" ", 1)[0] + " …"
        line = head + MORE
    return line


def shown_ms(line: str) -> int:
    """How long the status bar shows ``line`` (0: until the next message)."""
    return 0 if line.endswith(MORE) else SHOWN_MS


@dataclass(frozen=True)
class Message:
    wall_time_s: float
    text: str

    def line(self) -> str:
        return f"{time.strftime('%H:%M:%S', time.localtime(self.wall_time_s))}  {self.text}"


class _KeepMessage(QObject):
    """Drops the empty status tips a menu sends as the mouse moves over it (each would clear the
    message in the status bar); tips with text are still shown."""

    def eventFilter(self, watched: QObject, event: QEvent) -> bool:
        return event.type() == QEvent.Type.StatusTip and not event.tip()


class _Refit(QObject):
    """Cuts the shown message again once the status bar has been laid out anew."""

    def __init__(self, log: MessageLog):
        super().__init__(log.status_bar)
        self._log = log
        self._pending = False

    def eventFilter(self, watched: QObject, event: QEvent) -> bool:
        if event.type() in (QEvent.Type.Resize, QEvent.Type.LayoutRequest) and not self._pending:
            self._pending = True
            QTimer.singleShot(0, self._refit)  # after the layout has placed the labels
        return False

    def _refit(self) -> None:
        self._pending = False
        self._log.refit()


class MessageLog:
    """Every message of the window, oldest first, shown in the status bar as it comes.

    ``window``: the status bar's window, whose empty status tips (a menu opened and passed over)
    no longer wipe the message."""

    def __init__(self, status_bar: QStatusBar, window: QWidget | None = None):
        self.status_bar = status_bar
        self.messages: deque[Message] = deque(maxlen=LOG_LIMIT)
        self.dialog: MessagesDialog | None = None
        self._keep = _KeepMessage(status_bar)
        if window is not None:
            window.installEventFilter(self._keep)
        self._shown: tuple[str, str] | None = None  # (the message, the line shown for it)
        self._refitter = _Refit(self)
        status_bar.installEventFilter(self._refitter)

    def _fits(self, line: str) -> bool:
        """Whether ``line`` has room beside the status bar's permanent widgets (every line fits a
        status bar not laid out yet)."""
        bar = self.status_bar
        shown = [w for w in bar.findChildren(QWidget, "", Qt.FindChildOption.FindDirectChildrenOnly) if w.isVisible()]
        room = min((w.x() for w in shown), default=bar.width()) - 24  # up to the leftmost permanent widget
        return room <= 0 or QFontMetrics(bar.font()).horizontalAdvance(line) <= room

    def show(self, text: str) -> None:
        self.messages.append(Message(time.time(), text))
        line = short_message(text, self._fits)
        self.status_bar.showMessage(line, shown_ms(line))
        self._shown = (text, line)
        self.status_bar.setToolTip(text)
        if self.dialog is not None:
            self.dialog.append(self.messages[-1])

    def refit(self) -> None:
        """Cut the message on show again to the room the status bar leaves now."""
        if self._shown is None or self.status_bar.currentMessage() != self._shown[1]:
            return  # gone (its time was up, or another line took its place)
        text = self._shown[0]
        line = short_message(text, self._fits)
        if line != self._shown[1]:
            self.status_bar.showMessage(line, shown_ms(line))
            self._shown = (text, line)

    def open_dialog(self, parent: QWidget) -> MessagesDialog:
        """View → Messages: the log in a dialog that keeps up with new messages."""
        if self.dialog is None:
            self.dialog = MessagesDialog(self.messages, parent)
        self.dialog.show()
        return self.dialog


class MessagesDialog(QDialog):
    def __init__(self, messages: Iterable[Message], parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("messages_dialog")
        self.setWindowTitle("Messages")
        self.resize(720, 420)
        column = QVBoxLayout(self)
        self.text = QPlainTextEdit()
        self.text.setReadOnly(True)
        self.text.setPlainText("\n".join(m.line() for m in messages))
        column.addWidget(self.text)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Close)
        buttons.rejected.connect(self.hide)
        column.addWidget(buttons)

    def append(self, message: Message) -> None:
        self.text.appendPlainText(message.line())
