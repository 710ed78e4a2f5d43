"""The small things a new user meets in the window: Esc with no touch says nothing, Save As starts
with the document's name, the view centres the robot again after Disconnect, long status messages
stay and every message is in View → Messages, the Simulate menu offers the README's environments,
the CoG marker is drawn over the feet, the Analysis window shows progress, can be cancelled, fits
figures and switches tabs with Ctrl+PgDown, and launching shows a splash screen at once."""

from __future__ import annotations

import dataclasses
import re
import shutil
import sys

import numpy as np
import pytest
from PySide6.QtCore import Qt
from PySide6.QtGui import QColor, QImage, QStatusTipEvent
from PySide6.QtWidgets import QApplication

from app.gui.messages import MORE, short_message, shown_ms
from conftest import MOTIONS, ROOT, CountingBackend
from gui_helpers import FakeClock, make_window, press_face
from sim.environment import ENVIRONMENTS, parse_environment
from sim.render import COG, Overlays, RobotRenderer


@pytest.fixture
def clock():
    return FakeClock()


@pytest.fixture
def window(qtbot, vision4g, clock, isolated_paths):
    win = make_window(qtbot, vision4g, clock, isolated_paths)
    yield win
    win.editor.disconnect()


def _messages(window) -> list[str]:
    return [m.text for m in window.messages.messages]


def test_escape_with_no_touch_in_progress_says_nothing_about_a_touch(window, clock):
    window.actions["discard_touch"].trigger()
    assert not any("Touch discarded" in text for text in _messages(window))
    window.view.set_preset("front")
    press_face(window, clock, "bodyFront", hold_s=0.3)
    assert window.state.touch.active
    window.actions["discard_touch"].trigger()
    assert not window.state.touch.active and "Touch discarded" in _messages(window)


def test_save_as_starts_with_the_document_s_file_name(window, tmp_path, monkeypatch):
    asked = []
    monkeypatch.setattr("app.gui.files.QFileDialog.getSaveFileName",
                        lambda parent, title, start, kinds: asked.append(start) or ("", ""))
    window.files.save_as()  # the window's copy of kick.json has no file: the motion's name
    assert asked[-1].endswith("kick.json")
    mine = shutil.copy(MOTIONS / "walk.json", tmp_path / "my walk.json")
    assert window.files.open_path(mine).wait()
    window.files.save_as()
    assert asked[-1] == str(tmp_path / "my walk.json")
    assert window.files.open_path(MOTIONS / "walk.json").wait()  # bundled: its name, in the user's last folder
    window.files.save_as()
    assert asked[-1] == str(tmp_path / "walk.json")


class WalkedOffBackend(CountingBackend):
    """No robot, with the base reported 0.6 m ahead and 0.2 m to the left, as a walked robot's."""

    def latest_state(self):
        base = np.array([0.6, 0.2, 0.3, 1.0, 0.0, 0.0, 0.0])
        return dataclasses.replace(super().latest_state(), base_qpos=base)


def test_after_disconnect_the_robot_is_drawn_centred(window, clock):
    view = window.view
    window.editor.robot_session.connect_backend(WalkedOffBackend(window.state.robot))
    window.editor.tick(clock())
    assert window.state.live is not None
    view.render_frame()
    assert list(view.renderer.camera.lookat[:2]) == pytest.approx([0.6, 0.2])  # following the robot
    window.editor.disconnect()
    view.render_frame()
    centre = window.state.robot.mj_model.stat.center
    assert list(view.renderer.camera.lookat) == pytest.approx(list(centre))
    x, _ = view.renderer.project(window.state.display()[0][:3])
    assert abs(x - view.renderer.width / 2) < 0.1 * view.renderer.width


def test_a_long_message_stays_and_every_message_is_in_the_log(window, qtbot):
    long = "Recorded run not loaded: " + "walk.run.json: times: expected finite, non-decreasing times " * 3
    line = short_message(long)
    assert line.endswith(MORE) and shown_ms(line) == 0  # stays until the next message
    assert shown_ms(short_message("Robot disconnected")) > 0
    window.editor.message.emit("first message")
    window.editor.message.emit(long)
    shown = window.statusBar().currentMessage()
    assert shown.endswith(MORE) and long.startswith(shown.removesuffix(MORE).removesuffix(" …"))
    assert window.statusBar().toolTip() == long
    assert window.messages._fits(shown)  # cut at a word to the room the permanent labels leave
    QApplication.sendEvent(window, QStatusTipEvent(""))  # a menu opened and passed over: it stays
    assert window.statusBar().currentMessage() == shown
    window.actions["messages"].trigger()
    dialog = window.messages.dialog
    qtbot.waitExposed(dialog)
    text = dialog.text.toPlainText()
    assert "first message" in text and long in text
    window.editor.message.emit("a later one")
    assert dialog.text.toPlainText().endswith("a later one")


def test_the_simulate_menu_and_the_readme_list_the_same_environments(window):
    menu = next(a.menu() for a in window.menuBar().actions() if a.text() == "&Robot")
    simulate = next(a.menu() for a in menu.actions() if a.menu() is not None and "Simulate" in a.text())
    labels = [a.text() for a in simulate.actions() if not a.isSeparator()]
    assert labels[:len(ENVIRONMENTS)] == [label for _, label in ENVIRONMENTS]
    for spec, _ in ENVIRONMENTS:
        parse_environment(spec)
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    listed = re.search(r"Environments: (.*?)\(gravity tilted", readme, re.S).group(1)
    assert re.findall(r"`([^`]+)`", listed) == [spec for spec, _ in ENVIRONMENTS[:-1]]
    assert "`rough[:SEED]`" in readme


def test_the_cog_marker_is_drawn_over_the_feet(vision4g):
    renderer = RobotRenderer(vision4g, 320, 240)
    try:
        renderer.set_preset("front")
        renderer.camera.elevation = -2.0  # low: the feet stand in front of the floor under the CoG
        qpos = vision4g.grounded_qpos(vision4g.default_posture)
        frame = renderer.render(qpos, Overlays(show_cog=True))
        plain = renderer.render(qpos, Overlays(show_cog=False))
        com = renderer._data.subtree_com[1]
        x, y = (round(float(v)) for v in renderer.project(np.array([com[0], com[1], 0.0])))
    finally:
        renderer.close()
    orange = np.round(COG[:3] * 255)
    assert np.abs(frame[y, x].astype(float) - orange).max() < 3
    assert np.abs(plain[y, x].astype(float) - orange).max() > 30  # without it: the robot's own colours


def _figure(path, width=1320, height=1662):
    image = QImage(width, height, QImage.Format.Format_RGB32)
    image.fill(QColor(200, 220, 240))
    assert image.save(str(path))
    return path


def _copying(figure):
    """An 'analysis' that writes a figure, a table and a report into its output folder."""
    script = ("import shutil, sys, pathlib; out = pathlib.Path(sys.argv[2]); shutil.copy(sys.argv[1], out / "
              "'usage_all.png'); (out / 't.csv').write_text('a,b\\n1,2\\n'); (out / 'report.txt').write_text('ok')")
    return lambda sessions, out: [sys.executable, "-c", script, str(figure), str(out)]


def test_a_cut_message_is_cut_again_when_a_permanent_label_grows_after_it(window, qtbot):
    window.resize(1400, 800)
    long = "Meaning database: " + "a long explanation of what went wrong and what to do next " * 3
    window.editor.message.emit(long)
    before = window.statusBar().currentMessage()
    assert before.endswith(MORE)
    window._on_pedal_problem("/dev/input/event7: permission denied")
    qtbot.waitUntil(lambda: window.statusBar().currentMessage() != before)
    shown = window.statusBar().currentMessage()
    assert shown.endswith(MORE) and len(shown) < len(before)
    assert window.messages._fits(shown)  # its end is not under the label that grew
    window._on_pedal_problem("")  # the pedal works again: its label goes
    qtbot.waitUntil(lambda: len(window.statusBar().currentMessage()) > len(shown))  # room again: longer


def test_the_analysis_window_fits_figures_and_switches_tabs(qtbot, tmp_path):
    from app.gui.analysis_window import AnalysisWindow, FigureView

    dialog = AnalysisWindow([tmp_path / "s.jsonl"], command=_copying(_figure(tmp_path / "big.png")))
    qtbot.addWidget(dialog)
    dialog.show()
    qtbot.waitExposed(dialog)
    with qtbot.waitSignal(dialog.finished_analysis, timeout=60000) as done:
        pass
    assert done.args == [True] and not dialog.progress.isVisible()
    page = dialog.tabs.widget(0)
    assert isinstance(page, FigureView)
    shown = page.label.pixmap().size()
    viewport = page.viewport().size()
    assert shown.width() <= viewport.width() and shown.height() <= viewport.height()
    assert abs(shown.width() / shown.height() - 1320 / 1662) < 0.02
    dialog.fit.setChecked(False)
    assert page.label.pixmap().size().width() == 1320 and page.label.pixmap().size().height() == 1662
    tabs = [dialog.tabs.tabText(k) for k in range(dialog.tabs.count())]
    assert tabs == ["usage all", "report", "tables (CSV)"]
    dialog.tabs.setCurrentIndex(0)
    qtbot.keyClick(dialog.tabs, Qt.Key.Key_PageDown, Qt.KeyboardModifier.ControlModifier)
    assert dialog.tabs.currentIndex() == 1
    qtbot.keyClick(dialog.tabs, Qt.Key.Key_PageUp, Qt.KeyboardModifier.ControlModifier)
    assert dialog.tabs.currentIndex() == 0


def test_the_analysis_window_shows_it_works_and_cancel_stops_it(qtbot, tmp_path):
    from app.gui.analysis_window import AnalysisWindow

    waiting = lambda sessions, out: [sys.executable, "-c", "import time; time.sleep(120)"]  # noqa: E731
    dialog = AnalysisWindow([tmp_path / "s.jsonl"], command=waiting)
    qtbot.addWidget(dialog)
    dialog.show()
    assert dialog.progress.maximum() == 0 and dialog.cancel.isEnabled()  # busy, and can be stopped
    qtbot.waitUntil(lambda: "files written" in dialog.status.text(), timeout=10000)
    with qtbot.waitSignal(dialog.finished_analysis, timeout=30000) as done:
        dialog.cancel.click()
    assert done.args == [False] and "cancelled" in dialog.status.text()
    assert not dialog.cancel.isEnabled()


def test_launching_shows_a_splash_screen_at_once(qapp):
    from app.gui.launch import show_splash

    splash = show_splash(qapp, "vision4g")
    try:
        assert splash.isVisible() and "vision4g" in splash.message()
    finally:
        splash.close()


def test_a_closed_panel_comes_back_from_the_view_menu(window, qtbot):
    from PySide6.QtWidgets import QDockWidget

    view = next(a.menu() for a in window.menuBar().actions() if a.menu() and a.text() == "&View")
    panels = next(a.menu() for a in view.actions() if a.menu() and a.text() == "&Panels")
    names = {a.text() for a in panels.actions()}
    assert {"Joints", "Timeline", "History", "Teaching"} <= names
    history = window.findChild(QDockWidget, "dock_History")
    history.close()
    assert not history.isVisible()
    next(a for a in panels.actions() if a.text() == "History").trigger()
    assert history.isVisible()
