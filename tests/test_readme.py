"""The README stays true: its first lines give the two commands; it lists every shortcut."""

from app.gui.actions import ACTIONS
from conftest import ROOT

README = (ROOT / "README.md").read_text()


def test_first_lines_give_the_two_commands():
    head = "\n".join(README.splitlines()[:10])
    assert "make run" in head and "make test" in head


def test_ci_runs_the_readme_test_command():
    assert "make test" in (ROOT / ".ci" / "run").read_text()


def test_every_shortcut_is_in_the_readme():
    table = README.split("## Keyboard and mouse", 1)[1].split("## Files", 1)[0]
    for _, _, text, shortcut in ACTIONS:
        if shortcut:
            assert shortcut in table, shortcut
            assert text.replace("&", "").rstrip("…").split(" (")[0] in table, text


def test_every_command_is_in_the_readme():
    from app.cli.main import build_parser

    commands = build_parser()._subparsers._group_actions[0].choices
    for command in commands:
        assert f"main.py {command}" in README or (command == "edit" and "main.py edit" in README)


def test_the_scripting_example_runs(tmp_path):
    """The README's script, as written, against the core (its two files redirected to tmp_path)."""
    import os

    code = README.split("## Scripting the editor", 1)[1].split("```python", 1)[1].split("```", 1)[0]
    code = code.replace('"my-meanings.sqlite"', repr(str(tmp_path / "m.sqlite")))
    code = code.replace('"kick-edited.json"', repr(str(tmp_path / "kick-edited.json")))
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        namespace = {}
        exec(compile(code, "README.md", "exec"), namespace)
    finally:
        os.chdir(cwd)
    editor = namespace["editor"]
    assert editor.interpreter.n_examples == 1
    assert (tmp_path / "kick-edited.json").exists()
    assert editor.motion.keyframes[editor.state.keyframe_at_cursor()].posture[editor.robot.joint_index["neck"]] != 0
