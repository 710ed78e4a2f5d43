"""The robot session's watchdog watches every motion the robot executes, whatever started it: a
play, the soft start after connecting, following an edit, a resume's soft move, a reacting
player.  A robot that stops answering meanwhile is stopped and the stop is told.  The session
and the safety layer are told the time by a fake clock; the robot's own clock stands still."""

from dataclasses import replace

import numpy as np
import pytest

from app.core.robot_session import RobotSession
from app.core.state import EditorState
from robot.backend import ModelOnlyBackend, RobotState

TICK_S = 0.05


class Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


class Freezable(ModelOnlyBackend):
    """The model-only robot on its own clock, which ``freeze`` stops (a robot that stopped
    answering: its last state stays as it was)."""

    def __init__(self, robot, clock):
        self.frozen_at: float | None = None
        super().__init__(robot, lambda: clock() if self.frozen_at is None else self.frozen_at)
        self.outer = clock

    def freeze(self) -> None:
        self.frozen_at = self.outer()


def session_of(robot):
    clock = Clock()
    session = RobotSession(EditorState(robot), clock=clock)
    stops: list[str] = []
    session.stopped.connect(stops.append)
    backend = Freezable(robot, clock)
    return session, backend, clock, stops


def tick_for(session, clock, seconds: float) -> None:
    for _ in range(round(seconds / TICK_S)):
        clock.now += TICK_S
        session.tick(clock.now)


def settle(session, clock) -> None:
    """Past the soft start: the robot is where it was told."""
    tick_for(session, clock, session.safety.soft_start_s + 1.0)
    assert not session.safety.moving() and not session.safety.stopped


def moved(robot, joint="neck", angle=0.5) -> np.ndarray:
    posture = robot.default_posture.copy()
    posture[robot.joint_index[joint]] = angle
    return posture


def test_the_soft_start_after_connecting_is_watched(vision4g):
    session, backend, clock, stops = session_of(vision4g)
    session.state.set_posture_at_cursor(moved(vision4g))
    backend.freeze()  # it answered once, then never again
    session.connect_backend(backend)  # the soft start to the posture on show (2 s)
    assert session.safety.moving()
    tick_for(session, clock, 1.5)
    assert session.safety.stopped and "stopped answering" in session.safety.stop_reason
    assert stops == [session.safety.stop_reason]


def test_following_an_edit_is_watched(vision4g):
    session, backend, clock, stops = session_of(vision4g)
    session.connect_backend(backend)
    settle(session, clock)
    backend.freeze()
    session.state.set_posture_at_cursor(moved(vision4g))  # the robot follows the edit (0.3 s, or slower)
    assert session.safety.last_command is not None and session.safety.moving()
    tick_for(session, clock, 1.5)  # longer than the move: it never got there
    assert session.safety.stopped and len(stops) == 1 and "stopped answering" in stops[0]


def test_the_soft_move_after_a_resume_is_watched(vision4g):
    session, backend, clock, stops = session_of(vision4g)
    session.connect_backend(backend)
    settle(session, clock)
    session.emergency_stop("a test")
    session.state.set_posture_at_cursor(moved(vision4g))  # refused: stopped
    backend.freeze()
    session.resume()  # softly to the posture on show
    tick_for(session, clock, 1.5)
    assert session.safety.stopped and stops[-1].startswith(backend.name) and len(stops) == 2


def test_a_reacting_player_ticked_by_the_session_is_watched(vision4g):
    class Still:
        joint_names = vision4g.joint_names
        start_posture = vision4g.default_posture

        def reset(self):
            pass

        def act(self, t_s, state: RobotState):
            return vision4g.default_posture

    session, backend, clock, stops = session_of(vision4g)
    session.connect_backend(backend)
    settle(session, clock)
    session.play_reactive(Still())
    backend.freeze()
    tick_for(session, clock, 1.5)
    assert session.safety.stopped and session.reactive is None and len(stops) == 1


def test_a_robot_at_rest_is_not_stopped_for_a_quiet_clock_and_moves_after(vision4g):
    """Time at rest is not watched: a robot whose clock stood still while nothing moved is not
    stopped, and its next move starts the watch afresh."""
    session, backend, clock, stops = session_of(vision4g)
    session.connect_backend(backend)
    settle(session, clock)
    backend.freeze()
    tick_for(session, clock, 3.0)
    assert not session.safety.stopped and stops == []
    backend.frozen_at = None  # it answers again
    session.state.set_posture_at_cursor(moved(vision4g))
    tick_for(session, clock, 2.0)
    target, _ = session.safety.last_command  # (stopped short of a self-collision, if any)
    assert not session.safety.stopped and not np.allclose(target, vision4g.default_posture)
    assert backend.latest_state().posture == pytest.approx(target)


class StaleTime(ModelOnlyBackend):
    """The model-only robot whose reported time ``stale`` stops while its posture goes on (each
    short move is reached: only the clock says it stopped answering)."""

    stale: float | None = None

    def latest_state(self):
        state = super().latest_state()
        return state if self.stale is None else replace(state, time_s=self.stale)


def test_a_stream_of_short_moves_from_elsewhere_is_watched_between_the_session_s_ticks(vision4g):
    """A server's play sends 20 ms moves through the safety layer; the session's ticks in between
    (it plays nothing itself) do not reset the watch for the server's watchdog."""
    clock = Clock()
    session = RobotSession(EditorState(vision4g), clock=clock)
    backend = StaleTime(vision4g, clock)
    session.connect_backend(backend)
    settle(session, clock)
    backend.stale = backend.latest_state().time_s
    for k in range(60):  # 1.5 s of moves 25 ms apart, the session ticking between them
        session.safety.command(moved(vision4g, angle=0.2 if k % 2 else 0.1), 0.02)
        clock.now += 0.025
        session.tick(clock.now)
        session.safety.check()  # the server's own watchdog, watching its play
    assert session.safety.stopped and "stopped answering" in session.safety.stop_reason


class TickRounding(Freezable):
    """A bus servo robot: the setpoint it reports is the goal rounded to a whole tick (4096 a turn)."""

    def latest_state(self):
        state = super().latest_state()
        step = 2 * np.pi / 4096
        return replace(state, target=np.round(state.target / step) * step + step / 2.01)


def test_a_servo_robot_whose_setpoint_is_rounded_to_a_tick_is_at_rest_once_there(vision4g):
    """A setpoint up to half a tick from what was sent has arrived: the watchdog does not go on
    watching (and stopping) a robot at rest."""
    session, _, clock, stops = session_of(vision4g)
    backend = TickRounding(vision4g, clock)
    session.connect_backend(backend)
    settle(session, clock)
    backend.freeze()
    tick_for(session, clock, 3.0)
    assert not session.safety.stopped and stops == []
