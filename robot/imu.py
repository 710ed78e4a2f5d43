"""Orientation from an accelerometer and gyros: a complementary filter.  Qt-free.

Gives the thesis' o = 2 orientation components: inclination (angle between the torso's up axis
and the vertical) and heading (rotation about the vertical).  The gyros are integrated; the
accelerometer's gravity direction slowly corrects the tilt (heading has no absolute reference).
"""

from __future__ import annotations

import math

import numpy as np

ANGLE_SLACK = 1e-6  # rounding allowed outside an inclination in [0, pi] and a heading in [-pi, pi]


def known_orientation(orientation) -> np.ndarray:
    """``orientation`` as (inclination, heading) floats when it is one (inclination in [0, pi],
    heading in [-pi, pi], as ``inclination_heading`` gives them), else zeros, the orientation
    unknown: NaN, or numbers no IMU gives (a damaged recording, a broken sensor)."""
    inclination, heading = np.asarray(orientation, float).reshape(2).tolist()
    if (math.isfinite(inclination) and math.isfinite(heading) and -ANGLE_SLACK <= inclination <= math.pi
            + ANGLE_SLACK and abs(heading) <= math.pi + ANGLE_SLACK):
        return np.array([inclination, heading])
    return np.zeros(2)


def inclination_heading(q: np.ndarray) -> np.ndarray:
    """(inclination, heading) rad of a body -> world unit quaternion."""
    w, x, y, z = np.asarray(q, dtype=float).tolist()
    up_z = _rotate_xyz(w, x, y, z, 0.0, 0.0, 1.0)[2]
    forward_x, forward_y, _ = _rotate_xyz(w, x, y, z, 1.0, 0.0, 0.0)
    return np.array([math.acos(min(1.0, max(-1.0, up_z))), math.atan2(forward_y, forward_x)])


class ComplementaryFilter:
    """Integrates gyro rates (rad/s, body frame); pulls the tilt toward the measured gravity with
    time constant ``time_constant_s`` (so the result does not depend on how often it is updated).

    Runs once per control tick, so it works on plain floats (numpy's per-call cost on 4-vectors
    was most of its time)."""

    def __init__(self, time_constant_s: float = 0.5):
        self.time_constant_s = time_constant_s
        self.q = np.array([1.0, 0.0, 0.0, 0.0])

    def reset(self, q: np.ndarray | None = None) -> None:
        self.q = np.array([1.0, 0.0, 0.0, 0.0]) if q is None else np.asarray(q, float) / np.linalg.norm(q)

    def update(self, accel: np.ndarray, gyro: np.ndarray, dt_s: float) -> None:
        """One step; ``accel`` is the specific force (m/s^2, body frame; +g up at rest).  The
        orientation is worked out when asked for (``orientation``), not at every step."""
        w, x, y, z = self.q.tolist()
        gx, gy, gz = np.asarray(gyro, dtype=float).tolist()
        rate = math.sqrt(gx * gx + gy * gy + gz * gz)
        angle = rate * dt_s
        if angle > 0:  # q <- q * dq, dq the body-frame rotation by the gyro over dt
            c, s = math.cos(angle / 2), math.sin(angle / 2) / rate
            w, x, y, z = _mul(w, x, y, z, c, s * gx, s * gy, s * gz)
        ax, ay, az = np.asarray(accel, dtype=float).tolist()
        norm = math.sqrt(ax * ax + ay * ay + az * az)
        if norm > 1e-6:
            # where gravity says "up" is, in the world frame: the accelerometer direction rotated by q
            ux, uy, _ = _rotate_xyz(w, x, y, z, ax / norm, ay / norm, az / norm)
            # correction axis = measured_up x (0, 0, 1) = (uy, -ux, 0)
            sin_angle = math.hypot(ux, uy)
            if sin_angle > 1e-9:
                fraction = 1.0 if self.time_constant_s <= 0 else min(1.0, dt_s / self.time_constant_s)
                half = fraction * math.asin(min(1.0, sin_angle)) / 2
                c, s = math.cos(half), math.sin(half) / sin_angle
                w, x, y, z = _mul(c, s * uy, -s * ux, 0.0, w, x, y, z)
        norm = math.sqrt(w * w + x * x + y * y + z * z)
        self.q = np.array([w / norm, x / norm, y / norm, z / norm])

    def orientation(self) -> np.ndarray:
        """(inclination, heading) rad of the current estimate."""
        return inclination_heading(self.q)


def _mul(w1: float, x1: float, y1: float, z1: float, w2: float, x2: float, y2: float,
         z2: float) -> tuple[float, float, float, float]:
    """Quaternion product (w1, x1, y1, z1) * (w2, x2, y2, z2)."""
    return (w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2)


def _rotate_xyz(w: float, x: float, y: float, z: float, vx: float, vy: float,
                vz: float) -> tuple[float, float, float]:
    """Vector (vx, vy, vz) rotated by the unit quaternion (w, x, y, z)."""
    # v + 2 r x (r x v + w v), r = (x, y, z)
    cx, cy, cz = y * vz - z * vy + w * vx, z * vx - x * vz + w * vy, x * vy - y * vx + w * vz
    return vx + 2 * (y * cz - z * cy), vy + 2 * (z * cx - x * cz), vz + 2 * (x * cy - y * cx)
