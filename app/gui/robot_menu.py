"""The Robot menu: connect the simulated robot (in an environment, on the floor or on a stand) or a
serial robot, disconnect, emergency stop and resume, and the recording of the last run.  Every
connection goes through the editor core's one backend factory, opened and closed off the GUI thread
(app.gui.robot_connector: ``Editor.begin_connect``/``finish_connect``), so the robot connected meanwhile
stays stoppable by Esc."""

from __future__ import annotations

from pathlib import Path

from PySide6.QtGui import QAction
from PySide6.QtWidgets import QMainWindow, QMenu

from app.core.backends import BackendError
from app.core.editor import Editor
from app.gui.data_folder import user_data_dir
from app.gui.robot_connector import ConnectJob, RobotConnector
from robot.servo_setup import adopt_hardware, existing_user_copy, toml_to_write
from sim.environment import ENVIRONMENTS


def build_robot_menu(window: QMainWindow, editor: Editor, before: QAction) -> QMenu:
    session = editor.robot_session
    menu = QMenu("&Robot", window)
    window.menuBar().insertMenu(before, menu)
    menu.connector = RobotConnector(editor, menu)
    menu.connector.failed.connect(lambda message: window.statusBar().showMessage(message, 8000))
    simulate = menu.addMenu("&Simulate (MuJoCo)")
    for env, text in ENVIRONMENTS:
        simulate.addAction(text, lambda e=env: connect(window, editor, f"sim:{e}"))
    simulate.addSeparator()
    simulate.addAction("On a &stand (fixed base)", lambda: connect(window, editor, "sim:flat,stand"))
    menu.addAction("Connect serial &port…", lambda: ask_serial(window, editor))
    menu.addAction("&Disconnect", menu.connector.disconnect)
    menu.addAction("Reset the simulated robot (back on its feet)", session.reset_simulation)
    menu.addAction("&Pause / resume physics", session.toggle_physics_pause)
    menu.addAction("&Calibrate the skin…", lambda: calibrate_skin(window, editor))
    menu.addAction("Set up ser&vos…", lambda: setup_servos(window, editor))
    robust = getattr(window, "robust", None)  # app.gui.robust_controller.RobustController
    if robust is not None:
        build = menu.addAction("Build &motion graph (for robust playback)…", robust.build_graph)
        build.setObjectName("action_build_motion_graph")
    menu.addSeparator()
    from app.gui.serve_action import ServeAction

    menu.serve = ServeAction(window, editor, menu)
    menu.addSeparator()
    stop = menu.addAction("&Emergency stop (Esc)", session.emergency_stop)
    stop.setObjectName("action_emergency_stop")
    menu.addAction("&Resume after a stop", session.resume)
    menu.addSeparator()
    show = menu.addAction("Show the &recorded run (Play replays it; untick to run the motion again)")
    show.setCheckable(True)
    show.setObjectName("action_show_recording")
    show.toggled.connect(lambda on: editor.state.set_recording(editor.state.recording, on))
    editor.state.live_changed.connect(lambda: _sync_check(show, editor))
    use_user_copy(window, editor)
    return menu


def _sync_check(action: QAction, editor: Editor) -> None:
    wanted = editor.state.show_recording
    action.setEnabled(editor.state.recording is not None)
    if action.isChecked() != wanted:
        action.blockSignals(True)
        action.setChecked(wanted)
        action.blockSignals(False)


def connect(window: QMainWindow, editor: Editor, spec: str) -> ConnectJob | None:
    """Start connecting the backend ``spec`` names (off the GUI thread; ``wait()`` on the job for
    it); None for a wrong spec.  A failure is told in the status bar."""
    try:
        job = window.robot_menu.connector.connect(spec)
    except BackendError as exc:
        window.statusBar().showMessage(str(exc), 8000)
        return None
    window.statusBar().showMessage(f"Connecting {job.connecting.spec}… (Esc cancels)")
    return job


def serial_prompt(robot) -> str:
    """The Connect serial port dialog's text: what to type, and the protocol a device alone is spoken
    to with (robot.toml's ``[hardware]``)."""
    from app.core.backends import PROTOCOL_TITLES, robot_kind

    try:
        kind = robot_kind(robot)
        speaks = (f"A device alone is spoken to in {PROTOCOL_TITLES[kind]} at {robot.sidecar.baud} baud, "
                  f"as {robot.name}'s robot.toml says ([hardware] protocol, baud).")
    except BackendError as exc:
        speaks = f"{exc}: type the whole spec."
    return ("Device (e.g. /dev/ttyUSB0, or the path `main.py emulate` printed), or the whole backend "
            "spec: serial|dynamixel|feetech|hiwonder:DEVICE[@BAUD].\n" + speaks)


def ask_serial(window: QMainWindow, editor: Editor, ask=None) -> ConnectJob | None:
    """Robot → Connect serial port…: a device (spoken to as robot.toml's ``[hardware]`` says) or a
    whole backend spec as typed.  ``ask(title, text)`` gives (answer, ok): a QInputDialog by default."""
    from PySide6.QtWidgets import QInputDialog

    from app.core.backends import port_spec

    if ask is None:
        def ask(title, text):
            return QInputDialog.getText(window, title, text, text=getattr(window, "_last_port", ""))
    answer, ok = ask("Connect serial port", serial_prompt(editor.state.robot))
    if not ok or not answer.strip():
        return None
    window._last_port = answer.strip()
    try:
        spec = port_spec(answer, editor.state.robot)
    except BackendError as exc:
        window.statusBar().showMessage(str(exc), 8000)
        return None
    return connect(window, editor, str(spec))


def setup_servos(window: QMainWindow, editor: Editor) -> None:
    """The servo setup assistant; it opens the bus itself, so the robot is disconnected (and closed) first."""
    from app.gui.servo_setup_dialog import ServoSetupDialog

    robot = editor.state.robot
    if robot.sidecar.path is None:
        window.statusBar().showMessage(f"{robot.name} has no robot.toml to write the servos to", 6000)
        return
    toml, copy = toml_to_write(robot, data_dir(window))  # a bundled robot: the user's copy, never resources/
    connector = window.robot_menu.connector
    connector.disconnect()
    connector.after_pending(lambda: ServoSetupDialog(robot, toml, parent=window, user_copy=copy).exec())


def data_dir(window: QMainWindow) -> Path:
    """The user data folder the window keeps its files in (meanings.sqlite, autosave/, robots/)."""
    return getattr(window, "data_dir", None) or user_data_dir()


def use_user_copy(window: QMainWindow, editor: Editor) -> Path | None:
    """A bundled robot the user set up servos for takes its ``[hardware]`` from the user's copy
    (robots/NAME/robot.toml in the data folder), so the editor drives the servos set up in an earlier
    session; the status bar says so.  Returns that robot.toml, or None."""
    robot = editor.state.robot
    toml = existing_user_copy(robot, data_dir(window))
    if toml is None:
        return None
    messages = getattr(window, "messages", None)  # app.gui.messages.MessageLog: kept in the window's log
    tell = messages.show if messages is not None else (lambda text: window.statusBar().showMessage(text, 10000))
    try:
        adopt_hardware(robot, toml)
    except (OSError, ValueError) as exc:  # RobotDescriptionError is a ValueError
        tell(f"Your servo setup of {robot.name} in {toml} is not used: {exc}")
        return None
    tell(f"{robot.name}: the servos of your copy, {toml} (Robot → Set up servos… wrote it)")
    return toml


def calibrate_skin(window: QMainWindow, editor: Editor) -> None:
    if not editor.robot_session.can("calibrate"):
        window.statusBar().showMessage("Connect a robot with a skin first (Robot → Connect serial port)", 6000)
        return
    from app.gui.calibration_dialog import CalibrationDialog

    CalibrationDialog(editor.robot_session, window).exec()
