"""DynamixelBackend: ROBOTIS servos on one Protocol 2.0 bus, behind the RobotBackend interface.
Each cycle: torque changes, the goal positions of all joints in one SYNC WRITE (the host ramps
a command's duration, as DYNAMIXEL goals take effect at once), then the present positions in
one SYNC READ.  Ids, offsets and directions come from robot.toml ``[hardware.servos]``.  The bus
is identified by a PING of every servo before anything else is written."""

from __future__ import annotations

import time

import numpy as np

from robot.backend import RobotState
from robot.model import RobotModel
from robot.serial import dynamixel as dx
from robot.serial.errors import ChecksumError, MalformedReply, PortLost, ReplyTimeout, RobotRefused
from robot.serial.port_backend import INPUT_ERRORS, PortBackend, drop_input


class DynamixelBackend(PortBackend):
    capabilities = frozenset({"power"})

    def __init__(self, robot: RobotModel, device: str, baud: int = 1_000_000, timeout_s: float = 0.05,
                 cycle_s: float = 0.01, find_ports=None):
        super().__init__(robot, device, baud, timeout_s, cycle_s, find_ports)
        missing = [j for j in robot.joint_names if j not in robot.servos]
        if missing:
            raise ValueError(f"{robot.name}: robot.toml [hardware.servos] has no servo for {', '.join(missing)}")
        self.name = f"DYNAMIXEL {device}"
        self.servos = [robot.servos[j] for j in robot.joint_names]
        self.ids = [s.id for s in self.servos]
        self.ticks = robot.sidecar.ticks_per_turn
        self._ramp: tuple[float, np.ndarray, np.ndarray, float] | None = None

    def _goal(self, now: float, current: np.ndarray) -> np.ndarray | None:
        if self._ramp is None:
            return None
        start, origin, goal, duration = self._ramp
        s = 1.0 if duration <= 0 else min(1.0, (now - start) / duration)
        if s >= 1.0:
            self._ramp = None
        return origin + s * (goal - origin)

    def _handshake(self, port) -> str:
        """The model number of every servo (PING), before any other packet is written."""
        drop_input(port)
        bus = dx.DynamixelBus(port, self.timeout_s)
        models = []
        for servo_id in self.ids:
            status = bus.send(dx.ping(servo_id), [servo_id])[servo_id]
            models.append(f"{servo_id}:{int.from_bytes(status.parameters[:2], 'little')}")
        return " ".join(models)

    def _cycle_until_lost(self, port) -> None:
        bus = dx.DynamixelBus(port, self.timeout_s)
        positions = self._state.posture.copy()
        while self._worker.running:
            start = time.monotonic()
            power, target = self._take_pending()
            try:
                if power is not None:
                    for joint in np.flatnonzero(power != self._powered):
                        bus.send(dx.torque(self.ids[joint], bool(power[joint])), [self.ids[joint]])
                        self._powered[joint] = power[joint]
                    power = None
                if target is not None:
                    self._ramp = (start, positions.copy(), target[0], target[1])
                    target = None
                goal = self._goal(start, positions)
                if goal is not None:
                    ticks = {s.id: dx.to_ticks(a, s, self.ticks)
                             for s, a, on in zip(self.servos, goal, self._powered, strict=True) if on}
                    bus.send(dx.sync_write(dx.GOAL_POSITION, 4, ticks))
                ticks_by_id = bus.read_positions(self.ids)
                positions = np.array([dx.from_ticks(ticks_by_id[s.id], s, self.ticks) for s in self.servos])
            except PortLost as exc:
                self._fail(exc)
                return
            except (ReplyTimeout, MalformedReply, ChecksumError, RobotRefused, *INPUT_ERRORS) as exc:
                self._fail(exc)
                self._put_back(power, target)
                bus.resync()
                continue
            self._publish(RobotState(time.monotonic(), positions, self._powered.copy(),
                                     np.zeros(self.robot.n_sensors), np.zeros(2)))
            self._pace(start)
