"""The undo history as a list: the steps done, the current one selected; clicking a step undoes or
redoes to it.  Reads the editor core's History; the undo and redo are the core's."""

from __future__ import annotations

from PySide6.QtWidgets import QListWidget, QListWidgetItem

from widgets.models import UndoHistory
from widgets.qt_utils import signals_blocked


class HistoryView(QListWidget):
    def __init__(self, editor: UndoHistory, parent=None):
        super().__init__(parent)
        self.editor = editor
        self.setObjectName("history_view")
        editor.history.changed.connect(self._on_history_changed)
        self.currentRowChanged.connect(self._on_row_chosen)
        self._on_history_changed()

    def _on_history_changed(self) -> None:
        """Only the rows that changed are made again (a new step: one row; undo: colours)."""
        history = self.editor.history
        labels = ["<opened>", *history.labels()]
        with signals_blocked(self):
            same = 0
            while same < min(self.count(), len(labels)) and self.item(same).text() == labels[same]:
                same += 1
            while self.count() > same:
                self.takeItem(self.count() - 1)
            for text in labels[same:]:
                self.addItem(QListWidgetItem(text))
            for k in range(self.count()):
                brush = self.palette().placeholderText() if k > history.index else self.palette().text()
                self.item(k).setForeground(brush)  # undone steps greyed: they can be redone
            self.setCurrentRow(history.index)

    def _on_row_chosen(self, row: int) -> None:
        self.go_to(row)

    def go_to(self, index: int) -> None:
        """Undo or redo until ``index`` steps are done."""
        history = self.editor.history
        while history.index > index and self.editor.undo():
            pass
        while history.index < index and self.editor.redo():
            pass
