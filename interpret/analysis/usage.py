"""How users touch: the teaching curve (Fig. 4.15), which sensor moved which joint
(Figs. 3.15-3.22), and normalised mutual information (Figs. 4.19-4.24).  Qt-free."""

from __future__ import annotations

import math

import numpy as np

SENSOR_ON = 0.2  # the real skin: a sensor counts as pressed above 20 % of its range (thesis 4.3)
SCREEN_SENSOR_ON = 0.0  # screen touches: every face the user held counts as pressed (thesis 3.5)
MOTOR_STEP_RAD = math.radians(5)  # a joint counts as moved beyond 5 degrees


def sensor_threshold(sensor_kind: str) -> float:
    """The intensity above which a sensor counts as pressed in the analyses.

    The thesis discretises at 20 % of the maximum force only for the real skin's forces (4.3);
    on the virtual skin (3.5) a sensor is pressed when it was touched at all, whatever the hold
    time, so screen touches ("faces" robots) use intensity > 0.
    """
    return SCREEN_SENSOR_ON if sensor_kind == "faces" else SENSOR_ON


def teaching_curve(taught: np.ndarray, activated: np.ndarray) -> dict[str, np.ndarray]:
    """The three ratios of Fig. 4.15 after each touch k.

    Parameters
    ----------
    taught : (T,) bool, touch k needed teaching
    activated : (T,) int, taught instructions that touch k activated (examples with weight > 0)

    Returns ``taught_per_touch`` (meanings taught / touches), ``taught_per_instruction`` (meanings
    taught / instructions given, counting each taught meaning as one instruction too) and
    ``taught_so_far`` (meanings taught before touch k / all meanings taught).
    """
    taught = np.asarray(taught, dtype=bool)
    activated = np.asarray(activated, dtype=float)
    touches = np.arange(1, len(taught) + 1)
    cumulative = np.cumsum(taught)
    instructions = np.cumsum(np.maximum(activated, 0) + taught)
    total = max(int(cumulative[-1]) if len(cumulative) else 0, 1)
    before = np.concatenate(([0], cumulative[:-1])) if len(taught) else np.zeros(0)
    return {
        "taught_per_touch": cumulative / touches,
        "taught_per_instruction": np.divide(cumulative, instructions, out=np.zeros(len(taught)),
                                            where=instructions > 0),
        "taught_so_far": before / total,
    }


def motor_classes(deltas: np.ndarray, step: float = MOTOR_STEP_RAD) -> np.ndarray:
    """-1 / 0 / +1 per joint: moved down, not moved, moved up (beyond ``step``)."""
    deltas = np.asarray(deltas, float)
    return np.where(deltas > step, 1, np.where(deltas < -step, -1, 0))


def usage_matrix(touches: np.ndarray, deltas: np.ndarray, sensor_on: float = SENSOR_ON) -> np.ndarray:
    """(n_sensors, n_joints) counts: examples in which the sensor was pressed and the joint moved."""
    pressed = (np.asarray(touches) > sensor_on).astype(int)
    moved = (motor_classes(deltas) != 0).astype(int)
    return pressed.T @ moved


def _entropy(labels: np.ndarray) -> float:
    _, counts = np.unique(labels, return_counts=True)
    p = counts / counts.sum()
    return float(-(p * np.log(p)).sum())


def _mutual_information(a: np.ndarray, b: np.ndarray) -> float:
    pairs = np.stack([a, b], axis=1)
    _, joint = np.unique(pairs, axis=0, return_counts=True)
    return _entropy(a) + _entropy(b) - float(-(joint / joint.sum() * np.log(joint / joint.sum())).sum())


def normalised_mi(a: np.ndarray, b: np.ndarray) -> float:
    """I(a; b) / sqrt(H(a) H(b)); 0 when either variable is constant."""
    ha, hb = _entropy(a), _entropy(b)
    if ha <= 0 or hb <= 0:
        return 0.0
    return max(0.0, _mutual_information(a, b) / math.sqrt(ha * hb))


def sensor_motor_nmi(touches: np.ndarray, deltas: np.ndarray, sensor_on: float = SENSOR_ON) -> np.ndarray:
    """(n_sensors, n_joints) NMI between 'sensor pressed' and the joint's -1/0/+1 class."""
    pressed = (np.asarray(touches) > sensor_on).astype(int)
    classes = motor_classes(deltas)
    return np.array([[normalised_mi(pressed[:, s], classes[:, j]) for j in range(classes.shape[1])]
                     for s in range(pressed.shape[1])])


def motor_motor_nmi(deltas: np.ndarray) -> np.ndarray:
    """(n_joints, n_joints) NMI between the joints' -1/0/+1 classes (which joints move together)."""
    classes = motor_classes(deltas)
    m = classes.shape[1]
    return np.array([[normalised_mi(classes[:, i], classes[:, j]) for j in range(m)] for i in range(m)])
