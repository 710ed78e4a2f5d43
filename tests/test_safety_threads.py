"""The emergency stop from another thread (the server's loop, the watchdog) while the editor's
thread commands: it is a latch, it never waits for a collision sweep, and a move being checked
when it comes never reaches the robot after it.  Events order the threads; nothing is timed."""

import threading

import numpy as np
import pytest

from robot.backend import ModelOnlyBackend
from robot.collision import Sweep
from robot.safety import SafetyLayer

WAIT_S = 10.0  # a bound on every wait, so a broken lock fails the test instead of hanging it


class Told(ModelOnlyBackend):
    """The model-only robot, noting every command and power mask it is told, in order."""

    def __init__(self, robot):
        super().__init__(robot)
        self.told: list[tuple[str, np.ndarray, float]] = []

    def command(self, posture, duration_s):
        self.told.append(("command", np.asarray(posture, float).copy(), float(duration_s)))
        super().command(posture, duration_s)

    def set_power(self, mask):
        self.told.append(("power", np.asarray(mask, bool).copy(), 0.0))
        super().set_power(mask)


class HeldSweep:
    """A collision sweep that finds no contact, held until ``release`` is set (``entered`` says
    a command is inside it)."""

    def __init__(self):
        self.entered = threading.Event()
        self.release = threading.Event()
        self.hold = True

    def sweep(self, current, target):
        if self.hold:
            self.entered.set()
            assert self.release.wait(WAIT_S), "the sweep was never released"
        return Sweep(np.asarray(target, float), True, frozenset(), 1)


def layer_of(robot, mode="hold"):
    backend = Told(robot)
    sweep = HeldSweep()
    layer = SafetyLayer(backend, robot, soft_start_s=0.0, stop_mode=mode, self_collision=sweep)
    layer.connect()
    return layer, backend, sweep


def far_from(robot) -> np.ndarray:
    far = robot.default_posture.copy()
    far[robot.joint_index["neck"]] = 0.6
    return far


def in_thread(function, *args):
    """Run ``function(*args)`` on a thread; returns (thread, list that gets its result)."""
    result = []
    thread = threading.Thread(target=lambda: result.append(function(*args)), daemon=True)
    thread.start()
    return thread, result


def sent_targets(backend) -> list[np.ndarray]:
    return [posture for kind, posture, _ in backend.told if kind == "command"]


@pytest.mark.parametrize("mode", ["hold", "limp"])
def test_a_move_being_swept_when_the_stop_comes_never_reaches_the_robot(vision4g, mode):
    layer, backend, sweep = layer_of(vision4g, mode)
    far = far_from(vision4g)
    mover, sent = in_thread(layer.command, far, 0.5)
    assert sweep.entered.wait(WAIT_S)
    stopper, _ = in_thread(layer.emergency_stop, "from the server")
    stopper.join(WAIT_S)
    assert not stopper.is_alive() and not sweep.release.is_set()  # the stop did not wait for the sweep
    told_at_stop = list(backend.told)
    sweep.release.set()
    mover.join(WAIT_S)
    assert not mover.is_alive() and sent == [False]
    assert backend.told == told_at_stop  # nothing after the stop
    assert not any(np.allclose(target, far) for target in sent_targets(backend))
    if mode == "limp":
        assert backend.told[-1][0] == "power" and not backend.told[-1][1].any()
    else:
        assert backend.told[-1][0] == "command" and backend.told[-1][2] == 0.0


def test_a_move_swept_before_a_stop_and_a_resume_is_not_sent_after_them(vision4g):
    layer, backend, sweep = layer_of(vision4g)
    far = far_from(vision4g)
    mover, sent = in_thread(layer.command, far, 0.5)
    assert sweep.entered.wait(WAIT_S)
    layer.emergency_stop()
    layer.resume()  # the user resumed while the old move was still being checked
    told_at_resume = len(backend.told)
    sweep.release.set()
    mover.join(WAIT_S)
    assert sent == [False] and len(backend.told) == told_at_resume
    assert layer.command(far, 0.5) is True  # a move asked after the resume goes
    assert np.allclose(sent_targets(backend)[-1], far)


def test_a_move_being_handed_to_the_robot_goes_before_the_stop_s_hold(vision4g):
    layer, backend, sweep = layer_of(vision4g)
    sweep.hold = False
    far = far_from(vision4g)
    handing, go_on = threading.Event(), threading.Event()
    command = backend.command

    def slow_hand_over(posture, duration_s):  # the instant between the check and the send
        if np.allclose(posture, far):
            handing.set()
            assert go_on.wait(WAIT_S)
        command(posture, duration_s)
    backend.command = slow_hand_over
    mover, sent = in_thread(layer.command, far, 0.5)
    assert handing.wait(WAIT_S)
    stopper, _ = in_thread(layer.emergency_stop, "from the server")
    stopper.join(0.2)  # time for a stop that would not wait for the send in progress to overtake it
    go_on.set()
    stopper.join(WAIT_S)
    mover.join(WAIT_S)
    assert sent == [True]
    targets = sent_targets(backend)
    assert np.allclose(targets[-2], far) and backend.told[-1][2] == 0.0  # the move, then the stop's hold
    assert backend.latest_state().posture == pytest.approx(backend.latest_state().target)
    assert not np.allclose(backend.latest_state().target, far)


def test_no_move_reaches_the_robot_after_a_stop_from_another_thread(vision4g):
    """The editor's thread commands without pause; the stop comes from another thread at some
    point; whatever the interleaving, the backend is told nothing after the stop returned."""
    layer, backend, sweep = layer_of(vision4g)
    sweep.hold = False
    far, near = far_from(vision4g), vision4g.default_posture.copy()
    acknowledged = []
    started = threading.Event()

    def editor_thread():
        for k in range(400):
            if k == 20:
                started.set()
            layer.command(far if k % 2 else near, 0.02)
    mover = threading.Thread(target=editor_thread, daemon=True)
    mover.start()
    assert started.wait(WAIT_S)
    layer.emergency_stop("from the server")
    acknowledged.append(len(backend.told))
    mover.join(WAIT_S)
    assert not mover.is_alive()
    assert backend.told[acknowledged[0] - 1][2] == 0.0  # the stop's hold is the last thing told
    assert len(backend.told) == acknowledged[0]


def test_after_a_stop_torque_goes_off_but_not_on_until_resume(vision4g):
    layer, backend, _ = layer_of(vision4g, "limp")
    layer.emergency_stop()
    assert not backend.latest_state().powered.any()
    assert layer.set_power(np.ones(vision4g.n_joints, dtype=bool)) is False
    assert not backend.latest_state().powered.any()
    layer.resume()
    assert layer.set_power(np.ones(vision4g.n_joints, dtype=bool)) is True
    assert backend.latest_state().powered.all()
    layer.emergency_stop()
    mask = np.ones(vision4g.n_joints, dtype=bool)
    mask[0] = False
    assert layer.set_power(mask) is False  # all went off with the stop: none may come on
    assert not backend.latest_state().powered.any()


def test_the_watchdog_from_another_thread_drops_a_move_being_swept(vision4g):
    clock = [0.0]
    backend = Told(vision4g)
    backend.clock = lambda: 5.0  # its clock stands: it stopped answering
    sweep = HeldSweep()
    layer = SafetyLayer(backend, vision4g, soft_start_s=0.0, watchdog_s=1.0, clock=lambda: clock[0],
                        self_collision=sweep)
    layer.connect()
    assert layer.check()
    far = far_from(vision4g)
    mover, sent = in_thread(layer.command, far, 0.5)
    assert sweep.entered.wait(WAIT_S)
    clock[0] = 2.0
    watchdog, answered = in_thread(layer.check)
    watchdog.join(WAIT_S)
    assert not watchdog.is_alive() and answered == [False] and "stopped answering" in layer.stop_reason
    sweep.release.set()
    mover.join(WAIT_S)
    assert sent == [False] and not any(np.allclose(t, far) for t in sent_targets(backend))
