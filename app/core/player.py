"""The playback clock: a state machine told the time (dm_control Runtime style); Qt-free.

A QTimer calls ``tick(now_s)`` with a monotonic clock; the result is the motion time to show.
The time may come from another clock than the wall's: on a simulated robot the motion follows
simulated time (``RobotSession.motion_clock``), so physics that runs behind real time slows the
motion down with it instead of leaving it behind.  When the clock changes (a simulation connected
or gone while playing) or goes back (the simulation was reset), the motion goes on from where it
was, told by the new clock.
"""

from __future__ import annotations

from robot.policy import Policy

WALL = "wall"


class Playback:
    """Play, pause and stop a policy; looping and speed come from the policy."""

    def __init__(self) -> None:
        self.playing = False
        self.clock = WALL  # which clock the times come from
        self._origin_clock_s = 0.0
        self._origin_motion_s = 0.0
        self._last_clock_s = 0.0
        self._last_motion_s = 0.0

    def play(self, now_s: float, from_motion_s: float, clock: str = WALL) -> None:
        self.playing = True
        self._anchor(now_s, from_motion_s, clock)

    def _anchor(self, now_s: float, motion_s: float, clock: str) -> None:
        self.clock = clock
        self._origin_clock_s = self._last_clock_s = now_s
        self._origin_motion_s = self._last_motion_s = motion_s

    def pause(self) -> None:
        self.playing = False

    def tick(self, now_s: float, policy: Policy, clock: str = WALL) -> float:
        """Motion time at ``now_s`` of ``clock``; a non-looping policy stops at its end."""
        if clock != self.clock or now_s < self._last_clock_s:
            self._anchor(now_s, self._last_motion_s, clock)
        self._last_clock_s = now_s
        elapsed = (now_s - self._origin_clock_s) * policy.speed
        t = self._origin_motion_s + elapsed
        duration = policy.duration_s
        if policy.loop and duration > 0:
            t %= duration
        elif t >= duration:
            self.playing = False
            t = duration
        self._last_motion_s = t
        return t
