"""robot/, interpret/, sim/ and the editor core app/core/ import with Qt made unimportable, and the
imports run one way: app -> widgets -> app.core -> interpret/sim -> robot (ARCHITECTURE.md)."""

import subprocess
import sys

from conftest import ROOT

BLOCK_QT = r"""
import importlib, importlib.abc, pkgutil, sys
class BlockQt(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("PySide6", "shiboken6", "pyqtgraph", "PyQt5", "PyQt6", "qtpy"):
            raise ImportError(f"Qt is not allowed here: {name}")
        return None
sys.meta_path.insert(0, BlockQt())
imported = []
for package in ("robot", "interpret", "sim", "app.core", "app.server"):
    module = importlib.import_module(package)
    imported.append(package)
    for info in pkgutil.walk_packages(module.__path__, package + "."):
        importlib.import_module(info.name)
        imported.append(info.name)
print(len(imported), " ".join(imported))
"""


def test_core_packages_import_without_qt():
    result = subprocess.run([sys.executable, "-c", BLOCK_QT], cwd=ROOT, capture_output=True, text=True,
                            timeout=120, env={"MUJOCO_GL": "disable", "PATH": "/usr/bin:/bin"})
    assert result.returncode == 0, result.stderr
    count, names = result.stdout.split(" ", 1)
    assert int(count) >= 10, names
    for module in ("robot.model", "robot.motion", "interpret.kernel", "sim.render", "app.core.editor",
                   "app.core.session_log", "app.core.robot_session", "app.server.server", "app.server.client"):
        assert module in names.split()


def test_the_blocker_really_blocks_qt():
    script = BLOCK_QT.replace('for package in ("robot", "interpret", "sim", "app.core", "app.server"):',
                              'for package in ("widgets",):')
    result = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=120,
                            env={"MUJOCO_GL": "disable", "PATH": "/usr/bin:/bin"})
    assert result.returncode != 0
    assert "Qt is not allowed here" in result.stderr


def _imports(folder):
    import ast

    for path in sorted((ROOT / folder).rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module:
                yield path, node.module
            elif isinstance(node, ast.Import):
                for alias in node.names:
                    yield path, alias.name


def test_arrows_run_one_way():
    """widgets import only the core of app/; the core never imports widgets or the Qt half of app/;
    robot/ imports none of the layers above it."""
    for path, module in _imports("widgets"):
        if module.startswith("app"):
            assert module.startswith("app.core"), f"{path.name} imports {module} (the Qt half of app/)"
    for path, module in _imports("app/server"):
        assert not module.startswith("widgets"), f"{path.name} imports {module}"
        if module.startswith("app."):
            assert module.startswith(("app.core", "app.server")), f"{path.name} imports {module} (the Qt half of app/)"
    for path, module in _imports("app/core"):
        assert not module.startswith("widgets"), f"{path.name} imports {module}"
        if module.startswith("app."):
            assert module.startswith("app.core"), f"{path.name} imports {module} (the Qt half of app/)"
    for folder in ("robot", "interpret", "sim"):
        for path, module in _imports(folder):
            assert module.split(".")[0] not in ("app", "widgets"), f"{folder}/{path.name} imports {module}"
    for path, module in _imports("robot"):
        assert module.split(".")[0] not in ("interpret", "sim"), f"robot/{path.name} imports {module}"
