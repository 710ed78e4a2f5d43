"""The part every bus servo backend shares (DYNAMIXEL, FEETECH, Hiwonder): one servo per joint
with its id, offset and direction from robot.toml ``[hardware.servos]``, identified at connection
by the model of every servo, and one cycle: torque changes, the goals, the present positions.  Which servos hold (torque
on) is read from them on connecting, never assumed.

A command's duration is ramped by the host (a goal each cycle, as DYNAMIXEL and FEETECH goals take
effect at once), from the goal last written, unless the servo moves with a time of its own
(``servo_ramps``: Hiwonder's MOVE_TIME_WRITE), when the target goes out once with the time left
and the servo moves from where it is.  ``RobotState.target`` follows what went out: the goal last
written (the servo's own ramp towards it, when it times the move), converted back from the ticks
sent; a joint powered on mid-move holds where it is (its part of the move is dropped), as the
servo does.  The port, the thread, reconnection and the identity check are ``PortBackend``'s;
safety is the caller's (the editor's safety layer sits in front of every backend).
"""

from __future__ import annotations

import time

import numpy as np

from robot.backend import RobotState
from robot.model import RobotModel
from robot.serial import ticks as servo_ticks
from robot.serial.errors import ChecksumError, MalformedReply, PortLost, ReplyTimeout, RobotRefused
from robot.serial.port_backend import INPUT_ERRORS, PortBackend, drop_input


class BusServoBackend(PortBackend):
    """Subclasses give ``protocol`` and implement ``_bus(port)``, ``_model(bus, id)``,
    ``_torque(bus, id, on)``, ``_torque_is_on(bus, id)``, ``_write_goals(bus, ticks_by_id,
    duration_s)`` (returning the ticks written) and ``_read_ticks(bus)``; ticks are converted by
    ``robot.serial.ticks`` around ``center`` (None: half a turn)."""

    capabilities = frozenset({"power"})
    protocol = ""  # for messages
    kind = ""  # robot.toml [hardware] protocol
    native_ticks = 4096  # ticks per turn when robot.toml is written for another bus
    center: int | None = None  # the tick of 0 rad (after the offset); None: half a turn
    servo_ramps = False

    def __init__(self, robot: RobotModel, device: str, baud: int, timeout_s: float, cycle_s: float,
                 find_ports=None):
        super().__init__(robot, device, baud, timeout_s, cycle_s, find_ports)
        missing = [j for j in robot.joint_names if j not in robot.servos]
        if missing:
            raise ValueError(f"{robot.name}: robot.toml [hardware.servos] has no servo for {', '.join(missing)}")
        self.name = f"{self.protocol} {device}"
        self.servos = [robot.servos[j] for j in robot.joint_names]
        self.ids = [s.id for s in self.servos]
        shared = {i: [j for j in robot.joint_names if robot.servos[j].id == i] for i in set(self.ids)
                  if self.ids.count(i) > 1}
        if shared:
            raise ValueError(f"{robot.name}: robot.toml [hardware.servos] gives one servo to two joints: "
                             + "; ".join(f"servo {i} to {' and '.join(js)}" for i, js in sorted(shared.items())))
        self.ticks = servo_ticks.resolution(robot.sidecar, self.kind, self.native_ticks)
        self._ramp: tuple[float, np.ndarray, np.ndarray, float] | None = None

    # -- what a protocol supplies ------------------------------------------------------------

    def _bus(self, port):
        raise NotImplementedError

    def _model(self, bus, servo_id: int) -> int | str:
        """What the servo says it is (its model number), for the bus's identity."""
        raise NotImplementedError

    def _torque(self, bus, servo_id: int, on: bool) -> None:
        raise NotImplementedError

    def _torque_is_on(self, bus, servo_id: int) -> bool:
        raise NotImplementedError

    def _write_goals(self, bus, ticks_by_id: dict[int, int], duration_s: float) -> dict[int, int]:
        """Write the goals; returns the ticks written, after the protocol's own limits."""
        raise NotImplementedError

    def _read_ticks(self, bus) -> dict[int, int]:
        raise NotImplementedError

    def _report(self, bus) -> None:
        """After a good cycle: report what the servos flagged (fault bits), if the protocol has any."""

    # -- the cycle -----------------------------------------------------------------------------

    def _to_ticks(self, angle_rad: float, servo) -> int:
        return servo_ticks.to_ticks(angle_rad, servo, self.ticks, self.center)

    def _from_ticks(self, ticks: int, servo) -> float:
        return servo_ticks.from_ticks(ticks, servo, self.ticks, self.center)

    def _goal(self, now: float) -> tuple[np.ndarray, float] | None:
        """The goal to write now and the time the servo has to reach it (host ramp: 0)."""
        if self._ramp is None:
            return None
        start, origin, goal, duration = self._ramp
        if self.servo_ramps:
            self._ramp = None
            return goal, max(0.0, duration - (now - start))
        s = 1.0 if duration <= 0 else min(1.0, (now - start) / duration)
        if s >= 1.0:
            self._ramp = None
        return origin + s * (goal - origin), 0.0

    def _handshake(self, port) -> str:
        """The model number of every servo, before any other packet is written."""
        drop_input(port)
        bus = self._bus(port)
        return " ".join(f"{servo_id}:{self._model(bus, servo_id)}" for servo_id in self.ids)

    def _cycle_until_lost(self, port) -> None:
        bus = self._bus(port)
        positions = self._state.posture.copy()
        # what the servos hold is what they say (a servo set up limp stays limp until powered), and
        # their goals are not known again until one is written (they may have been switched off)
        self._powered = np.array([self._torque_is_on(bus, servo_id) for servo_id in self.ids])
        self._setpoint = None
        while self._worker.running:
            start = time.monotonic()
            power, target = self._take_pending()
            switched = np.zeros(self.robot.n_joints, dtype=bool)
            try:
                if power is not None:
                    for joint in np.flatnonzero(power != self._powered):
                        self._torque(bus, self.ids[joint], bool(power[joint]))
                        self._powered[joint] = power[joint]
                        switched[joint] = True
                    power = None
                    self._hold_ramp(switched, positions)
                if target is not None:
                    here = self._setpoint_at(start)
                    origin = positions if here is None else np.where(self._powered, here, positions)
                    self._ramp = (start, origin, target[0], target[1])
                    target = None
                goal = self._goal(start)
                if goal is not None:
                    self._write(bus, start, goal, positions)
                ticks_by_id = self._read_ticks(bus)
                positions = np.array([self._from_ticks(ticks_by_id[s.id], s) for s in self.servos])
            except PortLost as exc:
                self._fail(exc)
                return
            except (ReplyTimeout, MalformedReply, ChecksumError, RobotRefused, *INPUT_ERRORS) as exc:
                self._fail(exc)
                self._put_back(power, target)
                bus.resync()
                continue
            self._hold_measured(switched | ~self._powered, positions)
            self._publish(RobotState(time.monotonic(), positions, self._powered.copy(),
                                     np.zeros(self.robot.n_sensors), np.zeros(2)))
            self._report(bus)
            self._pace(start)

    def _hold_ramp(self, joints: np.ndarray, positions: np.ndarray) -> None:
        """Joints whose torque was just switched hold where they are: the move under way leaves them."""
        if self._ramp is not None and joints.any():
            start, origin, goal, duration = self._ramp
            self._ramp = (start, np.where(joints, positions, origin), np.where(joints, positions, goal), duration)

    def _write(self, bus, now: float, goal: tuple[np.ndarray, float], positions: np.ndarray) -> None:
        """Write ``goal`` (angles, the time the servos have) to the powered servos and record what
        they were told."""
        angles, duration_s = goal
        ticks = {s.id: self._to_ticks(a, s) for s, a, on in zip(self.servos, angles, self._powered, strict=True) if on}
        if not ticks:
            return
        written = self._write_goals(bus, ticks, duration_s)
        here = self._setpoint_at(now)
        sent = positions.copy() if here is None else here
        for joint, servo in enumerate(self.servos):
            if servo.id in written:
                sent[joint] = self._from_ticks(written[servo.id], servo)
        if self.servo_ramps:  # the servo moves from where it is, over the time given
            self._told(now, np.where(self._powered, positions, sent), sent, duration_s)
        else:
            self._told(now, sent, sent)
