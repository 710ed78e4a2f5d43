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

``algorithm="thesis"`` plays Algorithm 1 as written instead, for the thesis's experiments: the
nearest node c is found every tick with the time component of the sensed state equal to t*
(which jumps to the target node's time when a command is issued); within ``delta`` of c, its
heaviest outgoing edge whichever way it goes, from c's sensed angles to the head's; else toward
the nearest node d later than t* (or earlier by more than Theta), from the sensed angles to d's
over T_C.  Each command is executed to its end (the edge's mode, or T_C) before the next
decision; ``every_tick=True`` decides at every tick instead, a decision equal to the one being
executed (the same edge, or the same aim) letting that command go on.  (Deciding every tick
with t* jumping on makes t* race ahead: each new aim is later than the last, so the crawl's
cycle is skipped through in a few ticks.)  No caution, no servo targets: the node's angles are
the targets (``targets`` and ``prefer_forward`` change one thing at a time, to see which matters).

Caution (an extension, on by default when the graph has fall statistics, ``robot.motion_graph``):
where falls begin, the player slows down.  When the robot is near a risky node (a fall followed
more than ``max_risk`` of the building runs' passes) or its torso is inclined as far as where
the building runs fell within a second in more than ``caution_risk`` of their samples, the
player's own time (the command's progress, the state's time, t*) runs at ``slow_tempo`` of the
clock (0: it holds still), until ``caution_s`` after the last such tick; an unknown state's aim
skips risky nodes.  On rough tiles an open-loop walk played at half its tempo fell in 5 of 20
runs where at full tempo it fell in 15, and holding still after the torso tipped came too late
(a fall takes about half a second from there), so the player slows down for long on the first
sign of risk.  (The graph walk on the tiles fell in 11, 9, 1 and 0 of 20 runs at 50, 45, 40 and
35 % tempo: below about 45 % the walk no longer throws itself forward; ``SLOW_TEMPO`` is 40 %.)
"""

from __future__ import annotations

import copy
import math

import numpy as np

from robot.motion_graph import INCLINATION_BIN_RAD, MotionGraph
from robot.motion_graph_noise import SpeedMeter, SpeedNoise

UNKNOWN_TRANSITION_S = 0.05  # T_C
ALGORITHMS = ("improved", "thesis")
RESTART_FRACTION = 0.9  # Theta, of the period
MAX_RISK = 0.5  # a node whose passes fell more often than this is risky
CAUTION_RISK = 0.05  # an inclination whose samples fell (within the horizon) more often than this is risky
SLOW_TEMPO = 0.4
CAUTION_S = 10.0


class GraphPlayer:
    """Plays ``graph`` (a ``ReactivePolicy``).  ``noise``: the eta(v) of 6.1.4.3 (None: none),
    drawn from ``seed``.  ``caution``: slow down where falls begin (module docstring; None: when
    the graph has fall statistics).  ``status()`` says what it is doing (for the status bar)."""

    def __init__(self, graph: MotionGraph, noise: SpeedNoise | None = None, seed: int = 0,
                 transition_s: float = UNKNOWN_TRANSITION_S, restart_fraction: float = RESTART_FRACTION,
                 targets: str | None = None, caution: bool | None = None, max_risk: float = MAX_RISK,
                 caution_risk: float = CAUTION_RISK, slow_tempo: float = SLOW_TEMPO, caution_s: float = CAUTION_S,
                 algorithm: str = "improved", every_tick: bool = False, prefer_forward: bool | None = None):
        if graph.n_nodes == 0:
            raise ValueError("GraphPlayer: the motion graph has no nodes")
        if algorithm not in ALGORITHMS:
            raise ValueError(f"algorithm: expected one of {', '.join(ALGORITHMS)}, found {algorithm!r}")
        self.algorithm, self.every_tick = algorithm, every_tick
        if algorithm == "thesis":
            caution = False
        if targets is None:
            targets = "angles" if algorithm == "thesis" else "commands"
        if prefer_forward is None:
            prefer_forward = algorithm == "improved"
        self.graph = graph
        self.joint_names = list(graph.joint_names)
        self.start = graph.start
        self.noise = noise
        self.seed = seed
        self.transition_s = transition_s
        self.restart_s = restart_fraction * graph.period_s
        self._nodes = graph.normalised_nodes()
        self._scale = graph.scale()
        self._heads, self._durations = graph.best_edges(prefer_forward=prefer_forward)
        if targets not in ("commands", "angles"):
            raise ValueError(f"targets: expected 'commands' or 'angles', found {targets!r}")
        self.targets = "commands" if targets == "commands" and graph.commands is not None else "angles"
        self._goals = graph.commands if self.targets == "commands" else graph.angles
        if caution and not graph.has_fall_statistics:
            raise ValueError("caution: the motion graph has no fall statistics (build it with them)")
        if not 0 <= slow_tempo <= 1:
            raise ValueError(f"slow_tempo: expected a number from 0 to 1, found {slow_tempo!r}")
        self.caution = graph.has_fall_statistics if caution is None else bool(caution)
        self.max_risk, self.caution_risk = max_risk, caution_risk
        self.slow_tempo, self.caution_s = slow_tempo, caution_s
        self._risky = graph.fall_risk() > max_risk
        self._any_risky = bool(self._risky.any())  # else the nearest node need not be found for the caution
        risky_bins = np.flatnonzero(graph.inclination_risk() > caution_risk)  # NaN (too few samples) is not
        self.risky_inclination_rad = float(risky_bins[0] * INCLINATION_BIN_RAD) if len(risky_bins) else math.inf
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
        self._lag_s = 0.0  # how far the player's own time is behind the clock (it slowed or stopped)
        self._careful_until = -math.inf
        self._last_t: float | None = None
        self.cautions = 0  # times the player began to slow down
        self.careful_ticks = 0
        self._decision: tuple | None = None  # algorithm "thesis": the decision being executed

    def act(self, t_s: float, state) -> np.ndarray:
        self._meter.add(t_s, state.com)
        if self.algorithm == "thesis":
            return self._act_as_written(t_s, state)
        tick_s, self._last_t = (0.0 if self._last_t is None else t_s - self._last_t), t_s
        if self.caution and self._careful(t_s, state):
            self._lag_s += tick_s * (1.0 - self.slow_tempo)
            self.careful_ticks += 1
            if self.slow_tempo == 0:
                return self._sent
        t_s -= self._lag_s  # the player's own time: slowed or stopped where falls begin
        self.clock_s = self._clock(t_s)
        sensed = self._sensed(state)
        delta = self.graph.delta
        if self._tail is not None and np.max(np.abs(self._nodes[self._tail] - sensed)) <= delta:
            self.known = True  # still on the node the command left: the command goes on (or holds its end)
        else:
            distances = np.max(np.abs(self._nodes - sensed), axis=1)
            nearest = int(np.argmin(distances))
            self.known = bool(distances[nearest] <= delta)
            if self.known or self._command is None or t_s >= self._command[0] + self._command[3] - 1e-9:
                self._decide(t_s, state, distances, nearest)
        return self._interpolate(t_s)

    def _act_as_written(self, t_s: float, state) -> np.ndarray:
        """Algorithm 1 as the thesis lists it (module docstring), the time of the state being t*."""
        self.clock_s = self.virtual_time_s
        if self._command is not None and not self.every_tick and t_s < self._command[0] + self._command[3] - 1e-9:
            return self._interpolate(t_s)
        distances = np.max(np.abs(self._nodes - self._sensed(state)), axis=1)
        nearest = int(np.argmin(distances))
        self.known = bool(distances[nearest] <= self.graph.delta)
        head = int(self._heads[nearest]) if self.known else -1
        if head >= 0:
            decision = ("edge", nearest, head)
        else:
            times, now = self.graph.times_s, self.virtual_time_s
            later = (times > now + 1e-9) | (times - now < -self.restart_s)
            candidates = np.where(later, distances, np.inf)
            head = int(np.argmin(candidates)) if np.isfinite(candidates).any() else nearest
            decision = ("aim", None, head)
        if decision != self._decision or self._command is None or not self.every_tick:
            self._decision = decision
            if decision[0] == "edge":
                origin, duration, self._tail = self._goals[nearest], float(self._durations[nearest]), nearest
            else:
                origin, duration, self._tail = np.asarray(state.posture, float), self.transition_s, None
                self.unknown_commands += 1
            self._issue(t_s, origin, head, duration)
        return self._interpolate(t_s)

    def _interpolate(self, t_s: float) -> np.ndarray:
        """The targets of the command being executed at ``t_s`` (linear, then its end)."""
        start, origin, target, duration = self._command
        s = min(1.0, max(0.0, (t_s - start) / duration)) if duration > 0 else 1.0
        self._sent = origin + s * (target - origin)
        return self._sent

    def _issue(self, t_s: float, origin: np.ndarray, head: int, duration: float) -> None:
        """Start the command from ``origin`` to node ``head``'s goal over ``duration``; t* is the
        head's time."""
        target = self._goals[head]
        if self.noise is not None:
            target = target + self._rng.standard_normal(len(target)) * self.noise.std_rad(self._meter.speed_m_s())
        self._command = (t_s, np.array(origin, float), target, duration)
        self.aim = head
        self._clock_from = self.clock_s
        self.virtual_time_s = float(self.graph.times_s[head])
        self.commands += 1

    def _sensed(self, state) -> np.ndarray:
        return np.concatenate((np.asarray(state.posture, float), np.asarray(state.touch, float),
                               [self.clock_s])) / self._scale

    def _careful(self, t_s: float, state) -> bool:
        """Whether to go slowly at ``t_s``: near a risky node or at a risky inclination (a robot
        without an IMU reports none: the nodes alone), or within ``caution_s`` after that."""
        if self._sent is None:
            return False
        orientation = getattr(state, "orientation", None)
        inclined = orientation is not None and len(orientation) and orientation[0] >= self.risky_inclination_rad
        if inclined or (self._any_risky
                        and self._risky[int(np.argmin(np.max(np.abs(self._nodes - self._sensed(state)), axis=1)))]):
            if t_s >= self._careful_until:
                self.cautions += 1
            self._careful_until = t_s + self.caution_s
        return t_s < self._careful_until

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
            if self.caution and (later & ~self._risky).any():
                later &= ~self._risky  # toward the nearest safe node
            candidates = np.where(later, distances, np.inf)
            head = int(np.argmin(candidates)) if np.isfinite(candidates).any() else nearest
            # from the current angles (the thesis), or from the targets last sent when the graph
            # holds the servo targets (the sensed angles sag under load: starting there would jerk)
            origin = np.asarray(state.posture, float) if self._sent is None or self.targets == "angles" else self._sent
            duration, self._tail = self.transition_s, None
            self.unknown_commands += 1
        self._issue(t_s, origin, head, duration)

    def status(self) -> str:
        where = f"node {self._tail}" if self._tail is not None else "an unknown state"
        careful = self._last_t is not None and self._last_t < self._careful_until
        slow = f", at {self.slow_tempo:.0%} tempo where falls begin" if careful else ""
        return (f"graph player: from {where} toward node {self.aim}, t* {self.virtual_time_s:.2f} s{slow} "
                f"({self.graph.n_nodes} nodes)")
