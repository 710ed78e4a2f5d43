"""Sessions: recording, the shipped sample sessions, replay through the editor code, damage."""

import json
import subprocess
import sys

import pytest

from app.core.editor import Editor
from app.core.session_log import Replayer, SessionRecorder, read_session
from app.core.session_teacher import teach_in_editor
from conftest import MOTIONS, ROOT
from interpret.teachers import DirectTeacher, motion_targets
from robot.errors import InputError

SESSIONS = ROOT / "resources" / "sessions"
SHORT = [SESSIONS / f"{name}-teacher.jsonl" for name in ("direct", "physical", "primitive")]  # quick to analyse


@pytest.mark.parametrize("name", ["direct", "physical", "primitive", "cases", "loose", "pairs"])
def test_the_shipped_sessions_replay_to_the_recorded_result(vision4g, name):
    events = read_session(SESSIONS / f"{name}-teacher.jsonl")
    result = Replayer(events, vision4g).run()
    assert result.touches >= 30 and len(result.examples) >= 5
    assert result.matches_recording, result.mismatches


def test_replay_command_json():
    result = subprocess.run([sys.executable, "main.py", "replay", str(SESSIONS / "direct-teacher.jsonl"), "--json"],
                            cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert set(report) >= {"events", "touches", "examples", "keyframes", "matches_recording"}
    assert report["matches_recording"] is True


def record(tmp_path, robot, targets):
    editor = Editor(robot, None, "tester", clock=lambda: 0.0)
    recorder = SessionRecorder(tmp_path / "s.jsonl", editor)
    teach_in_editor(DirectTeacher(robot), editor, targets)
    return editor, recorder


def test_every_event_is_on_disk_as_it_happens(tmp_path, vision4g):
    targets = motion_targets([MOTIONS / "kick.json"], vision4g)
    _, recorder = record(tmp_path, vision4g, targets)
    # not closed: a crash now leaves everything written so far
    kinds = [e["type"] for e in read_session(tmp_path / "s.jsonl")]
    assert kinds[0] == "header"
    assert {"press", "release", "touch", "mode", "taught", "motion"} <= set(kinds)
    recorder.close()
    assert read_session(tmp_path / "s.jsonl")[-1]["type"] == "end"


def test_a_killed_process_leaves_a_readable_session(tmp_path, vision4g):
    _, recorder = record(tmp_path, vision4g, motion_targets([MOTIONS / "kick.json"], vision4g))
    recorder.close()
    path = tmp_path / "s.jsonl"
    text = path.read_text()
    path.write_text(text[: len(text) - 40])  # the last line half written
    events = read_session(path)
    assert events[-1]["type"] != "end" and len(events) > 10
    assert Replayer(events, vision4g).run().touches > 0


def test_a_damaged_or_foreign_file_is_a_clear_error(tmp_path, vision4g, neony):
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"type": "header", "format": "touchmotion.session"}\n{oops\n{"type": "end"}\n')
    with pytest.raises(InputError, match="line 2"):
        read_session(bad)
    other = tmp_path / "other.jsonl"
    other.write_text('{"type": "note"}\n')
    with pytest.raises(InputError, match="header"):
        read_session(other)
    events = read_session(SESSIONS / "direct-teacher.jsonl")
    with pytest.raises(InputError, match="vision4g"):
        Replayer(events, neony)


def test_a_changed_interpreter_is_detected(vision4g, tmp_path):
    events = read_session(SESSIONS / "direct-teacher.jsonl")
    for event in events:
        if event["type"] == "taught":
            event["delta"][0] += 0.5  # the recording says something else was taught
            break
    result = Replayer(events, vision4g).run()
    assert not result.matches_recording


def test_analyze_reproduces_the_thesis_findings_on_the_teachers_sessions(tmp_path):
    import csv

    result = subprocess.run([sys.executable, "main.py", "analyze", *(str(p) for p in SHORT),
                             "--out", str(tmp_path)], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    for name in ("usage_all.png", "user_mds.png", "teaching_curve_direct-teacher.png", "rules_physical-teacher.csv",
                 "nmi_sensor_motor_primitive-teacher.csv", "subspace_direct-teacher.csv", "table3_1.csv"):
        assert (tmp_path / name).stat().st_size > 100, name
    # the teaching ratio falls
    rows = list(csv.DictReader((tmp_path / "teaching_curve_physical-teacher.csv").open()))
    assert float(rows[-1]["taught_per_touch"]) < float(rows[10]["taught_per_touch"])
    # users of different abstraction levels land apart
    distances = list(csv.DictReader((tmp_path / "user_distance.csv").open()))
    assert all(float(v) > 0.5 for row in distances for k, v in row.items() if k not in ("user", row["user"]))
    # kernel regression generalises across datasets better than ridge
    table = {(r["method"], r["trained_on"], r["tested_on"]): float(r["mean_l2_error_rad"])
             for r in csv.DictReader((tmp_path / "kernel_vs_ridge.csv").open())}
    cross = [(a, b) for (_, a, b) in table if a != b]
    assert all(table[("kernel", a, b)] < table[("ridge", a, b)] for a, b in cross)


def test_replay_in_the_window_steps_jumps_and_matches(qtbot, vision4g):
    from app.gui.replay_window import open_replay_window

    path = SESSIONS / "primitive-teacher.jsonl"
    events = read_session(path)
    window, bar = open_replay_window(events, vision4g, path)
    qtbot.addWidget(window)
    window.show()
    bar.jump(len(events) // 2)  # jump to the middle: replayed from the start into the window's state
    assert bar.replayer.state is window.state
    middle = len(window.state.motion.keyframes)
    bar.jump(5)
    assert len(window.state.motion.keyframes) <= middle
    with qtbot.waitSignal(bar.finished, timeout=20000) as finished:
        bar.speed.setValue(20.0)
        bar.jump(len(events) - 3)
        bar.play.setChecked(True)
    assert finished.args == [True]
    assert "matches the recording" in bar.label.text()
    window.editor.history.set_clean()


def test_the_analysis_window_shows_the_plots(qtbot):
    from PySide6.QtCore import Qt

    from app.gui.analysis_window import AnalysisWindow

    dialog = AnalysisWindow(SHORT)
    qtbot.addWidget(dialog)
    with qtbot.waitSignal(dialog.finished_analysis, timeout=120000) as done:
        pass
    assert done.args == [True], dialog.status.text()
    titles = [dialog.tabs.tabText(k) for k in range(dialog.tabs.count())]
    assert "user mds" in titles and "usage all" in titles and titles[-1] == "tables (CSV)" and "report" in titles
    dialog.show_table(dialog.out / "table3_1.csv")  # sortable, numbers as numbers
    dialog.table.sortItems(3, Qt.SortOrder.DescendingOrder)
    column = [dialog.table.item(r, 3).data(Qt.ItemDataRole.DisplayRole) for r in range(dialog.table.rowCount())]
    assert column == sorted(column, reverse=True) and isinstance(column[0], float)


def test_analyze_a_meaning_database(tmp_path, vision4g):
    from interpret.store import Example, MeaningStore

    events = read_session(SESSIONS / "direct-teacher.jsonl")
    result = Replayer(events, vision4g).run()
    with MeaningStore(tmp_path / "meanings.sqlite") as store:
        for example in result.examples:
            store.add_example("ana", Example(example.touch, example.context, example.delta, "vision4g"))
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "main.py", "analyze", str(tmp_path / "meanings.sqlite"), "--out", str(out)],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert (out / "usage_ana.csv").exists() and (out / "rules_ana.csv").exists()
    assert not (out / "teaching_curve_ana.csv").exists()  # a database has no touch history
