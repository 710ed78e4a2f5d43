"""Motion files crossing from the server's child process (app/server/files.py) arrive as motions
whose arrays own their data: no memoryview and buffer per array for the garbage collector to
walk, which on a big motion held the interpreter lock (and the watchdog) for tens of ms."""

from __future__ import annotations

import numpy as np

from app.server.files import CHUNK, MotionFiles, pack, unpack
from robot.formats.motion_io import save_motion
from robot.model import load_robot
from robot.motion import Keyframe, KeyframeMotion

KEYFRAMES = 3 * CHUNK + 5  # several chunks and a short last one


def _motion(robot) -> KeyframeMotion:
    rng = np.random.default_rng(0)
    keyframes = [Keyframe(0.01 * (k + 1), rng.uniform(-0.1, 0.1, robot.n_joints)) for k in range(KEYFRAMES)]
    return KeyframeMotion(list(robot.joint_names), keyframes, robot=robot.name)


def test_a_motion_unpacked_has_arrays_owning_their_data_and_the_same_keyframes():
    robot = load_robot("vision4g")
    motion = _motion(robot)
    back = unpack(pack(motion))
    assert len(back.keyframes) == KEYFRAMES
    for sent, got in zip(motion.keyframes, back.keyframes, strict=True):
        assert got.time_s == sent.time_s
        np.testing.assert_array_equal(got.posture, sent.posture)
        np.testing.assert_array_equal(got.mask, sent.mask)
        assert got.posture.base is None and got.mask.base is None  # owned, not a view of the pickle


def test_a_motion_read_in_the_child_has_arrays_owning_their_data(tmp_path):
    robot = load_robot("vision4g")
    path = tmp_path / "big.json"
    save_motion(_motion(robot), path)
    files = MotionFiles()
    try:
        loaded = files.load_now(path, robot)
    finally:
        files.close()
    assert len(loaded.keyframes) == KEYFRAMES
    assert all(k.posture.base is None and k.mask.base is None for k in loaded.keyframes)
