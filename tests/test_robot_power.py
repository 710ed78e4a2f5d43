"""The torque of each joint as the robot has it: servos that were limp when the editor connected
(DYNAMIXEL servos start with their torque off) are shown limp, said to be limp, and a joint's power
box then switches that joint alone; the torque the user asked for is kept over a stop."""

import numpy as np

from app.core.editor import Editor
from app.core.robot_session import POWER_SETTLE_S
from robot.backend import ModelOnlyBackend


class LimpAtStart(ModelOnlyBackend):
    """A robot whose servos all had their torque off when it was connected."""

    def __init__(self, robot):
        super().__init__(robot)
        self._powered = np.zeros(robot.n_joints, dtype=bool)


def _connected_limp():
    editor = Editor("vision4g")
    messages = []
    editor.robot_session.message.connect(messages.append)
    backend = LimpAtStart(editor.robot)
    editor.robot_session.connect_backend(backend)
    return editor, backend, messages


def test_a_robot_connected_limp_is_said_limp_and_one_power_box_powers_one_joint():
    editor, backend, messages = _connected_limp()
    session = editor.robot_session
    session.tick(0.0)
    session.tick(POWER_SETTLE_S + 0.01)
    assert not session.requested_power.any()  # what the robot has, not what was assumed
    assert any("22 joints have no torque" in m and "limp" in m for m in messages), messages
    neck = editor.robot.joint_index["neck"]
    session.set_joint_power(neck, True)  # the user ticks one box
    powered = backend.latest_state().powered
    assert powered[neck] and powered.sum() == 1  # before: every joint got its torque back
    editor.close()


def test_torque_asked_for_is_not_undone_while_the_robot_applies_it_nor_during_a_stop():
    editor, backend, _ = _connected_limp()
    session = editor.robot_session
    session.set_power(np.ones(editor.robot.n_joints, dtype=bool))
    backend._powered = np.zeros(editor.robot.n_joints, dtype=bool)  # not applied yet on the robot
    session.tick(0.0)
    session.tick(POWER_SETTLE_S / 2)
    assert session.requested_power.all()  # within the settling time: still asked
    session.emergency_stop("test")
    session.tick(5.0)
    session.tick(10.0)
    assert session.requested_power.all()  # a stop keeps what was asked, for the resume
    editor.close()
