"""Servo position units: a model angle (rad) <-> a bus servo's position ticks, with the servo's
offset and direction from robot.toml ``[hardware.servos]``, and the resolution that applies.
0 rad (after the offset) is the servo's ``center`` tick, half a turn by default (DYNAMIXEL X and
FEETECH STS: 2048 of 4096)."""

from __future__ import annotations

import math

from robot.description import ServoSpec


def resolution(sidecar, protocol: str, native: int) -> int:
    """Ticks per turn of ``protocol``'s servos: robot.toml's ``[hardware] ticks_per_turn`` when
    its ``protocol`` is this one, else the servos' own (a robot.toml written for another bus)."""
    return sidecar.ticks_per_turn if sidecar.protocol == protocol else native


def to_ticks(angle_rad: float, servo: ServoSpec, ticks_per_turn: int, center: int | None = None) -> int:
    """Model angle -> goal position ticks."""
    center = ticks_per_turn // 2 if center is None else center
    servo_angle = servo.direction * angle_rad + servo.offset_rad
    return round(center + servo_angle * ticks_per_turn / (2 * math.pi))


def from_ticks(ticks: int, servo: ServoSpec, ticks_per_turn: int, center: int | None = None) -> float:
    """Present position ticks -> model angle."""
    center = ticks_per_turn // 2 if center is None else center
    servo_angle = (ticks - center) * 2 * math.pi / ticks_per_turn
    return servo.direction * (servo_angle - servo.offset_rad)
