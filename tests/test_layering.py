"""robot/, interpret/, sim/, the editor core app/core/, the server app/server/ and the command
line app/cli/ import with Qt made unimportable; the imports run one way (docs/architecture.md):
app.cli -> app.gui -> widgets, app.server -> app.core -> interpret/sim -> robot, widgets ->
interpret/robot; and no module imports itself through others, counting imports inside functions."""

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
for package in ("robot", "interpret", "sim", "app.core", "app.server", "app.cli"):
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
                   "app.core.session_log", "app.core.robot_session", "app.server.server", "app.server.client",
                   "app.cli.main", "robot.formats.motion_io", "robot.emulators.pty_robot"):
        assert module in names.split()


def test_the_blocker_really_blocks_qt():
    script = BLOCK_QT.replace('for package in ("robot", "interpret", "sim", "app.core", "app.server",'
                              ' "app.cli"):', 'for package in ("widgets",):')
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


ALLOWED = {  # what each layer of app/ may import of app/ and widgets/
    "app/core": ("app.core",),
    "app/server": ("app.core", "app.server"),
    "app/gui": ("app.core", "app.server", "app.gui", "widgets"),
    "app/cli": ("app.core", "app.server", "app.gui", "app.cli"),
}


def test_arrows_run_one_way():
    """widgets import nothing of app/ (they are given narrow models); each layer of app/ imports
    only the layers below it; robot/ imports none of the layers above it."""
    for path, module in _imports("widgets"):
        assert module.split(".")[0] != "app", f"widgets/{path.name} imports {module}"
    for folder, allowed in ALLOWED.items():
        for path, module in _imports(folder):
            if module.split(".")[0] in ("app", "widgets"):
                assert module.startswith(allowed), f"{folder}/{path.name} imports {module}"
    loose = sorted(p.name for p in (ROOT / "app").glob("*.py") if p.name != "__init__.py")
    assert loose == [], f"modules of app/ outside its layers: {loose}"
    for folder in ("robot", "interpret", "sim"):
        for path, module in _imports(folder):
            assert module.split(".")[0] not in ("app", "widgets"), f"{folder}/{path.name} imports {module}"
    for path, module in _imports("robot"):
        assert module.split(".")[0] not in ("interpret", "sim"), f"robot/{path.name} imports {module}"


def _module_graph():
    """Module -> the project's modules it imports, counting imports inside functions and under
    TYPE_CHECKING (a cycle hidden in a function is still a cycle)."""
    import ast

    packages = ("app", "widgets", "robot", "interpret", "sim")
    files = {}
    for package in packages:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            files[".".join(parts)] = path
    graph = {}
    for module, path in files.items():
        targets = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [f"{node.module}.{alias.name}" for alias in node.names]
                targets.update(name for name in names if name in files)
                targets.add(node.module)
            elif isinstance(node, ast.Import):
                targets.update(alias.name for alias in node.names)
        graph[module] = {t for t in targets if t in files and t != module}
    return graph


def _cycles(graph):
    """The strongly connected groups of more than one module (Tarjan), each sorted."""
    index, low, stack, on_stack, groups = {}, {}, [], set(), []

    def visit(node):
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for target in graph[node]:
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in on_stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            group = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                group.append(member)
                if member == node:
                    break
            if len(group) > 1:
                groups.append(sorted(group))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return groups


def test_the_cycle_finder_finds_a_cycle_through_a_function():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_no_module_imports_itself_through_others():
    """No import cycle among the project's modules, imports inside functions included."""
    cycles = _cycles(_module_graph())
    assert cycles == [], "import cycles: " + "; ".join(" <-> ".join(group) for group in cycles)
