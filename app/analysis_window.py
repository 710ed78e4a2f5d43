"""The Analysis window: runs ``main.py analyze --report`` on chosen sessions in a separate process
(the editor never waits for it) and shows the figures it wrote, one tab each, the report of the
thesis's findings, and every CSV table, sortable by any column (numbers sort as numbers).

Signals:
    finished(bool)   the analysis ended (successfully or not)
"""

from __future__ import annotations

import csv
import sys
import tempfile
from pathlib import Path

from PySide6.QtCore import QProcess, QSignalBlocker, Qt, Signal
from PySide6.QtGui import QFont, QPixmap
from PySide6.QtWidgets import (
    QComboBox,
    QDialog,
    QLabel,
    QPlainTextEdit,
    QScrollArea,
    QTableWidget,
    QTableWidgetItem,
    QTabWidget,
    QVBoxLayout,
    QWidget,
)

ROOT = Path(__file__).resolve().parent.parent


class AnalysisWindow(QDialog):
    finished_analysis = Signal(bool)

    def __init__(self, sessions: list[Path], parent=None):
        super().__init__(parent)
        self.setWindowTitle(f"Analysis of {len(sessions)} session(s)")
        self.resize(1000, 720)
        self.out = Path(tempfile.mkdtemp(prefix="touchmotion-analysis-"))
        column = QVBoxLayout(self)
        self.status = QLabel("Replaying the sessions and analysing…")
        column.addWidget(self.status)
        self.tabs = QTabWidget()
        column.addWidget(self.tabs, 1)
        self.process = QProcess(self)
        self.process.setProcessChannelMode(QProcess.ProcessChannelMode.MergedChannels)
        self.process.finished.connect(self._on_finished)
        self.process.start(sys.executable, [str(ROOT / "main.py"), "analyze", *map(str, sessions), "--out",
                                            str(self.out), "--report"])

    def _on_finished(self, code: int, status) -> None:
        output = bytes(self.process.readAll()).decode(errors="replace").strip().splitlines()
        if code != 0:
            self.status.setText("The analysis failed: " + (output[-1] if output else f"exit {code}"))
            self.finished_analysis.emit(False)
            return
        images = sorted(self.out.glob("*.png"))
        for image in images:
            label = QLabel()
            label.setPixmap(QPixmap(str(image)))
            label.setAlignment(Qt.AlignmentFlag.AlignCenter)
            scroll = QScrollArea()
            scroll.setWidget(label)
            self.tabs.addTab(scroll, image.stem.replace("_", " "))
        report = self.out / "report.txt"
        if report.exists():
            text = QPlainTextEdit(report.read_text(encoding="utf-8"))
            text.setReadOnly(True)
            text.setFont(QFont("monospace"))
            text.setLineWrapMode(QPlainTextEdit.LineWrapMode.WidgetWidth)
            self.tabs.addTab(text, "report")
        self.tables = sorted(self.out.glob("*.csv"))
        page = QWidget()
        layout = QVBoxLayout(page)
        self.table_choice = QComboBox()
        self.table_choice.addItems([p.name for p in self.tables])
        self.table = QTableWidget()
        layout.addWidget(self.table_choice)
        layout.addWidget(self.table, 1)
        self.table_choice.currentIndexChanged.connect(self._on_table_chosen)
        self.tabs.addTab(page, "tables (CSV)")
        if self.tables:
            self.show_table(self.tables[0])
        self.status.setText(f"{len(images)} figures and {len(self.tables)} tables in {self.out}")
        self.finished_analysis.emit(True)

    def _on_table_chosen(self, index: int) -> None:
        self.show_table(self.tables[index])

    def show_table(self, path: Path) -> None:
        """Fill the table from a CSV file (one of ``self.tables``); numbers sort numerically."""
        with QSignalBlocker(self.table_choice):
            self.table_choice.setCurrentIndex(self.tables.index(path))
        with path.open(encoding="utf-8", newline="") as handle:
            rows = list(csv.reader(handle))
        header, body = (rows[0], rows[1:]) if rows else ([], [])
        table = self.table
        table.setSortingEnabled(False)
        table.clear()
        table.setColumnCount(len(header))
        table.setRowCount(len(body))
        table.setHorizontalHeaderLabels(header)
        for r, row in enumerate(body):
            for c, cell in enumerate(row):
                item = QTableWidgetItem()
                try:
                    item.setData(Qt.ItemDataRole.DisplayRole, float(cell))
                except ValueError:
                    item.setData(Qt.ItemDataRole.DisplayRole, cell)
                item.setFlags(item.flags() & ~Qt.ItemFlag.ItemIsEditable)
                table.setItem(r, c, item)
        table.setSortingEnabled(True)
        table.resizeColumnsToContents()
