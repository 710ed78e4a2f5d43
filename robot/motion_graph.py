"""The motion graph of thesis 6.1: a motion stored as the transitions between the sensory states
its open-loop runs went through.  Qt-free, and built from arrays of sensed states, so the runs of
the simulated robot and the recorded runs of a real one give a graph the same way.

A node is a hypercube (infinity-norm distance <= ``delta``) around a state ``[joint angles, touch
intensities, time in the cycle]``, each component divided by its scale (6.1.2: angles and forces
by 3 standard deviations of their sensor error, time by 50 ms).  An edge A -> B counts how often
a run went from A to B and keeps a histogram of the time spent on A before (in sampling ticks).
Building is the algorithm of 6.1.2, run after run: a state farther than ``delta`` from the current
node moves to the nearest node within ``delta``, or to a new node centred on it.

A graph may also know where falls begin (version 2 of the file): for every node, how many times
the building runs passed through it (``visits``), how many of those passes a fall (torso turned
past 60 degrees) followed within ``fall_horizon_s`` of leaving the node, or met on it or after it
(``falls``); and the same over the torso's inclination (from the vertical, as its IMU estimates
it) in bins of one degree: how many samples of the runs were that inclined (``inclination_visits``) and how many of
those a fall followed within the horizon (``inclination_falls``).  Falls begin on a slope of
that curve: on rough tiles a fall followed 6.4 % of the walk's samples inclined by 6 to 7 degrees
within a second, 0.7 to 2 % of those within 3 degrees of upright.  The player steers clear of
risky nodes and slows down where the inclination is risky (``robot.motion_graph_player``).

Saved as JSON beside its motion (``walk.json`` -> ``walk.graph.json``), written atomically, read
back with a clear ``InputError`` for a damaged or foreign file.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from robot.errors import InputError
from robot.formats.atomic import write_atomic
from robot.formats.regular_files import open_regular

FORMAT = "touchmotion.motion_graph"
VERSION = 2  # 2: optional fall statistics; version 1 files (without them) are read too
READ_VERSIONS = (1, 2)
DELTA = 2.0  # the thesis's node size (normalised units)
# 3 standard deviations of the sensor errors we assume: 2 degrees for a hobby servo's potentiometer
# and dead band, 10 % of full scale for a force-sensing resistor (the simulation's own readings are
# exact).  With delta 2 the crawl's graph from 20 runs has 70 nodes (the thesis's: 66).
ANGLE_SCALE_RAD = 0.1
TOUCH_SCALE = 0.3
TIME_SCALE_S = 0.05  # 50 ms (6.1.2)
FALL_HORIZON_S = 1.0  # a pass is risky when the run fell within this after it (the walk's falls take ~0.5 s)
INCLINATION_BIN_RAD = math.radians(1.0)
INCLINATION_BINS = 90  # 0 to 90 degrees
MAX_COUNT = 2**53  # a count a file may hold (exact as a JSON number, and as an int64)


@dataclass
class Edge:
    """A transition: ``weight`` runs took it; ``dwell_ticks[k]`` of them after k ticks on its tail."""

    weight: int = 0
    dwell_ticks: dict[int, int] = field(default_factory=dict)

    def mode_ticks(self) -> int:
        """The most frequent time on the tail before the transition (the shorter one on a tie)."""
        return min(self.dwell_ticks, key=lambda k: (-self.dwell_ticks[k], k)) if self.dwell_ticks else 1


@dataclass
class MotionGraph:
    """Nodes (their centres: ``angles`` (P, m) rad, ``touch`` (P, n), ``times_s`` (P,)) and edges
    keyed by (tail, head) node index; ``commands`` (P, m) rad, when the runs gave them: the servo
    targets of the motion (without the noise of the runs) at the node's time.

    Parameters
    ----------
    joint_names : joint order of ``angles`` (the robot's)
    period_s : the motion's period (the time in the cycle runs from 0 to it)
    tick_s : the sampling period of the runs (the unit of the dwell histograms)
    delta : node half-size, normalised units
    angle_scale_rad, touch_scale, time_scale_s : the normalisation of each component
    start : how the robot is placed at the start ("standing" or "prone")
    motion_digest : sha256 of the motion it was built from (``motion_digest``), "" if unknown
    runs : how many runs went into it
    fall_horizon_s, visits, falls, inclination_visits, inclination_falls : the fall statistics
        (module docstring; None: the runs gave no inclinations, as in a version-1 file)
    """

    joint_names: list[str]
    n_touch: int
    period_s: float
    tick_s: float
    delta: float = DELTA
    angle_scale_rad: float = ANGLE_SCALE_RAD
    touch_scale: float = TOUCH_SCALE
    time_scale_s: float = TIME_SCALE_S
    start: str = "standing"
    motion_digest: str = ""
    runs: int = 0
    angles: np.ndarray = None
    touch: np.ndarray = None
    times_s: np.ndarray = None
    edges: dict[tuple[int, int], Edge] = field(default_factory=dict)
    commands: np.ndarray | None = None
    fall_horizon_s: float = FALL_HORIZON_S
    visits: np.ndarray | None = None
    falls: np.ndarray | None = None
    inclination_visits: np.ndarray | None = None
    inclination_falls: np.ndarray | None = None

    def __post_init__(self) -> None:
        m, n = len(self.joint_names), self.n_touch
        names = ("visits", "falls", "inclination_visits", "inclination_falls")
        stats = [getattr(self, name) for name in names]
        if any(x is not None for x in stats):
            if any(x is None for x in stats):
                raise ValueError(f"fall_statistics: expected {', '.join(names)} together")
            count = len(self.times_s if self.times_s is not None else [])
            for name, size in zip(names, (count, count, INCLINATION_BINS, INCLINATION_BINS), strict=True):
                value = np.asarray(getattr(self, name), dtype=np.int64).reshape(-1)
                if len(value) != size:
                    raise ValueError(f"fall_statistics.{name}: expected {size} counts, found {len(value)}")
                setattr(self, name, value)
            for visits, falls in ((self.visits, self.falls), (self.inclination_visits, self.inclination_falls)):
                if (falls < 0).any() or (falls > visits).any():
                    raise ValueError("fall_statistics: expected 0 <= falls <= visits")
        if self.commands is not None:
            self.commands = np.asarray(self.commands, float).reshape(-1, m)
            if len(self.commands) != len(self.times_s if self.times_s is not None else []):
                raise ValueError(f"nodes: {len(self.commands)} command rows for {len(self.times_s)} nodes")
        self.angles = np.zeros((0, m)) if self.angles is None else np.asarray(self.angles, float).reshape(-1, m)
        self.touch = np.zeros((0, n)) if self.touch is None else np.asarray(self.touch, float).reshape(-1, n)
        self.times_s = np.zeros(0) if self.times_s is None else np.asarray(self.times_s, float).reshape(-1)
        if not len(self.angles) == len(self.touch) == len(self.times_s):
            raise ValueError(f"nodes: {len(self.angles)} angle rows, {len(self.touch)} touch rows and "
                             f"{len(self.times_s)} times; expected one of each per node")
        for name in ("period_s", "tick_s", "delta", "angle_scale_rad", "touch_scale", "time_scale_s", "fall_horizon_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name}: expected a positive number, found {value!r}")

    @property
    def n_nodes(self) -> int:
        return len(self.times_s)

    @property
    def n_edges(self) -> int:
        return len(self.edges)

    @property
    def has_fall_statistics(self) -> bool:
        return self.visits is not None

    def fall_risk(self) -> np.ndarray:
        """Per node, the fraction of the runs' passes through it that a fall followed within
        ``fall_horizon_s`` of leaving it, or met on it (0 for a node never passed, or without
        statistics)."""
        if self.visits is None:
            return np.zeros(self.n_nodes)
        return self.falls / np.maximum(self.visits, 1)

    def inclination_risk(self, min_samples: int = 50) -> np.ndarray:
        """Per degree of inclination (bin k: k to k + 1 degrees), the fraction of the runs' samples
        that a fall followed within ``fall_horizon_s``; NaN where fewer than ``min_samples``."""
        if self.inclination_visits is None:
            return np.full(INCLINATION_BINS, np.nan)
        visits = self.inclination_visits
        return np.where(visits >= min_samples, self.inclination_falls / np.maximum(visits, 1), np.nan)

    def scale(self) -> np.ndarray:
        """The divisor of each component of a state vector [angles, touch, time]."""
        m, n = len(self.joint_names), self.n_touch
        return np.concatenate((np.full(m, self.angle_scale_rad), np.full(n, self.touch_scale), [self.time_scale_s]))

    def normalised_nodes(self) -> np.ndarray:
        """The node centres (P, m + n + 1) in normalised units."""
        return np.hstack((self.angles, self.touch, self.times_s[:, None])) / self.scale()

    def best_edges(self, prefer_forward: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """The pruned graph (6.1.3): for each node the head of its heaviest outgoing edge forward in
        time (-1: none) and that edge's transition time (s, the mode of its histogram);
        ``prefer_forward=False``: the heaviest outgoing edge whichever way it goes (Algorithm 1 as
        written).

        Forward: the head is less than half a period later in the cycle (modulo the period, so
        the end of the cycle goes on to its start).  The runs also chatter back and forth across
        the border of two neighbouring nodes (a tick on one, a tick on the other): such an edge
        back can be the heaviest, and replaying it plays the motion backwards (the crawl's graph
        went 2 -> 3 -> 2 -> ... for ever), so a node keeps its heaviest edge back only when it has
        no edge forward."""
        heads = np.full(self.n_nodes, -1)
        keys = np.zeros((self.n_nodes, 2), dtype=int)  # (forward, weight) of the edge kept
        durations = np.zeros(self.n_nodes)
        for (tail, head), edge in sorted(self.edges.items()):
            gap = (self.times_s[head] - self.times_s[tail]) % self.period_s
            key = (int(1e-9 < gap < self.period_s / 2) if prefer_forward else 0, edge.weight)
            if heads[tail] < 0 or key > tuple(keys[tail]):
                heads[tail], keys[tail] = head, key
                durations[tail] = edge.mode_ticks() * self.tick_s
        return heads, durations


class GraphBuilder:
    """Builds a ``MotionGraph`` from runs, one after the other (6.1.2)."""

    def __init__(self, graph: MotionGraph):
        self.graph = graph
        self._scale = graph.scale()
        nodes = graph.normalised_nodes()
        self._count = len(nodes)
        self._nodes = np.zeros((max(64, 2 * self._count), nodes.shape[1]))  # grows by doubling
        self._nodes[:self._count] = nodes
        self._angles, self._touch, self._times = list(graph.angles), list(graph.touch), list(graph.times_s)
        self._commands = None if graph.commands is None else list(graph.commands)
        self._stats = None if graph.visits is None else [
            list(graph.visits), list(graph.falls), graph.inclination_visits.copy(), graph.inclination_falls.copy()]

    def add_run(self, times_s: np.ndarray, postures: np.ndarray, touch: np.ndarray,
                commands: np.ndarray | None = None, inclination_rad: np.ndarray | None = None,
                fall_index: int | None = None) -> None:
        """One run's sensed states, sample by sample: ``times_s`` (T,) time in the cycle,
        ``postures`` (T, m) joint angles (rad), ``touch`` (T, n) touch intensities; ``commands``
        (T, m) the servo targets sent then (every run gives them, or none); ``inclination_rad``
        (T,) the torso's inclination from the vertical and ``fall_index`` the first sample past the
        fall (None: it did not fall), for the fall statistics (every run gives them, or none)."""
        times_s = np.asarray(times_s, float).reshape(-1)
        postures = np.asarray(postures, float).reshape(len(times_s), -1)
        touch = np.asarray(touch, float).reshape(len(times_s), -1)
        if postures.shape[1] != len(self.graph.joint_names) or touch.shape[1] != self.graph.n_touch:
            raise ValueError(f"run: expected {len(self.graph.joint_names)} joint angles and {self.graph.n_touch} "
                             f"touch values per sample, found {postures.shape[1]} and {touch.shape[1]}")
        if not len(times_s):
            return
        if (commands is None) != (self._commands is None):
            raise ValueError("run: expected servo targets with every run or with none")
        commands = None if commands is None else np.asarray(commands, float).reshape(postures.shape)
        if self.graph.runs and (inclination_rad is None) != (self._stats is None):
            raise ValueError("run: expected the inclinations with every run or with none")
        if inclination_rad is not None and self._stats is None:
            self._stats = [[0] * self._count, [0] * self._count, np.zeros(INCLINATION_BINS, np.int64),
                           np.zeros(INCLINATION_BINS, np.int64)]
        states = np.hstack((postures, touch, times_s[:, None])) / self._scale
        delta = self.graph.delta
        sample = 0, states, postures, touch, times_s, commands
        current = self._node_for(*sample)
        passes = [(current, 0)]  # (node, its first sample) of each pass
        dwell = 0
        for k in range(1, len(states)):
            dwell += 1
            if np.max(np.abs(self._nodes[current] - states[k])) <= delta:
                continue
            head = self._node_for(k, states, postures, touch, times_s, commands)
            edge = self.graph.edges.setdefault((current, head), Edge())
            edge.weight += 1
            edge.dwell_ticks[dwell] = edge.dwell_ticks.get(dwell, 0) + 1
            current, dwell = head, 0
            passes.append((current, k))
        if inclination_rad is not None:
            self._count_falls(passes, np.asarray(inclination_rad, float).reshape(len(times_s)), fall_index)
        self.graph.runs += 1

    def _count_falls(self, passes: list[tuple[int, int]], inclination_rad: np.ndarray, fall_index: int | None) -> None:
        """Add one run to the fall statistics: a pass (a sample) is risky when the fall came within
        the horizon after its last sample (after it), or during it, or before it."""
        visits, falls, inclination_visits, inclination_falls = self._stats
        horizon = round(self.graph.fall_horizon_s / self.graph.tick_s)
        lasts = [first - 1 for _, first in passes[1:]] + [len(inclination_rad) - 1]
        for (node, _), last in zip(passes, lasts, strict=True):
            visits[node] += 1
            if fall_index is not None and fall_index - last <= horizon:
                falls[node] += 1
        bins = np.clip((inclination_rad / INCLINATION_BIN_RAD).astype(int), 0, INCLINATION_BINS - 1)
        np.add.at(inclination_visits, bins, 1)
        if fall_index is not None:
            risky = fall_index - np.arange(len(bins)) <= horizon
            np.add.at(inclination_falls, bins[risky], 1)

    def _node_for(self, k: int, states, postures, touch, times_s, commands) -> int:
        """The nearest node within ``delta`` of sample ``k``, or a new node centred on it."""
        state = states[k]
        if self._count:
            distances = np.max(np.abs(self._nodes[:self._count] - state), axis=1)
            nearest = int(np.argmin(distances))
            if distances[nearest] <= self.graph.delta:
                return nearest
        if self._count == len(self._nodes):
            self._nodes = np.vstack((self._nodes, np.zeros_like(self._nodes)))
        self._nodes[self._count] = state
        self._count += 1
        self._angles.append(postures[k])
        self._touch.append(touch[k])
        self._times.append(float(times_s[k]))
        if commands is not None:
            self._commands.append(commands[k])
        if self._stats is not None:
            self._stats[0].append(0)
            self._stats[1].append(0)
        return self._count - 1

    def finish(self) -> MotionGraph:
        g = self.graph
        g.angles = np.asarray(self._angles, float).reshape(-1, len(g.joint_names))
        g.touch = np.asarray(self._touch, float).reshape(-1, g.n_touch)
        g.times_s = np.asarray(self._times, float)
        if self._commands is not None:
            g.commands = np.asarray(self._commands, float).reshape(-1, len(g.joint_names))
        if self._stats is not None:
            g.visits, g.falls = np.asarray(self._stats[0], np.int64), np.asarray(self._stats[1], np.int64)
            g.inclination_visits, g.inclination_falls = self._stats[2].copy(), self._stats[3].copy()
        return g


def build_graph(runs: Sequence[tuple], joint_names: list[str], n_touch: int,
                period_s: float, tick_s: float, **options) -> MotionGraph:
    """The motion graph of ``runs``, each (times in the cycle (T,), joint angles (T, m), touch
    (T, n)[, servo targets (T, m)[, inclinations (T,), fall index]]) (``GraphBuilder.add_run``);
    ``options`` are the other ``MotionGraph`` fields (delta, scales, start, ...)."""
    runs = list(runs)
    with_commands = bool(runs) and len(runs[0]) > 3
    builder = GraphBuilder(MotionGraph(list(joint_names), n_touch, period_s, tick_s, **options,
                                       commands=np.zeros((0, len(joint_names))) if with_commands else None))
    for run in runs:
        builder.add_run(*run)
    return builder.finish()


# -- files -----------------------------------------------------------------------------------------

def graph_path(motion_path: str | Path) -> Path:
    """Where the graph of a motion file lives: ``walk.json`` -> ``walk.graph.json``."""
    motion_path = Path(motion_path)
    return motion_path.with_name(motion_path.stem + ".graph.json")


def motion_digest(document: dict) -> str:
    """sha256 of a motion document (``robot.formats.motion_io.motion_document``): tells a graph built from
    another version of the motion."""
    return hashlib.sha256(json.dumps(document, sort_keys=True).encode()).hexdigest()


def graph_document(graph: MotionGraph, digits: int = 5) -> dict:
    def rows(array: np.ndarray) -> list:
        return np.round(array, digits).tolist()

    return {
        "format": FORMAT, "version": VERSION, "joints": list(graph.joint_names), "n_touch": graph.n_touch,
        "period_s": graph.period_s, "tick_s": graph.tick_s, "delta": graph.delta,
        "scales": {"angle_rad": graph.angle_scale_rad, "touch": graph.touch_scale, "time_s": graph.time_scale_s},
        "start": graph.start, "motion_sha256": graph.motion_digest, "runs": graph.runs,
        "nodes": {"angles_rad": rows(graph.angles), "touch": rows(graph.touch), "time_s": rows(graph.times_s),
                  **({} if graph.commands is None else {"commands_rad": rows(graph.commands)})},
        **({} if graph.visits is None else {"fall_statistics": {
            "horizon_s": graph.fall_horizon_s, "visits": graph.visits.tolist(), "falls": graph.falls.tolist(),
            "inclination_bin_deg": 1, "inclination_visits": graph.inclination_visits.tolist(),
            "inclination_falls": graph.inclination_falls.tolist()}}),
        "edges": [{"from": a, "to": b, "weight": e.weight,
                   "dwell_ticks": {str(k): v for k, v in sorted(e.dwell_ticks.items())}}
                  for (a, b), e in sorted(graph.edges.items())],
    }


def save_graph(graph: MotionGraph, path: str | Path) -> None:
    write_atomic(path, json.dumps(graph_document(graph), separators=(",", ":")) + "\n")


def load_graph(path: str | Path, joint_names: list[str] | None = None) -> MotionGraph:
    """Read a graph file; with ``joint_names`` (the robot's) it must be of exactly those joints."""
    path = Path(path)
    try:
        with open_regular(path) as f:
            raw = f.read()
    except FileNotFoundError:
        raise InputError(path, "file", "not found (build the motion graph first)") from None
    except OSError as exc:
        raise InputError(path, "file", f"cannot be read ({exc.strerror or exc})") from None
    try:
        doc = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise InputError(path, f"byte {exc.start}", "expected UTF-8 JSON text") from None
    except json.JSONDecodeError as exc:
        raise InputError(path, f"line {exc.lineno} column {exc.colno}", f"expected JSON ({exc.msg})") from None
    return parse_graph(doc, path, joint_names)


def parse_graph(doc, path: Path, joint_names: list[str] | None = None) -> MotionGraph:
    def get(where: str, kinds, container=None, key=None):
        container = doc if container is None else container
        key = where if key is None else key
        if not isinstance(container, dict) or key not in container:
            raise InputError(path, where, "missing")
        value = container[key]
        if isinstance(value, bool) or not isinstance(value, kinds):
            raise InputError(path, where, f"expected {_kind_names(kinds)}, found {type(value).__name__}")
        return value

    if not isinstance(doc, dict):
        raise InputError(path, "file", f"expected a JSON object, found {type(doc).__name__}")
    if doc.get("format") != FORMAT:
        raise InputError(path, "format", f"expected {FORMAT!r}, found {doc.get('format')!r}")
    version = get("version", int)
    if version not in READ_VERSIONS:
        raise InputError(path, "version", f"expected 1 or {VERSION} (this program's), found {version}")
    joints = get("joints", list)
    if not all(isinstance(j, str) for j in joints):
        raise InputError(path, "joints", "expected a list of joint names")
    if joint_names is not None and list(joint_names) != joints:
        raise InputError(path, "joints", f"expected this robot's {len(joint_names)} joints in its order "
                                         f"({', '.join(joint_names[:3])}, ...), found {', '.join(joints[:3])}, ...")
    n_touch = get("n_touch", int)
    scales = get("scales", dict)
    nodes = get("nodes", dict)
    try:
        angles = _array(path, "nodes.angles_rad", get("nodes.angles_rad", list, nodes, "angles_rad"), len(joints))
        touch = _array(path, "nodes.touch", get("nodes.touch", list, nodes, "touch"), n_touch)
        times = _array(path, "nodes.time_s", get("nodes.time_s", list, nodes, "time_s"), None)
        commands = None if "commands_rad" not in nodes else _array(
            path, "nodes.commands_rad", get("nodes.commands_rad", list, nodes, "commands_rad"), len(joints))
        number = (int, float)
        stats = {}
        if version >= 2 and "fall_statistics" in doc:
            raw = get("fall_statistics", dict)
            stats = {"fall_horizon_s": float(get("fall_statistics.horizon_s", number, raw, "horizon_s"))}
            if get("fall_statistics.inclination_bin_deg", number, raw, "inclination_bin_deg") != 1:
                raise InputError(path, "fall_statistics.inclination_bin_deg", "expected 1 (degree)")
            for name in ("visits", "falls", "inclination_visits", "inclination_falls"):
                where = f"fall_statistics.{name}"
                stats[name] = _array(path, where, get(where, list, raw, name), None)
                if not np.array_equal(stats[name], np.round(stats[name])):
                    raise InputError(path, where, "expected whole numbers")
                if len(stats[name]) and not 0 <= stats[name].min() <= stats[name].max() <= MAX_COUNT:
                    raise InputError(path, where, f"expected counts from 0 to {MAX_COUNT}")
        graph = MotionGraph(joints, n_touch, float(get("period_s", number)), float(get("tick_s", number)),
                            float(get("delta", number)), float(get("scales.angle_rad", number, scales, "angle_rad")),
                            float(get("scales.touch", number, scales, "touch")),
                            float(get("scales.time_s", number, scales, "time_s")),
                            get("start", str), get("motion_sha256", str), get("runs", int), angles, touch, times,
                            commands=commands, **stats)
    except ValueError as exc:
        if isinstance(exc, InputError):
            raise
        where, _, expected = str(exc).partition(": ")
        raise InputError(path, where, expected) from None
    for k, item in enumerate(get("edges", list)):
        where = f"edges[{k}]"
        tail, head = get(f"{where}.from", int, item, "from"), get(f"{where}.to", int, item, "to")
        if not (0 <= tail < graph.n_nodes and 0 <= head < graph.n_nodes) or tail == head:
            raise InputError(path, where, f"expected two different node indices below {graph.n_nodes}, "
                                          f"found {tail} -> {head}")
        if (tail, head) in graph.edges:
            raise InputError(path, where, f"the edge {tail} -> {head} is listed twice")
        weight = get(f"{where}.weight", int, item, "weight")
        dwell = get(f"{where}.dwell_ticks", dict, item, "dwell_ticks")
        try:
            histogram = {int(ticks): count for ticks, count in dwell.items()}
        except ValueError:
            raise InputError(path, f"{where}.dwell_ticks", "expected whole numbers of ticks as keys") from None
        bad_count = any(not isinstance(c, int) or isinstance(c, bool) or c < 1 or t < 1 for t, c in histogram.items())
        if weight < 1 or bad_count:
            raise InputError(path, where, "expected a weight >= 1 and positive tick counts")
        graph.edges[(tail, head)] = Edge(weight, histogram)
    return graph


def _array(path: Path, where: str, rows: list, width: int | None) -> np.ndarray:
    try:
        array = np.array(rows, dtype=float)
    except (TypeError, ValueError):
        raise InputError(path, where, "expected rows of numbers of one length") from None
    expected = (len(rows),) if width is None else (len(rows), width)
    if array.shape != expected and not (len(rows) == 0):
        raise InputError(path, where, f"expected shape {expected}, found {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InputError(path, where, "expected finite numbers")
    return array


def _kind_names(kinds) -> str:
    names = {int: "a whole number", float: "a number", str: "text", list: "a list", dict: "an object"}
    return " or ".join(names.get(k, k.__name__) for k in (kinds if isinstance(kinds, tuple) else (kinds,)))
