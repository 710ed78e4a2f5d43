"""Meanings import and export run on a file worker: the GUI thread goes on (timers fire, a meaning
taught meanwhile is committed at once) while a large file is read and committed."""

from __future__ import annotations

import time

import numpy as np
from PySide6.QtCore import QSettings, QTimer
from PySide6.QtWidgets import QWidget

from app.core.editor import Editor
from app.gui.teach_controller import TeachController
from interpret.meaning_files import read_meanings, write_meanings
from interpret.store import Example

COUNT = 10_000


def examples(robot, n_context: int, count: int, seed: int = 0) -> list[Example]:
    rng = np.random.default_rng(seed)
    out = []
    for k in range(count):
        touch = np.zeros(robot.n_sensors)
        touch[rng.choice(robot.n_sensors, 2, replace=False)] = rng.uniform(0.2, 1.0, 2)
        out.append(Example(touch, rng.normal(scale=0.3, size=n_context), rng.normal(scale=0.1, size=robot.n_joints),
                           robot.name, "walk", 0.1 * k, 1000.0 + k))
    return out


def test_a_large_import_leaves_the_gui_thread_running_and_teaching_committed(qtbot, vision4g, tmp_path):
    editor = Editor(vision4g, tmp_path / "data" / "meanings.sqlite", "bea", load_user=False)
    window = QWidget()
    qtbot.addWidget(window)
    controller = TeachController(window, editor, QSettings(str(tmp_path / "settings.ini"),
                                                           QSettings.Format.IniFormat))
    store = editor.teaching.store
    n_context = editor.teaching.interpreter.n_context
    source = tmp_path / "ana.json"
    write_meanings(source, "ana", examples(vision4g, n_context, COUNT), {})
    taught = examples(vision4g, n_context, 1, seed=1)[0]
    ticks_while_running, teach_s = [], []
    job = None

    def tick() -> None:
        if job is not None and not job.done:
            ticks_while_running.append(time.perf_counter())
            if len(ticks_while_running) == 5:  # mid-import: teaching is committed at once
                began = time.perf_counter()
                store.add_example("bea", taught)
                teach_s.append(time.perf_counter() - began)

    timer = QTimer()
    timer.setInterval(10)
    timer.timeout.connect(tick)
    timer.start()
    job = controller.import_from(source)
    assert not job.done  # submitted: the file is read on the worker
    assert job.wait(120.0), job.error
    timer.stop()
    assert len(ticks_while_running) >= 10  # the GUI thread ran its timers all along
    assert teach_s and teach_s[0] < 0.5 and store.count("bea") == 1 and not store.pending
    assert job.result == ("ana", COUNT) and store.count("ana") == COUNT
    back = store.examples("ana")
    expected = examples(vision4g, n_context, COUNT)
    assert all(np.array_equal(a.touch, b.touch) and np.array_equal(a.delta, b.delta) and a.created == b.created
               for a, b in zip(back, expected, strict=True))
    qtbot.waitUntil(lambda: editor.teaching.user == "ana" and not editor.teaching.loading, timeout=60_000)
    assert editor.teaching.interpreter.n_examples == COUNT

    exported = tmp_path / "ana-again.json"
    job = controller.export_to("ana", exported)
    assert job.wait(120.0), job.error
    assert job.result == COUNT
    read = []
    assert read_meanings(exported, read.extend)[2] == COUNT and read[-1].created == expected[-1].created
    controller.close()
    editor.close()
    store.close()


def test_a_bad_import_file_adds_nothing(qtbot, vision4g, tmp_path, monkeypatch):
    editor = Editor(vision4g, tmp_path / "data" / "meanings.sqlite", "bea", load_user=False)
    window = QWidget()
    qtbot.addWidget(window)
    controller = TeachController(window, editor, QSettings(str(tmp_path / "settings.ini"),
                                                           QSettings.Format.IniFormat))
    warned = []
    monkeypatch.setattr("app.gui.teach_controller.QMessageBox.warning", lambda parent, title, text: warned.append(text))
    source = tmp_path / "ana.json"
    n_context = editor.teaching.interpreter.n_context
    write_meanings(source, "ana", examples(vision4g, n_context, 5000), {})
    text = source.read_text()
    source.write_text(text[: len(text) * 9 // 10])  # cut short: the examples read before are not added
    job = controller.import_from(source)
    job.wait(60.0)
    assert not job.ok and len(warned) == 1 and str(source) in warned[0]
    assert editor.teaching.store.count("ana") == 0
    controller.close()
    editor.close()
    editor.teaching.store.close()


def test_meanings_imported_into_the_current_user_are_used_at_once(qtbot, vision4g, tmp_path):
    editor = Editor(vision4g, tmp_path / "data" / "meanings.sqlite", "bea")
    window = QWidget()
    qtbot.addWidget(window)
    controller = TeachController(window, editor, QSettings(str(tmp_path / "settings.ini"),
                                                           QSettings.Format.IniFormat))
    source = tmp_path / "ana.json"
    write_meanings(source, "ana", examples(vision4g, editor.teaching.interpreter.n_context, 50), {})
    job = controller.import_from(source, "bea")  # Users → Import meanings…, "bea (the current user)"
    assert job.wait(60.0), job.error
    assert job.result == ("bea", 50) and editor.teaching.store.count("ana") == 0
    qtbot.waitUntil(lambda: not editor.teaching.loading and editor.teaching.interpreter.n_examples == 50,
                    timeout=60_000)
    assert editor.teaching.user == "bea"
    controller.close()
    editor.close()
