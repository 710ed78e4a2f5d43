"""The Policy abstraction (thesis appendix A): a parametrised function time -> joint angles.

Keyframe motions and (later) CPG networks are both policies, so playback, simulation and export
never care which one they hold.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

if TYPE_CHECKING:
    from robot.backend import RobotState


@runtime_checkable
class Policy(Protocol):
    """``sample(t)`` gives the posture (rad, ``joint_names`` order) at motion time ``t`` (s)."""

    joint_names: list[str]
    speed: float

    @property
    def duration_s(self) -> float: ...

    @property
    def loop(self) -> bool: ...

    def sample(self, t: float) -> np.ndarray: ...

    def playback_time(self, elapsed_s: float) -> float:
        """Motion time after ``elapsed_s`` of wall-clock playback (speed and looping applied)."""
        ...


@runtime_checkable
class ReactivePolicy(Protocol):
    """A policy that reacts to what the robot senses (thesis 6.1, 6.2: the motion-graph player,
    chemotaxis): told the time and the sensed state at every control tick, it answers the targets.

    ``start_posture``: the posture (rad, ``joint_names`` order) the run starts from (the simulation
    is reset there and settles before the first tick).  ``reset()`` puts the policy back at its
    beginning (its own clock and random generator too), so two runs from one policy are the same.
    ``act(t_s, state)``: the servo targets (rad, ``joint_names`` order) for the control period
    starting at ``t_s`` (s since the start of playback), from ``state``
    (``robot.backend.RobotState``: the sensed joint angles, touch intensities, orientation, and in
    simulation the centre of mass) observed at the end of the previous period.  The same policy
    drives the simulation (``sim.run.run_policy``) and a connected robot (its backend's readings).
    """

    joint_names: list[str]

    @property
    def start_posture(self) -> np.ndarray: ...

    def reset(self) -> None: ...

    def act(self, t_s: float, state: RobotState) -> np.ndarray: ...


def is_reactive(policy: object) -> bool:
    """True for a ``ReactivePolicy`` (it has ``act`` and ``reset``), False for an open-loop one."""
    return callable(getattr(policy, "act", None)) and callable(getattr(policy, "reset", None))
