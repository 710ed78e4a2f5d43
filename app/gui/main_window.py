"""MainWindow: the Qt face of one editor core (``app.core.Editor``): the robot view, joint panel,
timeline, transport, teaching panel and history around it; menus, keys and dialogs call the core,
and one QTimer tells it the time (``Editor.tick``)."""

from __future__ import annotations

import gc
import time
from collections.abc import Callable
from pathlib import Path

from PySide6.QtCore import QSettings, Qt, QTimer
from PySide6.QtGui import QActionGroup, QKeySequence
from PySide6.QtWidgets import (
    QApplication,
    QDockWidget,
    QInputDialog,
    QLabel,
    QMainWindow,
    QMenu,
    QMessageBox,
    QProgressBar,
    QStackedWidget,
    QVBoxLayout,
    QWidget,
)

from app.core.editor import Editor
from app.core.session_log import SessionRecorder
from app.core.teaching import DEFAULT_USER
from app.gui.actions import KEYFRAME_ACTIONS, build_actions, shortcuts_html
from app.gui.data_folder import user_data_dir
from app.gui.files import DocumentFiles
from app.gui.messages import MessageLog, short_message
from app.gui.preferences import PreferencesDialog, load_touch_settings
from app.gui.robot_menu import build_robot_menu
from app.gui.robust_controller import RobustController
from app.gui.teach_controller import TeachController, method_from_settings, pedal_key_from_settings
from interpret.taught_example import meanings
from robot.model import RobotModel
from widgets.cpg_panel import CpgPanel
from widgets.history_view import HistoryView
from widgets.joint_panel import JointPanel
from widgets.robot_view import RobotView
from widgets.teaching_panel import TeachingPanel
from widgets.timeline import Timeline
from widgets.touch_strip import TouchStrip
from widgets.transport import Transport

TICK_MS = 16


def make_editor(robot: RobotModel, settings: QSettings, data_dir: Path,
                clock: Callable[[], float] = time.monotonic) -> Editor:
    """The editor core of a window: the user's meaning database, remembered user and their method;
    their meanings are loaded by the window, on a worker thread."""
    user = str(settings.value("teach/user", DEFAULT_USER) or DEFAULT_USER)
    editor = Editor(robot, data_dir / "meanings.sqlite", user, method=method_from_settings(settings, user),
                    clock=clock, calibration_path=data_dir / f"skin-{robot.name}.json", load_user=False)
    editor.ask_when_unsure = settings.value("teach/ask_when_unsure", False) in (True, "true")
    load_touch_settings(settings, editor.state.touch)
    return editor


class MainWindow(QMainWindow):
    def __init__(self, editor: Editor, settings: QSettings | None = None, data_dir: Path | None = None,
                 clock: Callable[[], float] = time.monotonic, record_session: bool = True):
        super().__init__()
        self.editor = editor
        self.state = state = editor.state
        self.clock = clock
        self.settings = settings or QSettings()
        data_dir = data_dir or user_data_dir()
        self.data_dir = data_dir  # meanings.sqlite, sessions/, autosave/, robots/ (the user's copies)
        editor.animate_touches = True
        self.files = DocumentFiles(self, editor, self.settings, data_dir)
        self.teach = TeachController(self, editor, self.settings)
        self.selected_joint: int | None = None
        self._shown_live, self._shown_rec, self._shown_lag = None, False, ""

        self.view = RobotView(state, editor.robot_session, clock)
        self.touch_strip = TouchStrip(state, clock)
        centre = QWidget()
        column = QVBoxLayout(centre)
        column.setContentsMargins(0, 0, 0, 0)
        column.setSpacing(0)
        column.addWidget(self.view, 1)
        column.addWidget(self.touch_strip)
        self.setCentralWidget(centre)

        self.joint_panel = JointPanel(state, editor)
        self.cpg_panel: CpgPanel | None = None  # a CPG document's oscillators: made for the first one
        self.joint_stack = QStackedWidget()
        self.joint_stack.addWidget(self.joint_panel)
        self._dock("Joints", self.joint_stack, Qt.DockWidgetArea.RightDockWidgetArea)
        timeline_box = QWidget()
        timeline_column = QVBoxLayout(timeline_box)
        timeline_column.setContentsMargins(0, 0, 0, 0)
        self.transport = Transport(state, editor)
        self.timeline = Timeline(state, editor)
        timeline_column.addWidget(self.transport)
        timeline_column.addWidget(self.timeline, 1)
        timeline_dock = self._dock("Timeline", timeline_box, Qt.DockWidgetArea.BottomDockWidgetArea)
        self.history_view = HistoryView(editor)
        history = self._dock("History", self.history_view, Qt.DockWidgetArea.RightDockWidgetArea)
        self.teaching_panel = TeachingPanel(editor.teaching, QKeySequence(self.teach.pedal_key).toString())
        teaching_dock = self._dock("Teaching", self.teaching_panel, Qt.DockWidgetArea.BottomDockWidgetArea)
        self.splitDockWidget(timeline_dock, teaching_dock, Qt.Orientation.Horizontal)
        self.tabifyDockWidget(self.findChild(QDockWidget, "dock_Joints"), history)
        self.findChild(QDockWidget, "dock_Joints").raise_()

        self.robust = RobustController(self, editor)  # Robot → Build motion graph, Play → Robust playback
        self.actions = build_actions(self, self._handlers())
        view_menu = next(a.menu() for a in self.menuBar().actions() if a.menu() and a.text() == "&View")
        panels = view_menu.addMenu("&Panels")  # a panel closed with its X comes back from here
        for dock in self.findChildren(QDockWidget):
            panels.addAction(dock.toggleViewAction())
        state.document_changed.connect(self._on_document_kind)
        self._on_document_kind()
        self._status_labels = {key: QLabel() for key in ("pedal", "view", "robot", "user", "mode", "backend")}
        self._status_labels["pedal"].setStyleSheet("color: #b00020")
        self.load_progress = QProgressBar()
        self.load_progress.setObjectName("load_progress")
        self.load_progress.setMaximumWidth(160)
        self.load_progress.setFormat("meanings %p%")
        self.load_progress.setVisible(False)
        self.statusBar().addPermanentWidget(self.load_progress)
        for label in self._status_labels.values():
            self.statusBar().addPermanentWidget(label)
        self.messages = MessageLog(self.statusBar(), self)

        editor.message.connect(self._on_message)
        self.files.message.connect(self._on_message)
        self.files.recent_changed.connect(self._update_recent_menu)
        editor.dirty_changed.connect(self._on_dirty_changed)
        editor.path_changed.connect(self._on_path_changed)
        editor.history.changed.connect(self._on_history_changed)
        self.joint_panel.joint_selected.connect(self._on_joint_selected)
        self.joint_panel.power_toggled.connect(self._on_power_toggled)
        self.view.camera_changed.connect(self._on_camera_changed)
        self.teaching_panel.teach_toggled.connect(self.teach.set_teach)
        self.teaching_panel.remember_clicked.connect(self.editor.remember)
        self.teaching_panel.alternative_clicked.connect(self.editor.next_alternative)
        self.teach.message.connect(self._on_message)
        self.teach.loading.connect(self._on_loading)
        editor.teaching.mode_changed.connect(self._on_mode_changed)
        editor.teaching.user_changed.connect(self._on_user_changed)
        QApplication.instance().installEventFilter(self.teach)
        self._build_users_menu()
        self.robot_menu = build_robot_menu(self, editor, self.menuBar().actions()[-1])
        editor.robot_session.connection_changed.connect(self._on_connection_changed)
        editor.robot_session.stopped.connect(self._on_robot_stopped)
        state.live_changed.connect(self._on_live_changed)
        self.recorder: SessionRecorder | None = None
        if record_session:
            self._start_session(data_dir / "sessions")
        self.teach.pedal_problem.connect(self._on_pedal_problem)
        self._show_pedal_key()
        self._on_pedal_problem(self.teach.pedal_device_error())
        if not editor.teaching.loaded:  # made by make_editor: the meanings come on a worker thread
            self.teach.load_user(editor.teaching.user, editor.teaching.method)
        self._ticker = QTimer(self)
        self._ticker.setInterval(TICK_MS)
        self._ticker.timeout.connect(self._on_tick)
        self._ticker.start()
        self._update_recent_menu()
        self._update_status()
        self._on_path_changed()
        self._on_history_changed()
        self.resize(1280, 800)
        # what start-up made lives as long as the window: kept out of the collector's full scans,
        # each of which would otherwise walk ~100k objects inside some tick of a playing motion
        gc.freeze()
        self.resizeDocks([timeline_dock], [240], Qt.Orientation.Vertical)
        self.resizeDocks([history], [360], Qt.Orientation.Horizontal)
        self.resizeDocks([timeline_dock, teaching_dock], [960, 320], Qt.Orientation.Horizontal)
        self._restore_layout()

    def _dock(self, title: str, widget: QWidget, area: Qt.DockWidgetArea) -> QDockWidget:
        dock = QDockWidget(title, self)
        dock.setObjectName(f"dock_{title}")
        dock.setWidget(widget)
        self.addDockWidget(area, dock)
        return dock

    def _handlers(self) -> dict[str, Callable[[], None]]:
        c, f = self.editor, self.files
        handlers = {
            "new": f.new, "new_cpg": f.new_cpg, "open": f.open_dialog, "save": f.save, "save_as": f.save_as,
            "import": f.import_dialog, "export": f.export_dialog, "quit": self.close,
            "undo": c.undo, "redo": c.redo,
            "add_keyframe": c.add_keyframe, "delete_keyframe": c.delete_keyframe,
            "duplicate_keyframe": c.duplicate_keyframe, "copy_posture": c.copy_posture,
            "paste_posture": c.paste_posture, "paste_joint": self._paste_selected_joint,
            "mirror": c.mirror, "reset_posture": c.reset_posture,
            "select_range": self.timeline.toggle_range, "stretch_range": self.stretch_range,
            "preferences": self.show_preferences,
            "teach": self.teach.toggle_teach, "remember": c.remember,
            "complete_touch": c.complete_touch, "discard_touch": self._on_escape,
            "play": c.toggle_play, "stop": c.stop, "robust_playback": self.robust.toggle_robust,
            "previous_keyframe": lambda: c.step(-1), "next_keyframe": lambda: c.step(1),
            "fit_timeline": self.timeline.fit, "shortcuts": self.show_shortcuts, "about": self.show_about,
            "analysis": self.show_analysis, "messages": lambda: self.messages.open_dialog(self),
        }
        for kind in ("linear", "smooth", "minjerk"):
            handlers[f"interpolation_{kind}"] = lambda k=kind: c.set_interpolation(k)
        for preset in ("perspective", "front", "right", "back", "left", "top"):
            handlers[f"camera_{preset}"] = lambda p=preset: self.view.set_preset(p)
        return handlers

    # -- slots -------------------------------------------------------------------------------

    def _paste_selected_joint(self) -> None:
        if self.selected_joint is None:
            self._on_message("Drag a joint's slider first to choose the joint to paste")
        else:
            self.editor.paste_posture([self.selected_joint])

    def _on_joint_selected(self, joint: int) -> None:
        self.selected_joint = joint
        self.timeline.show_curves([joint])

    def _on_document_kind(self) -> None:
        """A document with keyframes: the joint sliders and the keyframe actions; one without (a
        CPG): its oscillators in the joint dock."""
        keyframes = self.state.document.has_keyframes
        if not keyframes and self.cpg_panel is None:
            self.cpg_panel = CpgPanel(self.state, self.editor)
            self.joint_stack.addWidget(self.cpg_panel)
        self.joint_stack.setCurrentWidget(self.joint_panel if keyframes else self.cpg_panel)
        for key in KEYFRAME_ACTIONS:
            self.actions[key].setEnabled(keyframes)
        learned = self.state.document.learned_touches  # a CPG's touches are read by a fixed protocol
        panel = self.teaching_panel
        if not hasattr(self, "_teach_tips"):
            self._teach_tips = {b: b.toolTip() for b in (panel.teach, panel.remember, panel.alternative)}
        for button, tip in self._teach_tips.items():
            button.setEnabled(learned)
            button.setToolTip(tip if learned else f"A {self.state.document.label} motion's touches are read by "
                              "a fixed protocol: there is no meaning to teach")

    def _on_message(self, text: str) -> None:
        self.messages.show(text)

    def set_ticking(self, on: bool) -> None:
        """Stop (or restart) telling the core the time: a screenshot keeps a touch in progress on show."""
        if on:
            self._ticker.start()
        else:
            self._ticker.stop()

    def _on_tick(self) -> None:
        self.editor.tick(self.clock())
        if self.editor.robot_session.physics_lag() != self._shown_lag:
            self._update_status()

    def _show_pedal_key(self) -> None:
        """Every place that names the pedal key names the one set in Preferences."""
        name = QKeySequence(self.teach.pedal_key).toString()
        self.teaching_panel.set_pedal_name(name)
        self.actions["teach"].setText(f"&Teach: show what the last touch meant (or hold the pedal, {name})")

    def _on_pedal_problem(self, text: str) -> None:
        """A pedal device that cannot be read stays said in the status bar until it is fixed."""
        label = self._status_labels["pedal"]
        label.setText(f"Pedal: {short_message(text)}" if text else "")
        label.setToolTip(text)
        label.setVisible(bool(text))

    def _on_loading(self, done: int, total: int) -> None:
        """The user's meanings being loaded: a bar in the status bar until they are in."""
        self.load_progress.setVisible(total > 0)
        if total > 0:
            self.load_progress.setMaximum(total)
            self.load_progress.setValue(done)
        self._update_status()

    def _on_dirty_changed(self, dirty: bool) -> None:
        self.setWindowModified(dirty)

    def _on_history_changed(self) -> None:
        history = self.editor.history
        undo, redo = self.actions["undo"], self.actions["redo"]
        undo.setEnabled(history.can_undo)
        redo.setEnabled(history.can_redo)
        undo.setText(f"&Undo {history.undo_label()}".rstrip())
        redo.setText(f"&Redo {history.redo_label()}".rstrip())

    def _on_path_changed(self) -> None:
        self.setWindowTitle(f"{self.files.display_name()}[*] — touchmotion ({self.state.robot.name})")
        self.setWindowModified(self.editor.dirty)
        self._update_recent_menu()

    def _camera_key(self) -> str:
        """The camera is remembered per robot: a 1.5 m humanoid is not framed like a 0.5 m one."""
        return f"camera/{self.state.robot.name}"

    def _on_camera_changed(self) -> None:
        self.settings.setValue(self._camera_key(), self.view.renderer.camera_state())

    def _update_recent_menu(self) -> None:
        menu = next((a.menu() for a in self.menuBar().actions() if a.menu() and a.text() == "&File"), None)
        recent = next((a.menu() for a in menu.actions() if a.menu()), None) if menu else None
        if recent is None:
            return
        recent.clear()
        for path in self.files.recent():
            recent.addAction(path, lambda p=path: self.files.open_recent(p))
        recent.setEnabled(bool(self.files.recent()))

    def _update_status(self) -> None:
        labels = self._status_labels
        labels["robot"].setText(f"Robot: {self.state.robot.name}")
        teaching = self.editor.teaching
        loading = " (loading…)" if teaching.loading else ""
        prior = f" (+ {', '.join(teaching.prior.users)})" if teaching.prior is not None else ""
        labels["user"].setText(f"User: {teaching.user}{prior}{loading}")
        labels["user"].setToolTip(f"{teaching.user}: {meanings(teaching.interpreter.n_examples)}, interpreted by the "
                                  f"{teaching.method} method (Edit → Preferences)"
                                  + (f". {teaching.prior_note()}" if prior else ""))
        provision = self.editor.teaching.active
        labels["mode"].setText("Mode: <b>touch-meaning provision</b>" if provision else "Mode: motion development")
        session = self.editor.robot_session
        self._shown_lag = session.physics_lag()  # a simulation that runs behind real time says so
        lag = f" — <b>{self._shown_lag}</b>" if self._shown_lag else ""
        labels["backend"].setText(f"Backend: {session.name if session.connected else 'model only'}{lag}")
        if self.state.show_recording:
            labels["view"].setText("<b>View: the recorded run</b>")
        else:
            live = self.state.live is not None and self.editor.robot_session.connected
            labels["view"].setText("View: the robot live" if live else "View: the motion")

    def _on_mode_changed(self, active: bool) -> None:
        self._update_status()

    def _on_live_changed(self) -> None:
        if (self.state.live is None) != (self._shown_live is None) or self.state.show_recording != self._shown_rec:
            self._shown_live, self._shown_rec = self.state.live, self.state.show_recording
            self._update_status()

    def _start_session(self, folder: Path) -> None:
        """Every editing session is recorded (sessions/<time>.jsonl in the user data folder)."""
        stamp = time.strftime("%Y%m%d-%H%M%S")
        try:
            self.recorder = SessionRecorder(folder / f"{stamp}-{self.state.robot.name}.jsonl", self.editor,
                                            on_failure=self._on_message)
        except OSError as exc:
            self._on_message(f"Not recording this session: {exc.strerror or exc}")

    def _on_robot_stopped(self, reason: str) -> None:
        self._on_message(f"Robot stopped: {reason}. Robot → Resume after a stop")

    def _on_escape(self) -> None:
        """Esc: discard the touch in progress; with none, stop the robot (emergency stop); with
        neither, nothing (there is nothing to discard)."""
        if self.state.touch.active:
            self.editor.discard_touch()
        else:
            self.editor.emergency_stop("emergency stop (Esc)")

    def _on_power_toggled(self, joint: int, on: bool) -> None:
        self.editor.robot_session.set_joint_power(joint, on)

    def _on_connection_changed(self, name: str) -> None:
        self.joint_panel.show_power(bool(name))
        self._update_status()
        self._on_message(f"Connected: {name}" if name else "Robot disconnected")

    def _on_user_changed(self, user: str) -> None:
        self._update_status()
        self._build_users_menu()

    def _build_users_menu(self) -> None:
        menu = next((a.menu() for a in self.menuBar().actions() if a.menu() and a.text() == "&Users"), None)
        if menu is None:
            menu = self.menuBar().insertMenu(self.menuBar().actions()[-1], QMenu("&Users", self)).menu()
            menu.aboutToShow.connect(self.teach.update_prior_actions)
        menu.clear()
        group = QActionGroup(menu)
        teaching = self.editor.teaching
        for user in teaching.users():
            action = menu.addAction(user, lambda u=user: self.teach.select_user(u))
            action.setCheckable(True)
            action.setChecked(user == teaching.user)
            group.addAction(action)
        menu.addSeparator()
        available = teaching.available
        for text, slot in (("&New user…", self.teach.new_user), ("&Rename user…", self.teach.rename_user),
                           ("&Delete user…", self.teach.delete_user), ("&Export meanings…", self.teach.export_user),
                           ("&Import meanings…", self.teach.import_user)):
            menu.addAction(text, slot).setEnabled(available)
        menu.addSeparator()
        self.teach.add_prior_actions(menu)

    def stretch_range(self) -> None:
        selected = self.timeline.selected_range()
        if selected is None:
            self._on_message("Select a time range first (Edit → Select time range, Ctrl+G)")
            return
        start, end = selected
        length, ok = QInputDialog.getDouble(
            self, "Stretch time range", f"New length of {start:.3f} s .. {end:.3f} s (now {end - start:.3f} s):",
            end - start, 0.01, 600.0, 3)
        if ok:
            self.editor.retime(start, end, start + length)
            self.timeline.range.setRegion((start, start + length))

    def show_analysis(self) -> None:
        """Pick session files (this editor records one per run) and show the thesis's analyses."""
        from PySide6.QtWidgets import QFileDialog

        from app.gui.analysis_window import AnalysisWindow

        folder = self.recorder.path.parent if self.recorder is not None else Path.cwd()
        names, _ = QFileDialog.getOpenFileNames(self, "Sessions to analyse", str(folder), "Sessions (*.jsonl)")
        if names:
            AnalysisWindow([Path(n) for n in names], self).show()

    def show_preferences(self) -> None:
        dialog = PreferencesDialog(self.settings, self.state.touch, self, method=self.editor.teaching.method)
        if dialog.exec():
            self.teach.set_method(dialog.chosen_method())
            self.editor.ask_when_unsure = dialog.ask_when_unsure.isChecked()
            self.teach.set_pedal_key(pedal_key_from_settings(self.settings))
            self._show_pedal_key()
            self.teach.open_pedal_device(str(self.settings.value("teach/pedal_device", "") or ""))

    def show_shortcuts(self) -> None:
        """The shortcut table in a scrolling dialog that fits a small screen."""
        from PySide6.QtWidgets import QDialog, QDialogButtonBox, QTextBrowser

        dialog = QDialog(self)
        dialog.setObjectName("shortcuts_dialog")
        dialog.setWindowTitle("Keyboard shortcuts")
        column = QVBoxLayout(dialog)
        text = QTextBrowser()
        text.setHtml(shortcuts_html(QKeySequence(self.teach.pedal_key).toString()))
        column.addWidget(text)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Close)
        buttons.rejected.connect(dialog.reject)
        column.addWidget(buttons)
        screen = self.screen().availableGeometry() if self.screen() else None
        height = min(640, int(0.8 * screen.height())) if screen else 560
        dialog.resize(560, height)
        dialog.show()
        self.shortcuts_dialog = dialog

    def show_about(self) -> None:
        QMessageBox.about(self, "About touchmotion",
                          "Teaching-by-touching motion editor for small humanoid robots.")

    # -- layout and closing ------------------------------------------------------------------

    def _restore_layout(self) -> None:
        geometry = self.settings.value("window/geometry")
        state = self.settings.value("window/state")
        if geometry is not None:
            self.restoreGeometry(geometry)
        if state is not None:
            self.restoreState(state)
        camera = self.settings.value(self._camera_key())
        if isinstance(camera, dict):
            try:
                self.view.renderer.set_camera_state(camera)
            except (KeyError, TypeError, ValueError):
                self.settings.remove(self._camera_key())

    def closeEvent(self, event) -> None:
        if not self.files.ready_to_close():  # asks about unsaved changes; waits for a save being written
            event.ignore()
            return
        self._ticker.stop()
        self.teach.close()  # a meanings import or export under way ends first
        self.editor.close()
        self.robot_menu.connector.close()  # a robot still being opened or closed is closed
        self.teach.open_pedal_device("")
        if self.recorder is not None:
            self.recorder.close()
        QApplication.instance().removeEventFilter(self.teach)
        self.files.remove_autosave()
        self.files.close()
        self.settings.setValue("window/geometry", self.saveGeometry())
        self.settings.setValue("window/state", self.saveState())
        event.accept()
