"""The window's actions, menus and toolbar, and the keyboard-shortcut table (Help → Keyboard
shortcuts and the README list the same table)."""

from __future__ import annotations

from collections.abc import Callable

from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QMainWindow, QMenu, QToolBar

from sim.render import CAMERA_PRESETS

# (menu, key, text, shortcut); shortcut "" = none.  One table for menus, help and README.
ACTIONS: list[tuple[str, str, str, str]] = [
    ("File", "new", "&New", "Ctrl+N"),
    ("File", "new_cpg", "New &CPG motion (periodic, edited by touches while it runs)", "Ctrl+Shift+N"),
    ("File", "open", "&Open…", "Ctrl+O"),
    ("File", "save", "&Save", "Ctrl+S"),
    ("File", "save_as", "Save &As…", "Ctrl+Shift+S"),
    ("File", "import", "&Import Webots/CSV…", "Ctrl+I"),
    ("File", "export", "&Export Webots/CSV…", "Ctrl+E"),
    ("File", "quit", "&Quit", "Ctrl+Q"),
    ("Edit", "undo", "&Undo", "Ctrl+Z"),
    ("Edit", "redo", "&Redo", "Ctrl+Shift+Z"),
    ("Edit", "add_keyframe", "&Add keyframe at cursor", "K"),
    ("Edit", "delete_keyframe", "&Delete keyframe at cursor", "Delete"),
    ("Edit", "duplicate_keyframe", "D&uplicate keyframe", "Ctrl+D"),
    ("Edit", "copy_posture", "&Copy posture", "Ctrl+C"),
    ("Edit", "paste_posture", "&Paste posture", "Ctrl+V"),
    ("Edit", "paste_joint", "Paste selected &joint only", "Ctrl+Shift+V"),
    ("Edit", "mirror", "&Mirror left ↔ right", "M"),
    ("Edit", "reset_posture", "&Reset to default posture", "Ctrl+R"),
    ("Edit", "interpolation_linear", "Segment from this keyframe: &linear", ""),
    ("Edit", "interpolation_smooth", "Segment from this keyframe: &smooth (no overshoot)", ""),
    ("Edit", "interpolation_minjerk", "Segment from this keyframe: minimum &jerk", ""),
    ("Edit", "select_range", "Select time ran&ge", "Ctrl+G"),
    ("Edit", "stretch_range", "S&tretch selected range…", "Ctrl+T"),
    ("Edit", "preferences", "Pre&ferences…", "Ctrl+,"),
    ("Touch", "complete_touch", "&Apply touch now", "Return"),
    ("Touch", "discard_touch", "&Discard touch", "Escape"),
    ("Touch", "teach", "&Teach: show what the last touch meant (or hold the pedal, F9)", "T"),
    ("Touch", "remember", "&Remember the posture as the last touch's meaning", "Ctrl+Return"),
    ("Play", "play", "&Play / pause", "Space"),
    ("Play", "stop", "&Stop", "Ctrl+."),
    ("Play", "robust_playback", "&Robust playback on the robot (motion graph; again, Stop or Play ends it)", ""),
    ("Play", "previous_keyframe", "P&revious keyframe", "PgUp"),
    ("Play", "next_keyframe", "&Next keyframe", "PgDown"),
    ("View", "camera_perspective", "&Perspective camera", "0"),
    ("View", "camera_front", "&Front camera", "1"),
    ("View", "camera_right", "&Right side camera", "2"),
    ("View", "camera_back", "&Back camera", "3"),
    ("View", "camera_left", "&Left side camera", "4"),
    ("View", "camera_top", "&Top camera", "5"),
    ("View", "fit_timeline", "Fit &timeline", "Ctrl+0"),
    ("View", "analysis", "&Analysis of sessions…", "Ctrl+Shift+A"),
    ("View", "messages", "&Messages (every status-bar message of this session)…", ""),
    ("Help", "shortcuts", "&Keyboard shortcuts", "F1"),
    ("Help", "about", "&About", ""),
]

# what a CPG document has no use for (it has no keyframes; its touches are read by the fixed protocol)
KEYFRAME_ACTIONS = ("add_keyframe", "delete_keyframe", "duplicate_keyframe", "paste_posture", "paste_joint",
                    "mirror", "reset_posture", "interpolation_linear", "interpolation_smooth",
                    "interpolation_minjerk", "select_range", "stretch_range", "previous_keyframe",
                    "next_keyframe", "teach", "remember", "complete_touch", "export")

MOUSE_HELP = [
    ("Left press on the robot", "press that face (hold longer = press harder)"),
    ("Left drag elsewhere", "orbit the camera"),
    ("Right/middle drag, Shift+left drag", "pan the camera"),
    ("Wheel on the robot view", "zoom"),
    ("Drag the red cursor", "preview the motion; release selects the time"),
    ("Click the timeline", "put the cursor there (on a keyframe when near one)"),
    ("Drag a keyframe line", "retime the keyframe"),
    ("Drag the yellow range (Ctrl+G)", "select a time range to stretch (Ctrl+T)"),
    ("Drag a slider", "preview the joint; release commits one undo step"),
    ("Press a face while a CPG runs", "long (over half a cycle of its joint): offset; medium: amplitude; "
     "tap: phase; two taps: frequency multiple (on the torso: base frequency)"),
]

assert set(CAMERA_PRESETS) >= {k.removeprefix("camera_") for _, k, _, _ in ACTIONS if k.startswith("camera_")}


def build_actions(window: QMainWindow, handlers: dict[str, Callable[[], None]]) -> dict[str, QAction]:
    """Create every action, put it in its menu, and connect it to ``handlers[key]``."""
    actions: dict[str, QAction] = {}
    menus: dict[str, QMenu] = {}
    for menu_name, key, text, shortcut in ACTIONS:
        menu = menus.get(menu_name) or window.menuBar().addMenu(f"&{menu_name}")
        menus[menu_name] = menu
        action = QAction(text, window)
        action.setObjectName(f"action_{key}")
        if shortcut:
            action.setShortcut(QKeySequence(shortcut))
        if key in handlers:
            action.triggered.connect(lambda checked=False, k=key: handlers[k]())
        menu.addAction(action)
        actions[key] = action
        if key in ("export", "redo", "reset_posture", "stretch_range"):
            menu.addSeparator()
    menus["File"].insertMenu(actions["quit"], QMenu("Open &recent", window))
    toolbar = QToolBar("Main", window)
    toolbar.setObjectName("main_toolbar")
    for key in ("new", "open", "save", "undo", "redo", "add_keyframe", "delete_keyframe", "mirror", "play"):
        toolbar.addAction(actions[key])
    window.addToolBar(toolbar)
    return actions


def shortcuts_html(pedal_key: str = "F9") -> str:
    """The shortcut table; ``pedal_key``: the key set in Preferences, named where the pedal is."""
    rows = "".join(f"<tr><td><b>{QKeySequence(s).toString()}</b></td>"
                   f"<td>{t.replace('&', '').replace('pedal, F9', f'pedal, {pedal_key}')}</td></tr>"
                   for _, _, t, s in ACTIONS if s)
    rows += f"<tr><td><b>{pedal_key} (held)</b></td><td>the pedal: hold to show what a touch meant</td></tr>"
    mouse = "".join(f"<tr><td><b>{a}</b></td><td>{b}</td></tr>" for a, b in MOUSE_HELP)
    return f"<h3>Keyboard</h3><table>{rows}</table><h3>Mouse</h3><table>{mouse}</table>"
