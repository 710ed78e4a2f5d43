"""Motion files: round trips through JSON, Webots and CSV, and the messages for bad files."""

import json
import os

import numpy as np
import pytest

from conftest import MOTIONS
from robot.errors import MotionFileError
from robot.formats.atomic import write_atomic
from robot.formats.motion_io import load_motion, save_motion

SAMPLES = ["stand", "walk", "kick", "squat_and_stand", "crawl"]


@pytest.mark.parametrize("name", SAMPLES)
@pytest.mark.parametrize("suffix", [".json", ".motion", ".csv"])
def test_sample_motions_round_trip(name, suffix, tmp_path, vision4g):
    motion = load_motion(MOTIONS / f"{name}.json", vision4g.joint_names)
    assert motion.keyframes and motion.duration_s > 0
    path = tmp_path / f"copy{suffix}"
    save_motion(motion, path)
    again = load_motion(path, vision4g.joint_names)
    assert len(again.keyframes) == len(motion.keyframes)
    for a, b in zip(motion.keyframes, again.keyframes, strict=True):
        assert a.time_s == pytest.approx(b.time_s, abs=1e-3)
        assert np.array_equal(a.mask, b.mask)
        assert a.posture[a.mask] == pytest.approx(b.posture[b.mask], abs=1e-5)
    if suffix == ".json":
        assert again.equals(motion, atol=1e-6)


def test_json_keeps_loop_speed_masks_and_names(tmp_path, vision4g):
    motion = load_motion(MOTIONS / "walk.json", vision4g.joint_names)
    motion.speed = 0.5
    motion.keyframes[1].mask[0] = False
    path = tmp_path / "w.json"
    save_motion(motion, path)
    doc = json.loads(path.read_text())
    assert doc["version"] == 1 and doc["loop"] is True and doc["unit"] == "rad"
    assert "neck" not in doc["keyframes"][1]["posture"]
    again = load_motion(path, vision4g.joint_names)
    assert again.speed == 0.5 and again.loop and not again.keyframes[1].mask[0]
    assert again.keyframes[0].name == "double support R front"


def test_joint_order_follows_the_robot(tmp_path, vision4g):
    motion = load_motion(MOTIONS / "kick.json")
    doc = json.loads((MOTIONS / "kick.json").read_text())
    doc["joints"] = list(reversed(doc["joints"]))
    path = tmp_path / "reversed.json"
    path.write_text(json.dumps(doc))
    again = load_motion(path, vision4g.joint_names)
    assert again.joint_names == vision4g.joint_names
    assert again.sample(1.0) == pytest.approx(motion.sample(1.0))


def _error(path, text, joint_names=None):
    path.write_text(text)
    with pytest.raises(MotionFileError) as info:
        load_motion(path, joint_names)
    return str(info.value)


def test_truncated_json(tmp_path, vision4g):
    text = (MOTIONS / "kick.json").read_text()
    message = _error(tmp_path / "cut.json", text[: len(text) // 2], vision4g.joint_names)
    assert "cut.json" in message and "line" in message and "truncated" in message


def test_wrong_version(tmp_path):
    doc = json.loads((MOTIONS / "kick.json").read_text())
    doc["version"] = 7
    message = _error(tmp_path / "new.json", json.dumps(doc))
    assert "version 7 is newer" in message


def test_not_our_format(tmp_path):
    assert "format: expected 'touchmotion.keyframes'" in _error(tmp_path / "x.json", '{"hello": 1}')


def test_unknown_and_missing_joints_are_named(tmp_path, vision4g):
    doc = json.loads((MOTIONS / "kick.json").read_text())
    doc["joints"][0] = "tail"
    for key in doc["keyframes"]:
        key["posture"]["tail"] = key["posture"].pop("neck")
    doc["rest_posture"]["tail"] = doc["rest_posture"].pop("neck")
    message = _error(tmp_path / "other.json", json.dumps(doc), vision4g.joint_names)
    assert "unknown to this robot: tail" in message and "missing: neck" in message


def test_nan_angle_names_keyframe_and_joint(tmp_path, vision4g):
    text = (MOTIONS / "kick.json").read_text()
    doc = json.loads(text)
    doc["keyframes"][2]["posture"]["RhipPitch"] = float("nan")
    message = _error(tmp_path / "nan.json", json.dumps(doc), vision4g.joint_names)
    assert "keyframes[2].posture.RhipPitch" in message and "finite" in message


def test_posture_key_not_in_joints(tmp_path):
    doc = json.loads((MOTIONS / "kick.json").read_text())
    doc["keyframes"][0]["posture"]["wing"] = 0.1
    assert "keyframes[0].posture.wing" in _error(tmp_path / "w.json", json.dumps(doc))


def test_not_utf8(tmp_path):
    path = tmp_path / "bin.json"
    path.write_bytes(b'{"a": "\xff\xfe"}')
    with pytest.raises(MotionFileError, match="byte 7"):
        load_motion(path)


def test_missing_file(tmp_path):
    with pytest.raises(MotionFileError, match="not found"):
        load_motion(tmp_path / "nope.json")


def test_webots_bad_time_and_field_count(tmp_path):
    header = "#WEBOTS_MOTION,V1.0,a,b\n"
    assert "mm:ss:mmm" in _error(tmp_path / "t.motion", header + "0.5,Pose1,0,0\n")
    assert "line 2" in _error(tmp_path / "n.motion", header + "00:00:000,Pose1,0\n")
    assert "header" in _error(tmp_path / "h.motion", "time,a\n")
    assert "joint b" in _error(tmp_path / "v.motion", header + "00:00:000,Pose1,0,abc\n")


def test_webots_star_means_not_set(tmp_path):
    path = tmp_path / "m.motion"
    path.write_text("#WEBOTS_MOTION,V1.0,a,b\n00:00:000,P1,0,1\n00:01:000,P2,*,3\n00:02:000,P3,2,5\n")
    motion = load_motion(path)
    assert list(motion.keyframes[1].mask) == [False, True]
    assert motion.sample(1.0)[0] == pytest.approx(1.0)


def test_csv_errors(tmp_path):
    assert "expected 'time_s'" in _error(tmp_path / "a.csv", "t,a_rad\n0,1\n")
    assert "<joint>_rad" in _error(tmp_path / "b.csv", "time_s,a\n0,1\n")
    assert "line 3, joint a" in _error(tmp_path / "c.csv", "time_s,a_rad\n0,1\n1,x\n")
    assert "not after" in _error(tmp_path / "d.csv", "time_s,a_rad\n1,1\n0.5,2\n")
    assert "empty" in _error(tmp_path / "e.csv", "")


def test_csv_reads_degrees(tmp_path):
    path = tmp_path / "deg.csv"
    path.write_text("time_s,a_deg,b_rad\n0,90,1\n1,,2\n")
    motion = load_motion(path)
    assert motion.keyframes[0].posture[0] == pytest.approx(np.pi / 2)
    assert not motion.keyframes[1].mask[0]


def test_atomic_write_keeps_the_old_file_when_the_write_fails(tmp_path, monkeypatch):
    path = tmp_path / "keep.json"
    path.write_text("old")

    def broken_replace(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(OSError):
        write_atomic(path, "new")
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["keep.json"]


def test_a_recording_of_a_looping_motion_shows_the_last_cycle(tmp_path, vision4g):
    from robot.backend import RobotState
    from robot.recording import Recording

    recording = Recording(vision4g.joint_names, period_s=1.0)
    for k in range(35):  # 3.5 cycles at 10 Hz; the base moves 1 cm per sample
        t = k / 10
        posture = vision4g.default_posture.copy()
        base = np.array([0.01 * k, 0, 0.3, 1, 0, 0, 0])
        recording.append(t, RobotState(t, posture, np.ones(22, bool), np.zeros(vision4g.n_sensors), np.zeros(2),
                                       base_qpos=base))
    assert recording.sample(0.2)[1][0] == pytest.approx(0.32)  # phase 0.2 of the 4th cycle (3.2 s)
    assert recording.sample(0.8)[1][0] == pytest.approx(0.28)  # the 4th cycle never reached 0.8
    recording.save(tmp_path / "r.run.json")
    again = Recording.load(tmp_path / "r.run.json", vision4g.joint_names)
    assert again.period_s == 1.0 and len(again) == 35
    assert again.sample(0.2)[1][0] == pytest.approx(0.32)
    (tmp_path / "bad.run.json").write_text('{"format": "touchmotion.recording", "times": [0, 1], "joints": []}')
    with pytest.raises(MotionFileError.__mro__[1], match="postures"):
        Recording.load(tmp_path / "bad.run.json")


def test_saving_keeps_the_file_mode_and_honours_the_umask(tmp_path, vision4g):
    motion = load_motion(MOTIONS / "walk.json", vision4g.joint_names)
    shared = tmp_path / "shared.json"
    shared.write_text("{}")
    shared.chmod(0o664)
    save_motion(motion, shared)
    assert shared.stat().st_mode & 0o777 == 0o664
    old = os.umask(0o027)
    try:
        save_motion(motion, tmp_path / "new.json")
    finally:
        os.umask(old)
    assert (tmp_path / "new.json").stat().st_mode & 0o777 == 0o640


def test_saving_writes_through_a_symlink(tmp_path, vision4g):
    motion = load_motion(MOTIONS / "walk.json", vision4g.joint_names)
    (tmp_path / "real").mkdir()
    target = tmp_path / "real" / "walk.json"
    target.write_text("old")
    link = tmp_path / "walk.json"
    link.symlink_to(target)
    save_motion(motion, link)
    assert link.is_symlink() and load_motion(target, vision4g.joint_names).equals(motion, atol=1e-6)
    assert sorted(p.name for p in (tmp_path / "real").iterdir()) == ["walk.json"]  # no temp file left
    dangling = tmp_path / "later.csv"
    dangling.symlink_to(tmp_path / "real" / "later.csv")
    save_motion(motion, dangling)
    assert dangling.is_symlink() and (tmp_path / "real" / "later.csv").read_text().startswith("time_s,")
