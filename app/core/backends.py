"""One factory for every robot backend, from a spec string.  Qt-free.

Specs:
    model                          no robot: the view shows the commanded posture
    sim[:ENV][,stand]              the MuJoCo robot in ENV (flat, friction:0.1, slope:20, rough:3,
                                   combined with +); ``,stand`` fixes its base (teaching on a stand)
    serial:DEVICE[@BAUD]           a robot speaking the project's ASCII protocol (default 115200)
    dynamixel:DEVICE[@BAUD]        DYNAMIXEL Protocol 2.0 servos (default 1000000)
    feetech:DEVICE[@BAUD]          FEETECH STS/SMS/SCS bus servos (default 1000000)
    hiwonder:DEVICE[@BAUD]         Hiwonder / LewanSoul LX bus servos (default 115200)

Capabilities a backend declares (``backend.capabilities``):
    power      torque on and off per joint
    physics    simulated: reset, pause/resume, push/release a part by hand, base pose for drawing
    touch      it reports touch intensities (a skin, or simulated contact forces)
    calibrate  it reports the raw skin readings (``raw_touch``) for the skin calibration
    imu        it reports the orientation (inclination, heading)

Errors: one type, ``robot.backend.BackendError``, for a spec that names no backend, a backend
that cannot be opened, and every problem a running backend reports (``problems``, ``last_problem``;
``fatal`` when it stopped).
"""

from __future__ import annotations

from dataclasses import dataclass

from robot.backend import BackendError
from robot.errors import InputError
from robot.model import RobotModel
from robot.skin import Calibration

DEFAULT_BAUD = {"serial": 115200, "dynamixel": 1_000_000, "feetech": 1_000_000, "hiwonder": 115200}
BUS_BACKENDS = {"dynamixel": ("robot.serial.dynamixel_backend", "DynamixelBackend"),
                "feetech": ("robot.serial.feetech_backend", "FeetechBackend"),
                "hiwonder": ("robot.serial.hiwonder_backend", "HiwonderBackend")}


@dataclass(frozen=True)
class BackendSpec:
    kind: str  # "model", "sim", "serial" or a bus servo protocol (BUS_BACKENDS)
    env: str = "flat"
    stand: bool = False
    device: str = ""
    baud: int = 0

    def __str__(self) -> str:
        if self.kind == "model":
            return "model"
        if self.kind == "sim":
            return f"sim:{self.env}" + (",stand" if self.stand else "")
        return f"{self.kind}:{self.device}@{self.baud}"


def parse_backend_spec(text: str) -> BackendSpec:
    """``text`` as a BackendSpec; BackendError naming what was expected."""
    text = str(text).strip()
    kind, _, rest = text.partition(":")
    if kind == "model" and not rest:
        return BackendSpec("model")
    if kind == "sim":
        parts = [p for p in rest.split(",") if p] if rest else []
        stand = "stand" in parts
        envs = [p for p in parts if p != "stand"]
        if len(envs) > 1:
            raise BackendError(f"backend {text!r}: expected sim:ENV[,stand], found more than one environment")
        return BackendSpec("sim", env=envs[0] if envs else "flat", stand=stand)
    if kind in DEFAULT_BAUD:
        device, _, baud_text = rest.rpartition("@") if "@" in rest else (rest, "", "")
        if not device:
            raise BackendError(f"backend {text!r}: expected {kind}:DEVICE[@BAUD], e.g. {kind}:/dev/ttyUSB0")
        try:
            baud = int(baud_text) if baud_text else DEFAULT_BAUD[kind]
        except ValueError:
            raise BackendError(f"backend {text!r}: expected a whole baud rate, found {baud_text!r}") from None
        if not 1200 <= baud <= 12_000_000:
            raise BackendError(f"backend {text!r}: expected a baud rate from 1200 to 12000000, found {baud}")
        return BackendSpec(kind, device=device, baud=baud)
    raise BackendError(f"backend {text!r}: expected model, sim[:ENV][,stand], serial:DEVICE[@BAUD] "
                       "or dynamixel|feetech|hiwonder:DEVICE[@BAUD]")


def open_backend(spec: str | BackendSpec, robot: RobotModel, start: str = "standing",
                 calibration: Calibration | None = None):
    """A backend for ``robot`` (not yet connected); BackendError when it cannot be made."""
    spec = parse_backend_spec(spec) if isinstance(spec, str) else spec
    if spec.kind == "model":
        from robot.backend import ModelOnlyBackend

        return ModelOnlyBackend(robot)
    if spec.kind == "sim":
        from sim.backend import MujocoBackend
        from sim.environment import parse_environment

        try:
            env = parse_environment(spec.env)
        except InputError as exc:
            raise BackendError(str(exc)) from None
        return MujocoBackend(robot, env, realtime=True, fixed_base=spec.stand, start=start)
    if spec.kind in BUS_BACKENDS:
        import importlib

        module, name = BUS_BACKENDS[spec.kind]
        try:
            return getattr(importlib.import_module(module), name)(robot, spec.device, spec.baud)
        except ValueError as exc:
            raise BackendError(f"{spec.device}: {exc}", spec.kind) from None
    from robot.serial.ascii_backend import AsciiSerialBackend

    return AsciiSerialBackend(robot, spec.device, spec.baud, calibration=calibration)


PROTOCOL_TITLES = {"serial": "the project's ASCII protocol", "dynamixel": "DYNAMIXEL Protocol 2.0",
                   "feetech": "FEETECH STS/SCS", "hiwonder": "Hiwonder / LewanSoul LX"}


def backend_kind(protocol: str) -> str:
    """The backend kind that speaks a wire ``protocol`` (``ascii`` is ``serial``, a bus protocol its own)."""
    return "serial" if protocol == "ascii" else protocol


def robot_kind(robot: RobotModel) -> str:
    """The backend kind robot.toml's ``[hardware] protocol`` names; BackendError for a protocol no
    backend speaks."""
    protocol = robot.sidecar.protocol
    kind = backend_kind(protocol)
    if kind not in DEFAULT_BAUD:
        raise BackendError(f"{robot.sidecar.path}: [hardware] protocol = {protocol!r}: expected ascii, "
                           f"{', '.join(BUS_BACKENDS)}")
    return kind


def port_spec(text: str, robot: RobotModel) -> BackendSpec:
    """What the user typed to connect a port: a whole backend spec (``dynamixel:/dev/ttyUSB0``,
    ``serial:COM3@115200``) as typed, or a device alone, spoken to as the robot's robot.toml says
    (``[hardware]`` protocol and baud rate); BackendError naming what was expected."""
    text = str(text).strip()
    kind = text.partition(":")[0]
    if kind in DEFAULT_BAUD or kind in ("model", "sim"):
        return parse_backend_spec(text)
    if not text:
        raise BackendError("expected a device (e.g. /dev/ttyUSB0) or a backend spec such as "
                           "dynamixel:/dev/ttyUSB0@1000000")
    return parse_backend_spec(f"{robot_kind(robot)}:{text}@{robot.sidecar.baud}")


def bus_spec(text: str):
    """``text`` as a bus servo spec (``dynamixel|feetech|hiwonder:DEVICE[@BAUD]``); BackendError
    naming what was expected."""
    spec = parse_backend_spec(text)
    if spec.kind not in BUS_BACKENDS:
        raise BackendError(f"expected {'|'.join(BUS_BACKENDS)}:DEVICE[@BAUD], found {text!r}")
    return spec


def open_bus(spec, robot):
    """The setup bus ``spec`` names, at robot.toml's resolution when robot.toml is written for that
    bus (else the bus's own); PortLost when the port cannot be opened."""
    from robot.serial.setup_bus import open_setup_bus
    from robot.serial.ticks import resolution

    ticks = resolution(robot.sidecar, spec.kind, None)  # None: the bus's own
    return open_setup_bus(spec.kind, spec.device, spec.baud, ticks)
