"""The servo setup assistant's core: find the servos on a bus, tell which joint each one drives,
set each joint's zero and direction, read or set the limits, and write it all to robot.toml.
Qt-free; the terminal flow (``main.py setup-servos``) and the Qt dialog (Robot -> Set up servos...)
only ask the user and call these methods, so both work the same on every bus and emulator.

The steps, in order:

1. ``scan``: PING every id; the servos that answer, with their model.
2. ``wiggle(id)``: the servo moves a little (``WIGGLE_RAD``) each way from where it stands and
   back, slowly, within its own limits, so the user can see which joint it is; ``assign`` says it.
3. ``release`` every servo (torque off), the user poses the robot in the reference posture (the
   robot model's default posture unless told otherwise), ``capture_reference`` reads each servo.
4. ``probe_direction(joint)``: the servo turns ``PROBE_RAD`` its own positive way and back, and the
   user says whether the joint turned the model's positive way (``set_direction``).
5. ``read_limits`` / ``write_limits``: the servos' limits as model angles, or the model's joint
   ranges written into the servos.
6. ``servo_specs`` and ``write_toml``: offset and direction per joint into ``[hardware.servos]``;
   ``adopt`` gives the robot model in memory what was written.

Units: the bus speaks ticks (``bus.ticks_per_turn``, 0 at ``bus.center``); the model speaks
radians; ``offset_rad`` is the servo's angle (from its centre) when the joint is at 0 rad, with
``servo angle = direction * joint angle + offset_rad`` (robot.serial.ticks).  Moves are ramped
by this code (a goal every ``STEP_S``), and it is told how to wait (``sleep``), so tests decide it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robot.description import ServoSpec, read_sidecar, validate
from robot.formats.servo_toml import write_servos
from robot.model import RobotModel
from robot.serial import ticks as servo_ticks
from robot.serial.errors import ChecksumError, MalformedReply

WIGGLE_RAD = math.radians(8)
PROBE_RAD = math.radians(10)
MOVE_S = 0.4  # each leg of a wiggle or probe
STEP_S = 0.02


@dataclass(frozen=True)
class FoundServo:
    servo_id: int
    model: str


class ServoSetup:
    """What the assistant learnt so far about the servos of ``robot`` on ``bus`` (a setup bus of
    robot.serial.setup_bus)."""

    def __init__(self, robot: RobotModel, bus, reference_rad: np.ndarray | None = None,
                 sleep: Callable[[float], None] = time.sleep):
        self.robot = robot
        self.bus = bus
        self.sleep = sleep
        self.reference_rad = robot.default_posture.copy() if reference_rad is None else np.asarray(reference_rad)
        if self.reference_rad.shape != (robot.n_joints,):
            raise ValueError(f"reference posture: expected {robot.n_joints} angles, found {self.reference_rad.shape}")
        self.found: list[FoundServo] = []
        self.joint_of: dict[int, str] = {}  # servo id -> joint
        self.reference_ticks: dict[str, int] = {}
        self.directions: dict[str, int] = {}
        self.unset: dict[str, tuple[int, str]] = {}  # joints write_toml left with no servo

    # -- conversions ------------------------------------------------------------------------

    def _rad(self, ticks: float) -> float:
        return ticks * 2 * math.pi / self.bus.ticks_per_turn

    def _ticks(self, angle_rad: float) -> int:
        return round(angle_rad * self.bus.ticks_per_turn / (2 * math.pi))

    def id_of(self, joint: str) -> int:
        for servo_id, name in self.joint_of.items():
            if name == joint:
                return servo_id
        raise KeyError(f"no servo assigned to {joint}")

    # -- 1. scan ------------------------------------------------------------------------------

    def scan(self, ids: Iterable[int] = range(0, 253), timeout_s: float = 0.02,
             patient_s: float = 0.2) -> list[FoundServo]:
        """PING each of ``ids`` (waiting ``timeout_s`` for each); the servos that answer, by id.  A
        reply that comes late (after the next id was asked: a USB adapter's latency, a busy
        machine) or damaged does not end the scan: the ids it concerns are asked again at the end,
        waiting ``patient_s``."""
        ids = list(ids)
        models: dict[int, str] = {}
        again: set[int] = set(ids[-1:])  # the last one's reply, late, would come after the scan
        unanswered_since = 0  # the first id asked after the last clean answer
        for k, servo_id in enumerate(ids):
            try:
                model = self.bus.ping(servo_id, timeout_s)
            except (MalformedReply, ChecksumError) as exc:
                # a late or damaged reply: any id asked since the last clean answer may be the one
                # that sent it, and any asked meanwhile may have answered behind it
                late = getattr(exc, "servo_id", servo_id)
                since = min(ids.index(late) if late in ids[:k] else k, unanswered_since)
                again |= set(ids[since:k + 1])
                continue
            if model is not None:
                models[servo_id] = model
                unanswered_since = k + 1
        for servo_id in sorted((again & set(ids)) - models.keys()):
            for _attempt in range(2):  # a second time when a late reply was still on its way
                try:
                    model = self.bus.ping(servo_id, patient_s)
                except (MalformedReply, ChecksumError):
                    continue
                if model is not None:
                    models[servo_id] = model
                break
        self.found = [FoundServo(i, models[i]) for i in sorted(models)]
        return self.found

    # -- 2. which joint -----------------------------------------------------------------------

    def _ramp(self, servo_id: int, start: int, goal: int, duration_s: float = MOVE_S) -> None:
        steps = max(1, round(duration_s / STEP_S))
        for k in range(1, steps + 1):
            self.bus.move(servo_id, round(start + (goal - start) * k / steps), STEP_S)
            self.sleep(STEP_S)

    def _within_limits(self, servo_id: int, ticks: int) -> int:
        low, high = self.bus.limits(servo_id)
        return min(max(ticks, low), high) if low < high else ticks

    def wiggle(self, servo_id: int, amplitude_rad: float = WIGGLE_RAD, move_s: float = MOVE_S) -> None:
        """Move the servo a little each way from where it stands and back, slowly (``move_s`` a
        leg) and within its limits; it holds where it started afterwards."""
        start = self.bus.position(servo_id)
        amplitude = self._ticks(amplitude_rad)
        self.bus.torque(servo_id, True)
        self.bus.move(servo_id, start, STEP_S)
        up, down = (self._within_limits(servo_id, start + s * amplitude) for s in (1, -1))
        self._ramp(servo_id, start, up, move_s)
        self._ramp(servo_id, up, down, 2 * move_s)
        self._ramp(servo_id, down, start, move_s)

    def assign(self, servo_id: int, joint: str | int) -> None:
        """The user saw ``servo_id`` move ``joint`` (a name or index); a joint had one servo, so an
        earlier one goes."""
        joint = self.robot.joint_names[self.robot.joint_number(joint)]
        self.joint_of = {i: j for i, j in self.joint_of.items() if j != joint}
        self.joint_of[servo_id] = joint

    # -- 3. zero --------------------------------------------------------------------------------

    def release(self) -> None:
        """Torque off every assigned servo, so the user can pose the robot by hand."""
        for servo_id in self.joint_of:
            self.bus.torque(servo_id, False)

    def hold(self) -> None:
        """Torque on again for every assigned servo, where it stands: its goal is set there first, so
        none moves (the setup is over and the robot is handed to the editor)."""
        for servo_id in self.joint_of:
            self.bus.move(servo_id, self.bus.position(servo_id), STEP_S)
            self.bus.torque(servo_id, True)

    def capture_reference(self) -> dict[str, int]:
        """Each assigned servo's position with the robot in the reference posture."""
        self.reference_ticks = {joint: self.bus.position(i) for i, joint in self.joint_of.items()}
        return self.reference_ticks

    # -- 4. direction ------------------------------------------------------------------------------

    def probe_direction(self, joint: str, delta_rad: float = PROBE_RAD, move_s: float = MOVE_S) -> int:
        """Turn ``joint``'s servo ``delta_rad`` its own positive way and back, then limp again;
        where it cannot go that way (a limit, the robot's own body), the other way.  Returns the
        way it turned (+1: the servo's positive), to pass on to ``set_direction``."""
        servo_id = self.id_of(joint)
        start = self.bus.position(servo_id)
        self.bus.torque(servo_id, True)
        self.bus.move(servo_id, start, STEP_S)
        turned = 1
        for sign in (1, -1):
            goal = self._within_limits(servo_id, start + sign * self._ticks(delta_rad))
            self._ramp(servo_id, start, goal, move_s)
            self.sleep(move_s)
            moved = self.bus.position(servo_id) - start
            self._ramp(servo_id, goal, start, move_s)
            if abs(moved) >= self._ticks(delta_rad) / 3:
                turned = sign
                break
        self.bus.torque(servo_id, False)
        return turned

    def set_direction(self, joint: str, same_as_model: bool, turned: int = 1) -> None:
        """The user's answer to a probe that turned the servo ``turned`` (+1 or -1): did the joint
        turn the way the model's angle grows?"""
        self.directions[joint] = turned * (1 if same_as_model else -1)

    # -- 5. limits ----------------------------------------------------------------------------------

    def servo_specs(self) -> dict[str, ServoSpec]:
        """Id, offset and direction of every joint with a servo and a reference reading."""
        specs = {}
        for servo_id, joint in self.joint_of.items():
            if joint not in self.reference_ticks:
                continue
            direction = self.directions.get(joint, 1)
            servo_angle = self._rad(self.reference_ticks[joint] - self.bus.center)
            offset = servo_angle - direction * self.reference_rad[self.robot.joint_index[joint]]
            specs[joint] = ServoSpec(joint, servo_id, float(offset), direction)
        return specs

    def read_limits(self) -> dict[str, tuple[float, float]]:
        """Each set-up joint's limits in the servo, as model angles (low, high)."""
        out = {}
        for joint, spec in self.servo_specs().items():
            a, b = (servo_ticks.from_ticks(t, spec, self.bus.ticks_per_turn, self.bus.center)
                    for t in self.bus.limits(spec.id))
            out[joint] = (min(a, b), max(a, b))
        return out

    def travel(self) -> dict[str, tuple[float, float]]:
        """Each set-up joint's angles at its servo's two ends of travel (0 and ``bus.max_ticks``)."""
        out = {}
        for joint, spec in self.servo_specs().items():
            a, b = (servo_ticks.from_ticks(t, spec, self.bus.ticks_per_turn, self.bus.center)
                    for t in (0, self.bus.max_ticks))
            out[joint] = (min(a, b), max(a, b))
        return out

    def write_limits(self) -> dict[str, tuple[int, int]]:
        """Write the model's joint range into each set-up servo (ticks, low < high); returns them."""
        written = {}
        for joint, spec in self.servo_specs().items():
            k = self.robot.joint_index[joint]
            ends = [servo_ticks.to_ticks(a, spec, self.bus.ticks_per_turn, self.bus.center)
                    for a in (self.robot.lower_rad[k], self.robot.upper_rad[k])]
            low, high = max(0, min(ends)), min(self.bus.max_ticks, max(ends))
            self.bus.set_limits(spec.id, low, high)
            written[joint] = (low, high)
        return written

    # -- 6. robot.toml -------------------------------------------------------------------------------

    def write_toml(self, path: str | Path, protocol: str | None = None,
                   baud: int | None = None) -> dict[str, ServoSpec]:
        """Write the servo specs (and the bus's protocol, baud rate and resolution) into robot.toml.
        Other joints whose line named a servo now set up for another joint are commented out there
        (two joints never share a servo); ``unset`` says which: joint -> (id, its joint now)."""
        specs = self.servo_specs()
        hardware: dict[str, object] = {"ticks_per_turn": self.bus.ticks_per_turn}
        if protocol is not None:
            hardware["protocol"] = protocol
        if baud is not None:
            hardware["baud"] = baud
        self.unset = write_servos(path, specs, hardware)
        return specs

    def adopt(self, path: str | Path) -> None:
        """The robot model takes the ``[hardware]`` of the robot.toml at ``path`` as the project's
        loader reads it back (protocol, baud rate, resolution, servos), so a robot connected in
        this session drives the servos just set up, not the ones the file named when it was loaded."""
        adopt_hardware(self.robot, path)


def adopt_hardware(robot: RobotModel, path: str | Path) -> None:
    """``robot`` takes the ``[hardware]`` of the robot.toml at ``path`` (checked against its joints
    as the loader checks it), and that file becomes its robot.toml (``sidecar.path``): the one a
    later setup writes."""
    written = read_sidecar(Path(path))
    limits = {name: (robot.lower_rad[k], robot.upper_rad[k]) for k, name in enumerate(robot.joint_names)}
    validate(written, robot.joint_names, limits, [p.name for p in robot.parts])
    sidecar = robot.sidecar
    sidecar.protocol, sidecar.baud = written.protocol, written.baud
    sidecar.ticks_per_turn, sidecar.servos = written.ticks_per_turn, dict(written.servos)
    sidecar.path = Path(path)
    robot.servos = dict(written.servos)


# -- the user's copy of a bundled robot ------------------------------------------------------------

USER_ROBOTS = "robots"  # the folder of the user's robot copies, in the application's data folder


def user_data_folder() -> Path:
    """The application's data folder, Qt-free: the one the window keeps meanings.sqlite in
    (``QStandardPaths.AppDataLocation``: ``$XDG_DATA_HOME/touchmotion/touchmotion`` on Linux)."""
    from robot.recording import user_runs_dir

    return user_runs_dir().parent


def user_copy(robot: RobotModel, data_dir: str | Path) -> Path:
    """Where the user's copy of ``robot`` keeps its robot.toml: ``robots/<name>/robot.toml`` in
    ``data_dir`` (the folder is not made here)."""
    return Path(data_dir) / USER_ROBOTS / robot.name / "robot.toml"


def is_bundled_robot(robot: RobotModel) -> bool:
    """The robot's robot.toml is one the program ships (``resources/``): never to be written."""
    from robot.recording import is_bundled

    return robot.sidecar.path is not None and is_bundled(robot.sidecar.path)


def toml_to_write(robot: RobotModel, data_dir: str | Path) -> tuple[Path, bool]:
    """The robot.toml a setup of ``robot`` writes, and whether it is the user's copy of a bundled
    robot (``make_user_copy`` makes it before the first write): a program never writes its own
    ``resources/``.  Another robot's own robot.toml is written where it is."""
    if not is_bundled_robot(robot):
        return Path(robot.sidecar.path), False
    return user_copy(robot, data_dir), True


def make_user_copy(robot: RobotModel, toml: str | Path) -> None:
    """Copy bundled ``robot``'s files (robot.xml, robot.toml, what the model includes) into the
    folder of ``toml``, unless a copy is there already (it is the user's: kept)."""
    toml = Path(toml)
    if toml.exists():
        return
    import shutil

    shutil.copytree(Path(robot.sidecar.path).parent, toml.parent, dirs_exist_ok=True,
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "generate.py"))


def existing_user_copy(robot: RobotModel, data_dir: str | Path) -> Path | None:
    """The robot.toml of the user's copy of bundled ``robot`` in ``data_dir``, if a setup made one."""
    toml = user_copy(robot, data_dir)
    return toml if is_bundled_robot(robot) and toml.is_file() else None
