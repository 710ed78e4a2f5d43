"""The wheeled robot of thesis 6.2.3 and 6.2.6 as a numpy kinematic model: two driven wheels
(at most 0.5 rad/s each) and a caster, an omnidirectional camera counting red pixels of a red
hemisphere of radius 4 m placed 30 m away (128 directions), chemotaxis (``sim.chemotaxis``,
batched over the robots) run every 5 s on that count, and the fraction of the time spent touching
the hemisphere.  Qt-free.

Not given by the thesis, chosen here: wheel radius 0.2 m and track 0.4 m (so full speed is
0.1 m/s), a robot radius of 0.25 m, the count as round(640 * 480 * asin(r / D)^2 / pi^2) for a
target at distance D, the kinematics integrated in 0.5 s steps.  The damages (6.2.3): the right
wheel 1.5 times larger; the right wheel uncontrollable (its speed drawn uniformly each period);
the right wheel's axle turned 90 degrees (it drives the robot sideways); 20 % of the image black
(a sector of 72 degrees of bearing on the robot's right, where the target's pixels are lost).
"""

from __future__ import annotations

import math

import numpy as np

from sim.chemotaxis import ChemotaxisV1, ChemotaxisV2

DAMAGES = ("none", "wheel_size", "uncontrollable", "axle", "camera")
MAX_WHEEL_RAD_S = 0.5
WHEEL_RADIUS_M, TRACK_M, ROBOT_RADIUS_M = 0.2, 0.4, 0.25
TARGET_RADIUS_M, TARGET_DISTANCE_M = 4.0, 30.0
PERIOD_S, SUBSTEP_S = 5.0, 0.5
PIXELS = 640 * 480
BLACK_SECTOR = (-math.pi / 2 - math.radians(36), -math.pi / 2 + math.radians(36))  # bearings, robot frame


def red_pixels(position: np.ndarray, heading: np.ndarray, target: np.ndarray, damage: str) -> np.ndarray:
    """The camera's red pixel count (n,) of each robot."""
    offset = target - position
    distance = np.maximum(np.linalg.norm(offset, axis=1), TARGET_RADIUS_M + 1e-6)
    half = np.arcsin(TARGET_RADIUS_M / distance)
    count = PIXELS * half ** 2 / math.pi ** 2
    if damage == "camera":
        bearing = np.angle(np.exp(1j * (np.arctan2(offset[:, 1], offset[:, 0]) - heading)))
        low, high = np.clip(bearing - half, *BLACK_SECTOR), np.clip(bearing + half, *BLACK_SECTOR)
        count = count * (1 - np.maximum(high - low, 0) / (2 * half))
    return np.round(count)


def _move(position, heading, wheels, damage, rng):
    """Integrate one control period of wheel speeds ``wheels`` (n, 2) rad/s (left, right)."""
    left, right = wheels[:, 0].copy(), wheels[:, 1].copy()
    radius_right = WHEEL_RADIUS_M * (1.5 if damage == "wheel_size" else 1.0)
    if damage == "uncontrollable":
        right = rng.uniform(-MAX_WHEEL_RAD_S, MAX_WHEEL_RAD_S, len(right))
    v_left, v_right = left * WHEEL_RADIUS_M, right * radius_right
    if damage == "axle":  # the right wheel pushes sideways, through the centre line: no turn from it
        forward, lateral, turn = v_left / 2, v_right / 2, -v_left / TRACK_M
    else:
        forward, lateral, turn = (v_left + v_right) / 2, np.zeros_like(v_left), (v_right - v_left) / TRACK_M
    for _ in range(round(PERIOD_S / SUBSTEP_S)):
        c, s = np.cos(heading), np.sin(heading)
        position = position + SUBSTEP_S * np.column_stack((c * forward - s * lateral, s * forward + c * lateral))
        heading = heading + SUBSTEP_S * turn
    return position, heading


def reaching(damage: str, version: int, alpha: float = 0.0, beta: float = 0.0, eta: float = 0.05,
             duration_s: float = 20000.0, targets: int = 128, seed: int = 0) -> dict:
    """Robots toward ``targets`` directions at once: the fraction of the time touching the
    target (6.2.3, Fig. 6.14) and the control periods to the first touch (Fig. 6.23; the
    periods of the run where never)."""
    if damage not in DAMAGES:
        raise ValueError(f"damage: expected one of {', '.join(DAMAGES)}, found {damage!r}")
    rng = np.random.default_rng(seed)
    angles = 2 * np.pi * np.arange(targets) / targets
    target = TARGET_DISTANCE_M * np.column_stack((np.cos(angles), np.sin(angles)))
    position, heading = np.zeros((targets, 2)), np.zeros(targets)
    u0 = rng.uniform(-MAX_WHEEL_RAD_S, MAX_WHEEL_RAD_S, (targets, 2))
    if version == 1:
        rule = ChemotaxisV1(u0, alpha, beta, rng, -MAX_WHEEL_RAD_S, MAX_WHEEL_RAD_S)
    else:
        rule = ChemotaxisV2(u0, eta, rng, -MAX_WHEEL_RAD_S, MAX_WHEEL_RAD_S, adapt_eta=True)
    periods = round(duration_s / PERIOD_S)
    touching = np.zeros(targets)
    first = np.full(targets, periods)
    count = red_pixels(position, heading, target, damage)
    for k in range(periods):
        position, heading = _move(position, heading, rule.u, damage, rng)
        offset = position - target
        distance = np.linalg.norm(offset, axis=1)
        contact = distance <= TARGET_RADIUS_M + ROBOT_RADIUS_M
        # the hemisphere stops the robot at its surface
        position = np.where(contact[:, None], target + offset / np.maximum(distance, 1e-9)[:, None]
                            * (TARGET_RADIUS_M + ROBOT_RADIUS_M), position)
        touching += contact
        first = np.where(contact & (first == periods), k + 1, first)
        now = red_pixels(position, heading, target, damage)
        rule.step(now - count)  # ΔA: more red pixels is better
        count = now
    return {"damage": damage, "version": version, "alpha": alpha, "beta": beta,
            "touching_fraction": round(float(np.mean(touching) / periods), 4),
            "median_periods_to_touch": float(np.median(first)), "reached": int(np.sum(first < periods))}


def ratio_sweep(damage: str, ratios, beta: float = 0.05, **options) -> list[dict]:
    """Fig. 6.14 (f): v1's touching fraction per alpha/beta at a fixed beta."""
    return [reaching(damage, 1, alpha=r * beta, beta=beta, **options) for r in ratios]
