"""Robot → Serve: the ASCII server (app/server) inside the editor window, sharing its editor, its
document and its robot.  The server runs on its own thread; every call it makes into the editor
waits in ``Editor.calls`` until the window's tick runs it on the GUI thread."""

from __future__ import annotations

from typing import TYPE_CHECKING

from PySide6.QtGui import QAction
from PySide6.QtWidgets import QLabel, QMainWindow, QMenu

from app.core.editor import Editor

if TYPE_CHECKING:
    from app.server.server import AsciiServer

DEFAULT_PORT = 7650


class ServeAction:
    """A checkable menu item that starts and stops the server; the status bar shows its address."""

    def __init__(self, window: QMainWindow, editor: Editor, menu: QMenu, port: int = DEFAULT_PORT):
        self.window = window
        self.editor = editor
        self.port = port
        self.server: AsciiServer | None = None
        self.action: QAction = menu.addAction("Ser&ve (ASCII commands on 127.0.0.1)")
        self.action.setObjectName("action_serve")
        self.action.setCheckable(True)
        self.action.toggled.connect(self._on_toggled)
        self.label = QLabel("")
        window.statusBar().addPermanentWidget(self.label)
        self.label.hide()
        window.destroyed.connect(self._stop_server)

    def _on_toggled(self, on: bool) -> None:
        if on:
            self.start()
        else:
            self.stop()

    def start(self) -> None:
        if self.server is not None:
            return
        from app.server.server import AsciiServer, ServerConfig  # the window opens without it

        for port in (self.port, 0):  # the usual port, or any free one when it is taken
            server = AsciiServer(self.editor, ServerConfig(port=port), tick_editor=False)
            try:
                host, bound = server.start_in_thread()
            except OSError as exc:
                problem = exc
                continue
            self.server = server
            self.label.setText(f"Serving on {host}:{bound}")
            self.label.show()
            self.window.statusBar().showMessage(f"listening on {host}:{bound} (H; lists the commands)", 8000)
            return
        self.window.statusBar().showMessage(f"Cannot serve: {problem}", 8000)
        self.action.setChecked(False)

    def stop(self) -> None:
        self._stop_server()
        self.label.hide()

    def _stop_server(self) -> None:
        """(Also when the window is gone, with its widgets.)"""
        server, self.server = self.server, None
        if server is not None:
            server.stop_thread()
