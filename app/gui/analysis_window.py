"""The Analysis window: runs ``main.py analyze --report`` on chosen sessions in a separate process
(the editor never waits for it) and shows the figures it wrote, one tab each, the report of the
thesis's findings, and every CSV table, sortable by any column (numbers sort as numbers).

While it runs, a busy bar, the time taken and the files written so far show that it is working,
and Cancel stops it.  Figures are fitted to the window (untick "Fit figures to the window" for
100 %); Ctrl+PgDown and Ctrl+PgUp go to the next and previous tab.

Signals:
    finished_analysis(bool)   the analysis ended (True: its results are shown; False: it failed
                              or was cancelled)
"""

from __future__ import annotations

import contextlib
import csv
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from PySide6.QtCore import QProcess, QSignalBlocker, Qt, QTimer, Signal
from PySide6.QtGui import QFont, QKeySequence, QPixmap, QShortcut
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDialog,
    QHBoxLayout,
    QLabel,
    QPlainTextEdit,
    QProgressBar,
    QPushButton,
    QScrollArea,
    QTableWidget,
    QTableWidgetItem,
    QTabWidget,
    QVBoxLayout,
    QWidget,
)

ROOT = Path(__file__).resolve().parents[2]
POLL_MS = 500  # how often the files written so far are counted


def analyze_command(sessions: list[Path], out: Path) -> list[str]:
    """The command the window runs: ``main.py analyze SESSIONS --out OUT --report``."""
    return [sys.executable, str(ROOT / "main.py"), "analyze", *map(str, sessions), "--out", str(out), "--report"]


def _modified(paths) -> list[tuple[int, Path]]:
    """(modification time in ns, path) of each of ``paths`` still there when looked at (the
    analysis renames its temporary files away while this runs)."""
    found = []
    for path in paths:
        with contextlib.suppress(FileNotFoundError):
            found.append((path.stat().st_mtime_ns, path))
    return found


class FigureView(QScrollArea):
    """One figure: fitted to the view (keeping its proportions, never enlarged), or at 100 %."""

    def __init__(self, image: Path, fit: bool = True, parent=None):
        super().__init__(parent)
        self.pixmap = QPixmap(str(image))
        self.label = QLabel()
        self.label.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.setWidget(self.label)
        self.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.set_fit(fit)

    def set_fit(self, fit: bool) -> None:
        self.fit = fit
        self.setWidgetResizable(fit)
        self._show()

    def _show(self) -> None:
        if self.fit and not self.pixmap.isNull():
            size = self.viewport().size()
            if self.pixmap.width() > size.width() or self.pixmap.height() > size.height():
                self.label.setPixmap(self.pixmap.scaled(size, Qt.AspectRatioMode.KeepAspectRatio,
                                                        Qt.TransformationMode.SmoothTransformation))
                return
        self.label.setPixmap(self.pixmap)
        if not self.fit:
            self.label.adjustSize()

    def resizeEvent(self, event) -> None:
        super().resizeEvent(event)
        if self.fit:
            self._show()


class AnalysisWindow(QDialog):
    finished_analysis = Signal(bool)

    def __init__(self, sessions: list[Path], parent=None,
                 command: Callable[[list[Path], Path], list[str]] = analyze_command):
        """``command(sessions, out)``: the program to run (``analyze_command``), writing into ``out``."""
        super().__init__(parent)
        self.setWindowTitle(f"Analysis of {len(sessions)} session(s)")
        self.resize(1000, 720)
        self.out = Path(tempfile.mkdtemp(prefix="touchmotion-analysis-"))
        column = QVBoxLayout(self)
        row = QHBoxLayout()
        self.status = QLabel("Replaying the sessions and analysing…")
        self.progress = QProgressBar()
        self.progress.setRange(0, 0)  # busy: the analysis does not say how far it is
        self.progress.setMaximumWidth(200)
        self.cancel = QPushButton("Cancel")
        self.cancel.clicked.connect(self.cancel_analysis)
        self.fit = QCheckBox("Fit figures to the window")
        self.fit.setChecked(True)
        self.fit.toggled.connect(self._on_fit_toggled)
        row.addWidget(self.status, 1)
        row.addWidget(self.progress)
        row.addWidget(self.cancel)
        row.addWidget(self.fit)
        column.addLayout(row)
        self.tabs = QTabWidget()
        column.addWidget(self.tabs, 1)
        QShortcut(QKeySequence("Ctrl+PgDown"), self, lambda: self.step_tab(1))
        QShortcut(QKeySequence("Ctrl+PgUp"), self, lambda: self.step_tab(-1))
        self.cancelled = False
        self._started_s = time.monotonic()
        self._poll = QTimer(self)
        self._poll.setInterval(POLL_MS)
        self._poll.timeout.connect(self._on_poll)
        self._poll.start()
        self.process = QProcess(self)
        self.process.setProcessChannelMode(QProcess.ProcessChannelMode.MergedChannels)
        self.process.finished.connect(self._on_finished)
        program, *arguments = command(sessions, self.out)
        self.process.start(program, arguments)

    def step_tab(self, step: int) -> None:
        """The next (step 1) or previous (-1) tab, round the end."""
        if self.tabs.count():
            self.tabs.setCurrentIndex((self.tabs.currentIndex() + step) % self.tabs.count())

    def _on_fit_toggled(self, fit: bool) -> None:
        for k in range(self.tabs.count()):
            page = self.tabs.widget(k)
            if isinstance(page, FigureView):
                page.set_fit(fit)

    def _on_poll(self) -> None:
        """What the analysis has written so far, and how long it has taken."""
        written = [path for _, path in sorted(_modified(self.out.glob("*.*")))]
        elapsed = time.monotonic() - self._started_s
        latest = f"; last: {written[-1].name}" if written else ""
        self.status.setText(f"Replaying the sessions and analysing… {elapsed:.0f} s, {len(written)} files "
                            f"written{latest}")

    def cancel_analysis(self) -> None:
        """Stop the analysis (Cancel, or closing the window while it runs)."""
        if self.process.state() == QProcess.ProcessState.NotRunning:
            return
        self.cancelled = True
        self.process.kill()  # finished comes when it has stopped

    def _end(self, text: str) -> None:
        self._poll.stop()
        self.progress.setVisible(False)
        self.cancel.setEnabled(False)
        self.status.setText(text)

    def reject(self) -> None:
        self.cancel_analysis()
        super().reject()

    def _on_finished(self, code: int, status) -> None:
        output = bytes(self.process.readAll()).decode(errors="replace").strip().splitlines()
        if self.cancelled:
            self._end("The analysis was cancelled")
            self.finished_analysis.emit(False)
            return
        if code != 0 or status != QProcess.ExitStatus.NormalExit:
            self._end("The analysis failed: " + (output[-1] if output else f"exit {code}"))
            self.finished_analysis.emit(False)
            return
        images = sorted(self.out.glob("*.png"))
        for image in images:
            self.tabs.addTab(FigureView(image, self.fit.isChecked()), image.stem.replace("_", " "))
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
        self._end(f"{len(images)} figures and {len(self.tables)} tables in {self.out}")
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
