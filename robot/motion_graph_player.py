"""The graph player: Algorithm 1 of thesis 6.1.3, a ``ReactivePolicy`` that replays a motion graph
from what the robot senses.  Qt-free; the same player drives the simulation
(``sim.run.run_policy``) and a connected robot (``app.core.robust_playback``).

At each tick the sensed state ``[joint angles, touch, time]`` is compared with the node centres
(infinity norm, normalised units).  The virtual time t* is the time of the node aimed at, set when
a command is issued whether the robot gets there or not.  The time component of the sensed state
moves from its value at the issue to t* over the command, and then runs on with the clock (modulo
the period), so that a robot held up on a node leaves it in time and aims further on.  (Read
literally, the state's time would jump to t* at once, and the robot would seem to have left the
node it is still on before it could move.)

- within ``delta`` of its nearest node c: take c's heaviest edge c -> b, the targets move
  linearly from c's angles to b's over the mode of that edge's time histogram, and t* = b's time;
  (with ``targets="commands"``, the default when the graph has them, a node's angles here are the
  servo targets of the motion at its centre's time, without the noise of the runs: our simulated
  servos, like real ones, sag under load, so commanding the sensed angles plays a weaker motion than the one that
  made the graph; ``targets="angles"`` is the thesis's literal choice);
- else (an unknown state): aim at the nearest node d later than now (or much earlier: more than
  Theta = 90 % of the period, a restart of the cycle); the targets move linearly from the sensed
  angles to d's over T_C = 50 ms, and t* = d's time.

As when the graph is built, the robot is on a node while within ``delta`` of it: the command
from a node goes on (and then holds its end posture) while the robot stays on that node, and the
next one is chosen as soon as it leaves it, for the known node it reached (the head, or another
one: a shortcut, 6.1.4.1) or toward an unknown state's aim.  A command toward an unknown state's
aim runs to its end unless the robot reaches a known node first.  With
noise (6.1.4.3) each command's end posture gets Gaussian noise of standard deviation eta(v).
"""

from __future__ import annotations

import copy

import numpy as np

from robot.motion_graph import MotionGraph
from robot.motion_graph_noise import SpeedMeter, SpeedNoise

UNKNOWN_TRANSITION_S = 0.05  # T_C
RESTART_FRACTION = 0.9  # Theta, of the period


class GraphPlayer:
    """Plays ``graph`` (a ``ReactivePolicy``).  ``noise``: the eta(v) of 6.1.4.3 (None: none),
    drawn from ``seed``.  ``status()`` says what it is doing (for the status bar)."""

    def __init__(self, graph: MotionGraph, noise: SpeedNoise | None = None, seed: int = 0,
                 transition_s: float = UNKNOWN_TRANSITION_S, restart_fraction: float = RESTART_FRACTION,
                 targets: str = "commands"):
        if graph.n_nodes == 0:
            raise ValueError("GraphPlayer: the motion graph has no nodes")
        self.graph = graph
        self.joint_names = list(graph.joint_names)
        self.start = graph.start
        self.noise = noise
        self.seed = seed
        self.transition_s = transition_s
        self.restart_s = restart_fraction * graph.period_s
        self._nodes = graph.normalised_nodes()
        self._scale = graph.scale()
        self._heads, self._durations = graph.best_edges()
        if targets not in ("commands", "angles"):
            raise ValueError(f"targets: expected 'commands' or 'angles', found {targets!r}")
        self.targets = "commands" if targets == "commands" and graph.commands is not None else "angles"
        self._goals = graph.commands if self.targets == "commands" else graph.angles
        self._meter = SpeedMeter()
        self.reset()

    @property
    def start_posture(self) -> np.ndarray:
        return self._goals[0].copy()

    @property
    def duration_s(self) -> float:
        return self.graph.period_s

    def with_noise(self, seed: int) -> GraphPlayer:
        """This player with the noise of 6.1.4.3 drawn from ``seed`` (for ``sim.rollouts``)."""
        noisy = copy.copy(self)
        noisy.noise, noisy.seed = self.noise or SpeedNoise(), seed
        noisy._meter = SpeedMeter()
        noisy.reset()
        return noisy

    def reset(self) -> None:
        self.virtual_time_s = 0.0  # t*: the time of the node last aimed at
        self.clock_s = 0.0  # the time component of the sensed state
        self._clock_from = 0.0
        self._sent: np.ndarray | None = None
        self._rng = np.random.default_rng(self.seed)
        self._meter.reset()
        self._command: tuple[float, np.ndarray, np.ndarray, float] | None = None  # (start, from, to, duration)
        self._tail: int | None = None  # the known node the command left (None: toward an unknown state's aim)
        self.aim: int | None = None  # the node the command goes to
        self.known = False  # whether the last sensed state was in a known node
        self.commands = 0
        self.unknown_commands = 0

    def act(self, t_s: float, state) -> np.ndarray:
        self._meter.add(t_s, state.com)
        self.clock_s = self._clock(t_s)
        sensed = np.concatenate((np.asarray(state.posture, float), np.asarray(state.touch, float),
                                 [self.clock_s])) / self._scale
        delta = self.graph.delta
        if self._tail is not None and np.max(np.abs(self._nodes[self._tail] - sensed)) <= delta:
            self.known = True  # still on the node the command left: the command goes on (or holds its end)
        else:
            distances = np.max(np.abs(self._nodes - sensed), axis=1)
            nearest = int(np.argmin(distances))
            self.known = bool(distances[nearest] <= delta)
            if self.known or self._command is None or t_s >= self._command[0] + self._command[3] - 1e-9:
                self._decide(t_s, state, distances, nearest)
        start, origin, target, duration = self._command
        s = min(1.0, max(0.0, (t_s - start) / duration)) if duration > 0 else 1.0
        self._sent = origin + s * (target - origin)
        return self._sent

    def _clock(self, t_s: float) -> float:
        """The time component of the sensed state at ``t_s``: from its value when the command was
        issued to t* over the command (forward, modulo the period), then on with the clock."""
        if self._command is None:
            return 0.0
        start, _, _, duration = self._command
        period = self.graph.period_s
        if duration > 0 and t_s < start + duration:
            span = (self.virtual_time_s - self._clock_from) % period
            return (self._clock_from + span * (t_s - start) / duration) % period
        return (self.virtual_time_s + t_s - start - duration) % period

    def _decide(self, t_s: float, state, distances: np.ndarray, nearest: int) -> None:
        head = int(self._heads[nearest]) if self.known else -1
        if head >= 0:  # a known state: its heaviest edge
            origin, duration, self._tail = self._goals[nearest], float(self._durations[nearest]), nearest
        else:  # an unknown state (or a node no run left): toward the nearest node later in time
            times, now = self.graph.times_s, self.clock_s
            later = (times > now + 1e-9) | (times - now < -self.restart_s)
            candidates = np.where(later, distances, np.inf)
            head = int(np.argmin(candidates)) if np.isfinite(candidates).any() else nearest
            # from the current angles (the thesis), or from the targets last sent when the graph
            # holds the servo targets (the sensed angles sag under load: starting there would jerk)
            origin = np.asarray(state.posture, float) if self._sent is None or self.targets == "angles" else self._sent
            duration, self._tail = self.transition_s, None
            self.unknown_commands += 1
        target = self._goals[head]
        if self.noise is not None:
            target = target + self._rng.standard_normal(len(target)) * self.noise.std_rad(self._meter.speed_m_s())
        self._command = (t_s, origin.copy(), target, duration)
        self.aim = head
        self._clock_from = self.clock_s
        self.virtual_time_s = float(self.graph.times_s[head])
        self.commands += 1

    def status(self) -> str:
        where = f"node {self._tail}" if self._tail is not None else "an unknown state"
        return (f"graph player: from {where} toward node {self.aim}, t* {self.virtual_time_s:.2f} s "
                f"({self.graph.n_nodes} nodes)")
