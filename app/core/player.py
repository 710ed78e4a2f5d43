"""The playback clock: a state machine told the time (dm_control Runtime style); Qt-free.

A QTimer calls ``tick(now_s)`` with a monotonic clock; the result is the motion time to show.
"""

from __future__ import annotations

from robot.policy import Policy


class Playback:
    """Play, pause and stop a policy; looping and speed come from the policy."""

    def __init__(self) -> None:
        self.playing = False
        self._origin_wall_s = 0.0
        self._origin_motion_s = 0.0

    def play(self, now_s: float, from_motion_s: float) -> None:
        self.playing = True
        self._origin_wall_s = now_s
        self._origin_motion_s = from_motion_s

    def pause(self) -> None:
        self.playing = False

    def tick(self, now_s: float, policy: Policy) -> float:
        """Motion time at ``now_s``; a non-looping policy stops at its end."""
        elapsed = (now_s - self._origin_wall_s) * policy.speed
        t = self._origin_motion_s + elapsed
        duration = policy.duration_s
        if policy.loop and duration > 0:
            return t % duration
        if t >= duration:
            self.playing = False
            return duration
        return t
