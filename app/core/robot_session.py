"""The editor's connection to a robot (simulated or real), always behind the SafetyLayer.  Qt-free:
it is told the time (``tick``) by the editor, like the player.

Each tick reads the backend's latest state (never blocking: backends own their threads) into the
EditorState; while the motion plays, it commands each sampled posture and records what the robot
did (the augmented-reality loop, thesis Fig. 3.7); otherwise the robot follows the edited posture
(scrubbing, edits, slider drags), so the user sees the real consequence of every change.  The
animation that shows a touch's change is drawn, not sent: the robot gets each posture once.

A connection can be opened off the GUI thread (``begin_connect``: the returned ``Connecting`` is
opened on a worker, ``finish_connect`` swaps it in on the GUI thread): the robot connected meanwhile
keeps its safety layer and its watchdog, and stays stoppable; an emergency stop, a disconnect or
another connect meanwhile cancels the connection under way (what it opened is closed, never used).
A robot on the port the new one needs is disconnected first, as two links cannot share a port.

A robot with a skin ("touch" capability, not simulated) is touched for real: its frames are
segmented into touches and handed to ``on_touch`` (for a CPG document, each sensor going down or up
is a press or release of the editor's state, which the CPG's protocol times); in touch-meaning
provision, holding both sides of a limb powers it off so it can be moved by hand, and letting go
powers it on to hold the pose.

Recorded runs are read and written on a worker thread (``files``, polled by the tick), never on
the editor's thread, so the stop and the watchdog never wait for a disk.

Events:
    connection_changed(str)   the backend's name, or "" when disconnected
    run_recorded()            a run of the motion on the robot was recorded (now on show)
    stopped(str)              an emergency stop happened (the reason)
    message(str)
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from contextlib import suppress
from pathlib import Path

import numpy as np

from app.core.backends import BackendSpec, open_backend, parse_backend_spec
from app.core.player import WALL
from app.core.run_files import BackgroundFiles
from app.core.state import EditorState
from robot.backend import BackendError
from robot.collision import SelfCollision
from robot.errors import InputError, UnsafeCommand
from robot.events import Event
from robot.recording import Recording, recording_path
from robot.safety import SafetyLayer
from robot.skin import Calibration, TouchSegmenter, limb_joints, limbs_held
from robot.touch import TouchPattern

FOLLOW_S = 0.3  # how long the robot takes to follow an edit (the safety layer may stretch it)
PLAY_STEP_S = 0.02  # the duration of each command while playing
KEEPS_UP = 0.9  # a simulation at this fraction of real time or more is not said to run behind
POWER_SETTLE_S = 0.5  # torque the robot shows otherwise than asked for this long: the robot's is what holds


SHOWN_CHANGE_RAD = 1e-4  # smaller changes of the measured posture are not worth a redraw
SHOWN_CHANGE_M = 1e-4


def _differs(old, new) -> bool:
    """Whether the robot's new state looks different from the one on show."""
    if old is None:
        return True
    if not np.array_equal(old.powered, new.powered) or not np.array_equal(old.touch > 0, new.touch > 0):
        return True
    if np.max(np.abs(old.posture - new.posture), initial=0.0) > SHOWN_CHANGE_RAD:
        return True
    if np.max(np.abs(old.touch - new.touch), initial=0.0) > 1e-3:
        return True
    if (old.base_qpos is None) != (new.base_qpos is None):
        return True
    return old.base_qpos is not None and np.max(np.abs(old.base_qpos - new.base_qpos)) > SHOWN_CHANGE_M


def file_problem(path: Path, error: Exception) -> str:
    """What a file error says to a user: the file, and why (an OSError's reason without its errno)."""
    return f"{path}: {error.strerror or error}" if isinstance(error, OSError) else str(error)


def _connected(safety: SafetyLayer) -> SafetyLayer:
    """``safety`` connected (its backend's thread started); BackendError naming the backend.  A
    backend that fails half way (a port opened, the handshake refused) is closed again."""
    try:
        safety.connect()
    except (OSError, ValueError, RuntimeError, BackendError) as exc:
        with suppress(OSError, ValueError, RuntimeError, BackendError):
            safety.close()
        if isinstance(exc, BackendError):
            raise
        raise BackendError(f"{safety.backend.name}: cannot connect ({exc})") from None
    return safety


class Connecting:
    """A backend being opened for ``RobotSession.finish_connect`` (made by ``begin_connect``).

    ``open`` may run on any thread: it touches nothing of the session.  ``cancelled`` is set when
    an emergency stop, a disconnect or a later connect came first.
    """

    def __init__(self, spec: BackendSpec, make: Callable[[], SafetyLayer], retired: SafetyLayer | None):
        self.spec = spec
        self.cancelled = threading.Event()
        self._make = make
        self._retired = retired  # the robot on the port this one needs, closed first

    def open(self) -> SafetyLayer | None:
        """The backend made and connected behind its own safety layer; None when cancelled
        (whatever was opened is closed); BackendError when it cannot be opened."""
        if self._retired is not None:
            self._retired.close()
            self._retired = None
        if self.cancelled.is_set():
            return None
        safety = _connected(self._make())
        if self.cancelled.is_set():
            safety.close()
            return None
        return safety


class RobotSession:
    def __init__(self, state: EditorState, collisions: SelfCollision | None = None,
                 in_provision: Callable[[], bool] = lambda: False,
                 on_touch: Callable[[TouchPattern], object] = lambda pattern: None,
                 calibration_path: Path | None = None, clock: Callable[[], float] = time.monotonic):
        self.state = state
        self.clock = clock
        self.collisions = collisions or SelfCollision(state.robot)
        self.in_provision = in_provision
        self.on_touch = on_touch
        self.calibration_path = calibration_path
        self.safety: SafetyLayer | None = None
        self.connecting: Connecting | None = None  # a connection being opened off the GUI thread
        self.playing = False
        self._recording: Recording | None = None
        self._dragging = False
        self._committed: np.ndarray | None = None  # the last posture the editor committed
        self._cycle, self._last_t = 0, 0.0
        self._error_count = 0
        self._told_collision: frozenset[int] = frozenset()  # parts last said to stop the robot short
        self.requested_power = np.ones(state.robot.n_joints, dtype=bool)
        self._power_differs_s: float | None = None  # since when the robot's torque differs from what was asked
        self.moved_by_hand = np.zeros(state.robot.n_joints, dtype=bool)  # powered off since mark_hand_moves
        self.segmenter = TouchSegmenter(state.robot.n_sensors)
        self._skin_pressed = np.zeros(state.robot.n_sensors, dtype=bool)  # a CPG's skin presses under way
        self._limp_limbs: set[str] = set()
        self.reactive = None  # a ReactivePolicy playing on the robot (robust playback), or None
        self._reactive_origin_s = 0.0
        self.connection_changed = Event()
        self.run_recorded = Event()
        self.stopped = Event()
        self.message = Event()
        self.files = BackgroundFiles()  # recorded runs read and written off the editor's thread
        state.posture_committed.connect(self._on_posture_committed)

    @property
    def connected(self) -> bool:
        return self.safety is not None

    @property
    def backend(self):
        return None if self.safety is None else self.safety.backend

    @property
    def name(self) -> str:
        return self.safety.name if self.safety is not None else ""

    def capabilities(self) -> frozenset[str]:
        return frozenset() if self.safety is None else frozenset(self.safety.capabilities)

    def can(self, capability: str) -> bool:
        return capability in self.capabilities()

    def motion_clock(self, wall_s: float) -> tuple[str, float]:
        """(which clock, its time) a motion plays by: the simulated robot's time when one is
        connected (physics that runs behind real time slows the motion with it), else the wall
        clock's ``wall_s``."""
        if self.safety is not None and self.can("physics"):
            return "simulation", float(self.safety.latest_state().time_s)
        return WALL, wall_s

    def physics_lag(self) -> str:
        """How far the simulated robot runs behind real time ("" while it keeps up, is paused or
        is not simulated), for the status bar."""
        backend = self.backend
        timing = getattr(backend, "timing", None) if self.can("physics") else None
        if timing is None or backend.paused or not getattr(backend, "realtime", True):
            return ""
        if timing.real_time_factor >= KEEPS_UP:
            return ""
        return f"physics at {timing.real_time_factor:.2f}× real time ({timing.behind_s:.1f} s behind)"

    # -- connection --------------------------------------------------------------------------

    def connect(self, spec: str | BackendSpec) -> str:
        """Open and connect the backend ``spec`` names (see app.core.backends); returns its name.
        BackendError when the spec is wrong or the backend cannot be made."""
        spec = parse_backend_spec(spec) if isinstance(spec, str) else spec
        backend = self._backend_maker(spec)()
        self.connect_backend(backend)
        return backend.name

    def _backend_maker(self, spec: BackendSpec) -> Callable[[], object]:
        """A function making the backend ``spec`` names (what it needs of the session read now)."""
        calibration = self.calibration() if spec.kind == "serial" else None
        robot, start = self.state.robot, self.state.motion.start
        return lambda: open_backend(spec, robot, start=start, calibration=calibration)

    def _safety_layer(self, backend) -> SafetyLayer:
        return SafetyLayer(backend, self.state.robot, clock=self.clock, self_collision=self.collisions)

    def connect_backend(self, backend) -> None:
        """Connect an already made backend (tests, or a backend of one's own)."""
        self.disconnect()
        self._adopt(_connected(self._safety_layer(backend)))

    def begin_connect(self, spec: str | BackendSpec, make_backend: Callable[[], object] | None = None) -> Connecting:
        """A connection to ``spec`` (or to what ``make_backend`` makes) to ``open`` off the GUI
        thread and hand to ``finish_connect``; BackendError at once for a wrong spec.  A connection
        still under way is cancelled."""
        spec = parse_backend_spec(spec) if isinstance(spec, str) else spec
        make = make_backend or self._backend_maker(spec)
        self.cancel_connect()
        device = getattr(self.backend, "device", None)
        retired = self.detach() if device and device == spec.device else None
        self.connecting = Connecting(spec, lambda: self._safety_layer(make()), retired)
        return self.connecting

    def finish_connect(self, connecting: Connecting, safety: SafetyLayer | None) -> SafetyLayer | None:
        """Swap in ``safety``, what ``connecting.open`` returned, unless the connection was
        cancelled meanwhile.  Returns the layer now out of use (the robot replaced, or ``safety``
        when cancelled) for the caller to close, off the GUI thread."""
        if connecting is self.connecting:
            self.connecting = None
        if safety is None or connecting.cancelled.is_set():
            return safety
        old = self.detach(tell=False)
        self._adopt(safety)
        return old

    def cancel_connect(self) -> None:
        """Cancel the connection under way, if any."""
        if self.connecting is not None:
            self.connecting.cancelled.set()
            self.connecting = None

    def _adopt(self, safety: SafetyLayer) -> None:
        backend = safety.backend
        self.safety = safety
        self._error_count = backend.problems
        self.requested_power = np.ones(self.state.robot.n_joints, dtype=bool)
        self._power_differs_s = None
        self.state.set_recording(None)
        self._send(self.held_posture(), FOLLOW_S)  # a soft start to the pose the editor holds
        self.connection_changed.emit(backend.name)

    def disconnect(self) -> None:
        """Disconnect the robot (and cancel a connection under way)."""
        safety = self.detach()
        if safety is not None:
            safety.close()

    def detach(self, tell: bool = True) -> SafetyLayer | None:
        """Disconnect the robot without closing it (and cancel a connection under way): returns its
        safety layer for the caller to close, off the GUI thread."""
        if tell:
            self.cancel_connect()
        safety, self.safety = self.safety, None
        if safety is None:
            return None
        self.playing = False
        self.reactive = None
        self.state.set_live(None)
        if tell:
            self.connection_changed.emit("")
        return safety

    # -- safety ------------------------------------------------------------------------------

    def emergency_stop(self, reason: str = "emergency stop (Esc)") -> bool:
        """True when there was a robot to stop.  A connection under way is cancelled."""
        if self.connecting is not None:
            self.message.emit(f"Connecting {self.connecting.spec} cancelled: {reason}")
            self.cancel_connect()
        if self.safety is None:
            return False
        self.stop_reactive()
        self.safety.emergency_stop(reason)
        self.stopped.emit(reason)
        return True

    def resume(self) -> None:
        if self.safety is not None:
            self.safety.resume()
            self.safety.set_power(self.requested_power)  # torque the stop kept off comes back
            self._send(self.held_posture(), FOLLOW_S)

    def mark_hand_moves(self) -> None:
        """Start noting which joints get powered off (to be moved by hand): the pedal went down."""
        self.moved_by_hand[:] = False

    def set_power(self, mask: np.ndarray) -> None:
        self.requested_power = np.asarray(mask, dtype=bool).copy()
        self.moved_by_hand |= ~self.requested_power
        if self.safety is not None and not self.safety.set_power(self.requested_power):
            self.message.emit("Torque stays off until the robot is resumed after its stop")

    def set_joint_power(self, joint: int, on: bool) -> None:
        mask = self.requested_power.copy()
        mask[joint] = on
        self.set_power(mask)

    def power_on(self) -> None:
        self.set_power(np.ones(self.state.robot.n_joints, dtype=bool))

    def reading(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(measured posture, joints NOT moved by hand since the pedal went down), or None."""
        live = self.state.live
        return None if live is None else (live.posture.copy(), ~self.moved_by_hand)

    # -- playing and recording -----------------------------------------------------------------

    def play_reactive(self, policy) -> None:
        """Play a ``ReactivePolicy`` (robust playback) on the robot, told what the robot senses:
        the simulated robot ticks it on its physics thread at every control period; any other
        robot is ticked here, from its latest readings, through the safety layer."""
        if self.safety is None:
            raise BackendError("connect a robot first (Robot menu)")
        self.stop_reactive()
        backend = self.safety.backend
        if callable(getattr(backend, "play_reactive", None)):  # ticked on its thread: the rules go along
            backend.play_reactive(self.safety.guarded(policy))
        else:
            policy.reset()
            self._reactive_origin_s = self.clock()
        self.reactive = policy

    def stop_reactive(self) -> None:
        if self.reactive is None:
            return
        self.reactive = None
        backend = self.backend
        if callable(getattr(backend, "play_reactive", None)):
            backend.play_reactive(None)

    def on_playing_changed(self, playing: bool) -> None:
        """The editor started or stopped playing: record the run on the robot."""
        if self.safety is None:
            return
        if self.state.show_recording:  # watching the recorded run (slow play, scrub): the robot rests
            self.playing = False
            return
        if playing and not self.playing:
            self.state.set_recording(None)
            motion = self.state.motion
            period = motion.duration_s if motion.loop else 0.0
            self._recording = Recording(self.state.robot.joint_names, backend=self.safety.name, period_s=period)
            self._cycle, self._last_t = 0, self.state.cursor_s
        elif not playing and self.playing and self._recording is not None and len(self._recording):
            self.state.set_recording(self._recording, show=True)
            self._recording = None
            self.run_recorded.emit()
        self.playing = playing

    def reset_simulation(self) -> bool:
        """Put the simulated robot back on its feet at the posture the editor holds."""
        if not self.can("physics"):
            return False
        self.backend.reset(self.held_posture())
        self.safety.resume()
        return True

    def toggle_physics_pause(self) -> bool | None:
        """Pause or resume the simulated physics; returns the new paused state (None: no simulation)."""
        if not self.can("physics"):
            return None
        backend = self.backend
        if backend.paused:
            backend.resume()
        else:
            backend.pause()
        return backend.paused

    def save_recording(self, motion_path: Path,
                       then: Callable[[Path, Exception | None], object] | None = None) -> bool:
        """Write the recorded run of ``motion_path`` to its ``recording_path`` on the file worker;
        False when there is no run.  ``then(path, error)`` on the editor's thread once written
        (error: the OSError, or the InputError of a run over the size cap); without it, a failure
        is told."""
        recording = self.state.recording  # finished: nothing appends to it
        if recording is None:
            return False
        path = Path(motion_path)  # the run's file, once the worker found where it goes (it looks at folders)

        def write() -> None:
            nonlocal path
            path = recording_path(motion_path)
            recording.save(path)

        def written(future) -> None:
            error = future.exception()
            if then is not None:
                then(path, error)
            elif error is not None:
                self.message.emit(f"The recorded run was not saved: {file_problem(path, error)}")
        self.files.submit(write, written)
        return True

    def load_recording(self, motion_path: Path) -> None:
        """Read the recorded run of ``motion_path``, if it has one, on the file worker and show it
        once read (``tick``), if the same motion is still open unchanged and no run was recorded
        meanwhile.  A damaged or oversized run is told."""
        revision, joint_names = self.state.revision, list(self.state.robot.joint_names)

        def read() -> Recording | None:
            path = recording_path(motion_path)
            return Recording.load(path, joint_names) if path.exists() else None

        def loaded(future) -> None:
            error = future.exception()
            if isinstance(error, InputError):
                self.message.emit(f"Recorded run not loaded: {error}")
            elif error is not None:
                raise error
            elif (future.result() is not None and self.state.path == motion_path
                  and self.state.revision == revision and self.state.recording is None):
                # it comes along, not on show: an opened motion shows the motion and Play drives the
                # robot (Robot -> Show the recorded run shows it)
                self.state.set_recording(future.result(), show=False)
        self.files.submit(read, loaded)

    # -- limbs moved by hand ---------------------------------------------------------------------

    def push(self, part: str, point_world: np.ndarray, force_n: np.ndarray) -> None:
        if self.can("physics"):
            self._dragging = True
            self.backend.push(part, point_world, force_n)

    def release(self) -> None:
        if self.can("physics"):
            self.backend.release()
        self._dragging = False

    # -- the tick -------------------------------------------------------------------------------

    def tick(self, now_s: float) -> None:
        self.files.poll()
        safety = self.safety
        if safety is None:
            return
        self._report_backend_problems()
        paused = self.can("physics") and bool(safety.backend.paused)
        simulated = self.can("physics")
        if self.reactive is not None and simulated and getattr(safety.backend, "reactive_policy", 0) is None:
            self.reactive = None  # a command took over (a stop, a reset)
        # watchdog: the robot must keep answering while it executes a motion, whatever started it (a
        # play, a reacting player, the soft start, following an edit, a server's move: SafetyLayer.moving)
        watching = False if paused else (True if self.playing or self.reactive is not None else None)
        if not safety.stopped and not safety.check(watching):  # the watchdog stopped it: the session's stop follows
            self.stop_reactive()
            self.stopped.emit(safety.stop_reason)
        if self.reactive is not None and not simulated:  # the simulation ticks it itself
            self._send(self.reactive.act(now_s - self._reactive_origin_s, safety.latest_state()), PLAY_STEP_S)
        elif self.playing and not paused:
            t = self.state.cursor_s
            self._send(self.state.playing_posture(), PLAY_STEP_S)
            if self._recording is not None:
                period = self._recording.period_s
                if period > 0 and t < self._last_t - period / 2:  # the loop wrapped around
                    self._cycle += 1
                self._last_t = t
                self._recording.append(self._cycle * period + t, safety.latest_state())
        live = safety.latest_state()
        self._follow_robot_power(live.powered, now_s, safety.stopped)
        if _differs(self.state.live, live):  # a robot at rest is not redrawn 60 times a second
            self.state.set_live(live)
        if self.can("touch") and not self.can("physics"):
            self._on_skin(live.touch, live.time_s)

    def _follow_robot_power(self, powered, now_s: float, stopped: bool) -> None:
        """The torque asked for becomes what the robot shows when the two differ for
        ``POWER_SETTLE_S`` (servos that were limp when it connected, a servo that let go, another
        program): a joint's power box then switches that joint alone, and the joints found limp
        are told once.  While stopped, what was asked is kept for the resume."""
        powered = np.asarray(powered, dtype=bool)
        if stopped or powered.shape != self.requested_power.shape or np.array_equal(powered, self.requested_power):
            self._power_differs_s = None
            return
        if self._power_differs_s is None:
            self._power_differs_s = now_s
            return
        if now_s - self._power_differs_s < POWER_SETTLE_S:
            return
        limp = np.flatnonzero(self.requested_power & ~powered)
        self.requested_power = powered.copy()
        self._power_differs_s = None
        if len(limp):
            names = ", ".join(self.state.robot.joint_names[j] for j in limp[:4]) + (" …" if len(limp) > 4 else "")
            self.message.emit(f"{len(limp)} joints have no torque on the robot ({names}): they are limp and "
                              "will not move; tick their power boxes (Joints panel) to hold them")

    def _report_backend_problems(self) -> None:
        """A backend whose thread died is stopped; every new problem a backend reported (a refused
        command, a damaged reply, a lost port) is told once."""
        safety = self.safety
        backend = safety.backend
        if backend.problems <= self._error_count:
            return
        self._error_count = backend.problems
        problem = backend.last_problem
        if problem is not None and problem.fatal:
            if not safety.stopped:
                self.emergency_stop(f"{safety.name} failed: {problem}")
        else:
            self.message.emit(f"{safety.name}: {problem}")

    def calibration(self) -> Calibration:
        """The saved skin calibration of this robot, or the default (zero offset, full range)."""
        if self.calibration_path is not None and self.calibration_path.exists():
            try:
                return Calibration.load(self.calibration_path, self.state.robot.n_sensors)
            except InputError as exc:
                self.message.emit(str(exc))
        return Calibration.default(self.state.robot)

    def _on_skin(self, touch: np.ndarray, t: float) -> None:
        if self.in_provision():
            self.hold_limbs(touch > 0)
            self.segmenter.feed(np.zeros_like(touch), t)  # touches while teaching are not touches
            return
        if self._limp_limbs:
            self.hold_limbs(np.zeros_like(touch, dtype=bool))
        if not self.state.document.learned_touches:  # it reads each press and release (a CPG's oscillators time them)
            self._skin_edges(touch > 0)
            return
        pattern = self.segmenter.feed(touch, t)
        if pattern is not None and len(pattern.pressed):
            self.on_touch(pattern)

    def _skin_edges(self, pressed: np.ndarray) -> None:
        """Sensors of the skin that went down or up since the last frame, pressed or released now
        (the editor's clock, which the running CPG is told)."""
        now = self.clock()
        down = np.flatnonzero(pressed & ~self._skin_pressed)
        up = np.flatnonzero(self._skin_pressed & ~pressed)
        self._skin_pressed = pressed.copy()
        if len(down):
            self.state.press([int(k) for k in down], now)
        if len(up):
            self.state.release(now, [int(k) for k in up])

    def hold_limbs(self, pressed: np.ndarray) -> list[str]:
        """Both sides of a limb pressed: power it off; let go: power it on (it holds the pose).
        Returns the limbs powered off now."""
        held = set(limbs_held(self.state.robot, pressed))
        for limb in held - self._limp_limbs:
            mask = self.requested_power.copy()
            mask[limb_joints(self.state.robot, limb)] = False
            self.set_power(mask)
            self.message.emit(f"{limb}: powered off, move it by hand")
        for limb in self._limp_limbs - held:
            mask = self.requested_power.copy()
            mask[limb_joints(self.state.robot, limb)] = True
            self.set_power(mask)
            self.message.emit(f"{limb}: powered on, holding")
        self._limp_limbs = held
        return sorted(held)

    def _send(self, posture: np.ndarray, duration_s: float) -> bool:
        """Command the robot through the safety layer; a refused command is told, never raised."""
        if self.safety is None:
            return False
        try:
            return bool(self.safety.command(posture, duration_s))
        except UnsafeCommand as exc:
            self.message.emit(f"Not sent to the robot: {exc}")
            return False

    def held_posture(self) -> np.ndarray:
        """What the robot is to hold now: the playing posture while a motion plays, else the last
        posture the editor committed (not a touch's animation or a scrub, which are only drawn)."""
        if self.playing or self._committed is None:
            return self.state.playing_posture()
        return self._committed.copy()

    def _on_posture_committed(self, posture: np.ndarray) -> None:
        """Not playing: the robot takes the posture the editor commits (unless a limb is moved by
        hand, or the simulated robot is being pushed)."""
        self._committed = np.array(posture, float)
        if (self.safety is None or self.playing or self.reactive is not None or self._dragging
                or self.state.show_recording):
            return
        if self.state.live is not None:
            by_hand = ~self.requested_power | (self.moved_by_hand if self.in_provision() else False)
            posture = np.where(by_hand, self.state.live.posture, posture)
        if self._send(posture, FOLLOW_S):
            self._tell_collision(posture)

    def _tell_collision(self, shown: np.ndarray) -> None:
        """The robot stopped short of the posture on show (a self-collision on the way): said once
        per set of parts, so what the robot does and what the editor shows never disagree
        silently."""
        target, _ = self.safety.last_command
        parts = self.safety.last_collision
        short = not np.allclose(target, self.state.robot.clamp(shown), atol=1e-6)
        told = parts if short else frozenset()
        if told != self._told_collision and told:
            names = ", ".join(sorted(self.state.robot.parts[k].name for k in told))
            self.message.emit(f"The robot stops short of the posture on show: {names} would collide "
                              "(a move out of the contact is always allowed)")
        self._told_collision = told
