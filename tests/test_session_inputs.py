"""Sessions holding absurd values (huge integers, NaN, infinities, wrong types, paths as robot
names) are refused by replay, analyze and the replay window with a message that names the session
file, the line and the field; nothing else is raised and no path a session names is followed."""

import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from app.cli.main import main
from app.core.session_log import Replayer, read_session
from conftest import ROOT
from robot.errors import InputError

SESSION = ROOT / "resources" / "sessions" / "direct-teacher.jsonl"
LINES = SESSION.read_text().splitlines()[:30]


def write_session(path, events, raw: dict[int, str] | None = None):
    """``events`` as JSONL; ``raw`` replaces whole lines by the text given (invalid JSON allowed)."""
    lines = [json.dumps(event, allow_nan=True) for event in events]
    for index, text in (raw or {}).items():
        lines[index] = text
    path.write_text("\n".join(lines) + "\n", errors="surrogatepass")
    return path


def events():
    return [json.loads(line) for line in LINES]


def first(events, kind):
    return next(k for k, event in enumerate(events) if event["type"] == kind)


def test_a_number_of_5000_digits_names_the_file_line_and_field(tmp_path):
    session = events()
    k = first(session, "touch")
    cursor = f'"cursor_s": {json.dumps(session[k]["cursor_s"])}'
    line = json.dumps(session[k]).replace(cursor, '"cursor_s": ' + "9" * 5000)
    path = write_session(tmp_path / "huge.jsonl", session, {k: line})
    with pytest.raises(InputError) as caught:
        read_session(path)
    message = str(caught.value)
    assert message.startswith(str(path)) and f"line {k + 1}" in message and "cursor_s" in message
    assert "4300 digits" in message


def test_main_replay_of_a_huge_number_is_an_error_not_a_traceback(tmp_path, capsys):
    session = events()
    path = write_session(tmp_path / "huge.jsonl", session, {3: '{"type": "touch", "cursor_s": ' + "7" * 5000 + "}"})
    assert main(["replay", "--headless", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {path}: line 4") and "Traceback" not in err


@pytest.mark.parametrize("name, kind", [("nosuchrobot", "a name"), ("../../../../etc", "a path"),
                                        ("/etc", "a path"), ("resources/robots/vision4g", "a path"), (".", "a path")])
def test_a_header_robot_is_a_bundled_name_never_a_path(tmp_path, capsys, monkeypatch, name, kind):
    import robot.model

    session = events()
    session[0]["robot"] = name
    path = write_session(tmp_path / "robot.jsonl", session)
    monkeypatch.chdir(ROOT)  # where "resources/robots/vision4g" would be found, were it followed
    followed = []
    monkeypatch.setattr(robot.model, "resolve_robot_files", followed.append)
    assert main(["replay", "--headless", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {path}: line 1: robot: ") and f"is {kind}, not a bundled robot" in err
    assert "--robot" in err and followed == []


def test_analyze_refuses_a_session_naming_a_path_as_its_robot(tmp_path):
    from app.cli.analyze import load_users

    session = events()
    session[0]["robot"] = "../../../../etc"
    path = write_session(tmp_path / "robot.jsonl", session)
    with pytest.raises(InputError, match=r"robot.jsonl: line 1: robot: '../../../../etc' is a path"):
        load_users([str(path)], None, None)


def test_analyze_refuses_a_meaning_database_naming_a_path_as_its_robot(tmp_path):
    from app.cli.analyze import load_users
    from interpret.store import Example, MeaningStore

    path = tmp_path / "m.sqlite"
    with MeaningStore(path) as store:
        store.add_example("ana", Example(np.eye(3)[0], np.zeros(2), np.full(2, 0.1), "../../etc"))
    with pytest.raises(InputError, match=r"m.sqlite: user ana: robot: '../../etc' is a path"):
        load_users([str(path)], None, None)


def test_the_session_of_a_robot_of_ones_own_replays_with_an_explicit_robot(tmp_path, capsys):
    """The header names a robot that is not bundled; the folder given with --robot is used, when it
    bears that name."""
    import shutil

    folder = tmp_path / "mine"
    shutil.copytree(ROOT / "resources" / "robots" / "vision4g", folder)
    session = events()
    session[0]["robot"] = "mine"
    path = write_session(tmp_path / "s.jsonl", session)
    assert main(["replay", "--headless", "--robot", str(folder), str(path)]) in (0, 1)
    assert "error" not in capsys.readouterr().err


@pytest.mark.parametrize("field, value", [("cursor_s", math.nan), ("cursor_s", math.inf), ("cursor_s", 10**400),
                                          ("cursor_s", "1.0"), ("context", [1e308] * 24), ("context", [10**400] * 24),
                                          ("intensities", {}), ("delta", [math.nan] * 22)])
def test_bad_touch_values_name_the_line_and_field(tmp_path, vision4g, field, value):
    session = events()
    k = first(session, "touch")
    session[k][field] = value
    path = write_session(tmp_path / "touch.jsonl", session)
    with pytest.raises(InputError) as caught:
        Replayer(read_session(path), vision4g, path).run()
    message = str(caught.value)
    assert message.startswith(f"{path}: line {k + 1}") and field in message


def test_a_bad_value_inside_a_logged_motion_names_the_line_and_the_motion_field(tmp_path, vision4g):
    session = events()
    session[0]["motion"]["keyframes"][0]["time_s"] = math.inf
    path = write_session(tmp_path / "motion.jsonl", session)
    with pytest.raises(InputError, match=r"motion.jsonl: line 1: motion: keyframes\[0\]\.time_s: expected"):
        Replayer(read_session(path), vision4g, path)


@pytest.mark.parametrize("field, value", [("wall_s", "soon"), ("wall_s", math.nan), ("i", 10**400)])
def test_bad_times_and_sequence_numbers_are_refused_when_read(tmp_path, field, value):
    session = events()
    session[5][field] = value
    path = write_session(tmp_path / "times.jsonl", session)
    with pytest.raises(InputError, match=rf"times.jsonl: line 6: {field}: "):
        read_session(path)


def test_a_header_user_that_is_not_text_is_refused(tmp_path):
    session = events()
    session[0]["user"] = "\ud800"
    path = write_session(tmp_path / "user.jsonl", session)
    with pytest.raises(InputError, match="line 1: user"):
        read_session(path)


def test_the_replay_window_stops_at_a_damaged_event_and_says_where(qtbot, vision4g, tmp_path):
    from app.gui.replay_window import open_replay_window

    session = events()
    k = first(session, "touch")
    session[k]["context"] = [10**400] * 24
    path = write_session(tmp_path / "window.jsonl", session)
    window, bar = open_replay_window(read_session(path), vision4g, path)
    qtbot.addWidget(window)
    with qtbot.waitSignal(bar.failed, timeout=20000) as failed:
        bar.speed.setValue(20.0)
        bar.play.setChecked(True)
    assert failed.args[0].startswith(f"{path}: line {k + 1}") and "context" in failed.args[0]
    assert not bar.play.isChecked() and "stopped" in bar.label.text()
    assert f"line {k + 1}" in window.statusBar().currentMessage()
    bar.jump(len(session) - 1)  # jumping past it stops there again
    assert bar.error.startswith(str(path))
    window.editor.history.set_clean()


NASTY = [10**400, 10**5000, -(10**5000), math.nan, math.inf, -math.inf, 1e308, "x", None, True, [], {},
         [[[[1]]]], "../../../../etc", "\ud800", 2**63, -1, 0, 1e-320]


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_any_value_anywhere_in_a_session_is_replayed_or_refused_naming_the_line(tmp_path, vision4g, data):
    session = events()
    k = data.draw(st.integers(0, len(session) - 1))
    node = session[k]
    while True:
        keys = list(node) if isinstance(node, dict) else list(range(len(node)))
        if not keys:
            break
        key = data.draw(st.sampled_from(keys))
        if isinstance(node[key], (dict, list)) and node[key] and data.draw(st.booleans()):
            node = node[key]
            continue
        node[key] = data.draw(st.sampled_from(NASTY))
        break
    path = tmp_path / "fuzz.jsonl"
    import sys

    limit = sys.get_int_max_str_digits()
    sys.set_int_max_str_digits(0)  # to write what a hostile file holds
    try:
        write_session(path, session)
    finally:
        sys.set_int_max_str_digits(limit)
    try:
        Replayer(read_session(path), vision4g, path).run()
    except InputError as exc:
        assert str(exc).startswith(f"{path}: line ")
