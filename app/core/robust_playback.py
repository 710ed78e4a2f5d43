"""Robust playback in the editor (thesis 6.1): build the motion graph of the open motion and play
it on the connected robot with the graph player.  Qt-free; the window puts ``build`` on a worker
thread and shows its progress.

The graph is built from open-loop runs of the motion's file in the simulation (through
``sim.runner.run_tasks``: on a local process pool, or in this process with ``workers=1``) and
saved beside it (``walk.json`` -> ``walk.graph.json``); playing reopens it from there and
refuses a graph built from another version of the motion.

Events:
    changed(str)   which player runs: the status text ("" when robust playback stopped)
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from app.core.robot_session import RobotSession
from robot.errors import InputError
from robot.events import Event
from robot.formats.motion_io import motion_document
from robot.model import RobotModel
from robot.motion import KeyframeMotion
from robot.motion_graph import MotionGraph, graph_path, load_graph, motion_digest, save_graph
from robot.motion_graph_player import GraphPlayer


class RobustPlayback:
    """Parameters: ``runs`` open-loop runs of ``run_s`` seconds build a graph, on ``workers``
    processes (None: the CPU count)."""

    def __init__(self, session: RobotSession, robot: RobotModel, runs: int = 30, run_s: float = 10.0,
                 workers: int | None = None):
        self.session = session
        self.robot = robot
        self.runs = runs
        self.run_s = run_s
        self.workers = workers
        self.player: GraphPlayer | None = None
        self.changed = Event()

    def follow(self, editor) -> None:
        """Stop when ``editor`` (app.core.editor.Editor) stops or starts playing its keyframes:
        one player drives the robot at a time."""
        editor.stopped.connect(self.stop)
        editor.playing_changed.connect(lambda playing: self.stop() if playing else None)

    @property
    def running(self) -> bool:
        return self.player is not None and self.session.reactive is self.player

    def build(self, motion_path: str | Path, progress: Callable[[int, int], None] | None = None,
              cancelled: Callable[[], bool] | None = None) -> tuple[Path, MotionGraph]:
        """Long work (seconds to minutes): the graph of the motion file, saved beside it.
        ``sim.runner.Cancelled`` when ``cancelled()`` turns true."""
        from sim.motion_graph_runs import build_motion_graph  # MuJoCo and the runner: only when building

        graph = build_motion_graph(self.robot, motion_path, runs=self.runs, duration_s=self.run_s,
                                   workers=self.workers, progress=progress, cancelled=cancelled)
        path = graph_path(motion_path)
        save_graph(graph, path)
        return path, graph

    def graph_for(self, motion_path: Path, motion: KeyframeMotion) -> MotionGraph:
        """The saved graph of ``motion`` (its file ``motion_path``); InputError when there is none,
        it is damaged, or it was built from another version of the motion."""
        path = graph_path(motion_path)
        graph = load_graph(path, self.robot.joint_names)
        if graph.motion_digest and graph.motion_digest != motion_digest(motion_document(motion)):
            raise InputError(path, "motion_sha256", "built from another version of the motion: "
                                                    "build the motion graph again (Robot menu)")
        return graph

    def start(self, motion_path: Path | None, motion: KeyframeMotion) -> str:
        """Play the motion's graph on the connected robot (a simulated one starts again at the
        graph's first posture); returns the status text.  InputError or BackendError (no robot)."""
        if motion_path is None:
            raise InputError(None, "motion", "save the motion and build its motion graph first (Robot menu)")
        graph = self.graph_for(motion_path, motion)
        self.stop()
        state = self.session.state
        if state.show_recording:  # the view shows the robot the player drives, not a recorded run
            state.set_recording(state.recording, show=False)
        player = GraphPlayer(graph)
        if self.session.can("physics"):
            self.session.backend.reset(player.start_posture, graph.start)
        self.session.play_reactive(player)
        self.player = player
        text = self.status()
        self.changed.emit(text)
        return text

    def stop(self) -> None:
        if self.player is None:
            return
        if self.session.reactive is self.player:
            self.session.stop_reactive()
        self.player = None
        self.changed.emit("")

    def status(self) -> str:
        """Which player runs, for the status bar."""
        if not self.running:
            return ""
        graph = self.player.graph
        return (f"Player: robust (motion graph, {graph.n_nodes} nodes, {graph.n_edges} edges) on "
                f"{self.session.name}")
