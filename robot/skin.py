"""The real skin: per-sensor calibration and touch segmentation (thesis 4.1-4.2).  Qt-free.

Raw readings are normalised with a per-sensor offset (at rest) and range (fully pressed); a
sensor counts as touched above 20 % of its range.  A touch starts when a sensor crosses the
threshold and ends when all are released; its intensity per sensor is the peak normalised value.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robot.errors import InputError
from robot.formats.atomic import write_atomic
from robot.formats.regular_files import open_regular
from robot.model import RobotModel
from robot.touch import TouchPattern

THRESHOLD_FRACTION = 0.2
CALIBRATION_FORMAT = "touchmotion.skin-calibration"
MIN_RANGE = 1.0


@dataclass
class Calibration:
    offset: np.ndarray  # raw value at rest
    range: np.ndarray  # raw value fully pressed minus the offset
    threshold: float = THRESHOLD_FRACTION

    @classmethod
    def default(cls, robot: RobotModel) -> Calibration:
        """Before calibrating: zero offset, the sidecar's full-scale raw value as range."""
        n = robot.n_sensors
        return cls(np.zeros(n), np.full(n, float(robot.sidecar.raw_max)), robot.sidecar.threshold_fraction)

    @classmethod
    def from_samples(cls, at_rest: np.ndarray, pressed_peak: np.ndarray, threshold: float = THRESHOLD_FRACTION
                     ) -> Calibration:
        """Offset = mean reading at rest; range = peak reading when pressed minus the offset."""
        offset = np.mean(np.atleast_2d(at_rest), axis=0)
        peak = np.max(np.atleast_2d(pressed_peak), axis=0)
        return cls(offset, np.maximum(peak - offset, MIN_RANGE), threshold)

    def normalise(self, raw: np.ndarray) -> np.ndarray:
        """Intensity in [0, 1]; readings below the threshold count as no touch (0)."""
        level = np.clip((np.asarray(raw, float) - self.offset) / self.range, 0.0, 1.0)
        return np.where(level > self.threshold, level, 0.0)

    def save(self, path: Path) -> None:
        write_atomic(path, json.dumps({"format": CALIBRATION_FORMAT, "version": 1,
                                       "threshold": self.threshold, "offset": self.offset.tolist(),
                                       "range": self.range.tolist()}) + "\n")

    @classmethod
    def load(cls, path: Path, n_sensors: int) -> Calibration:
        """Read a file ``save`` wrote; every problem is an InputError naming the file and the field."""
        try:
            with open_regular(path, "r", encoding="utf-8") as f:
                doc = json.loads(f.read())
        except UnicodeDecodeError as exc:
            raise InputError(path, f"byte {exc.start}", "expected UTF-8 text") from None
        except (OSError, ValueError, RecursionError) as exc:  # ValueError: bad JSON, an integer of too many digits
            detail = "nested too deeply" if isinstance(exc, RecursionError) else exc
            raise InputError(path, "file", f"not a skin calibration ({detail})") from None
        if not isinstance(doc, dict):
            raise InputError(path, "top level", "expected a JSON object {offset, range, threshold}")
        if doc.get("format", CALIBRATION_FORMAT) != CALIBRATION_FORMAT:
            raise InputError(path, "format", f"expected {CALIBRATION_FORMAT!r}")
        offset, span = (_sensor_values(path, doc, key, n_sensors) for key in ("offset", "range"))
        if not np.all(span > 0):
            raise InputError(path, "range", "expected positive ranges")
        threshold = doc.get("threshold", THRESHOLD_FRACTION)
        if isinstance(threshold, bool) or not isinstance(threshold, (int, float)) or not 0 <= threshold < 1:
            raise InputError(path, "threshold", "expected a fraction of the range from 0 to 1")
        return cls(offset, span, float(threshold))


def _sensor_values(path: Path, doc: dict, key: str, n_sensors: int) -> np.ndarray:
    values = doc.get(key)
    if not (isinstance(values, list) and len(values) == n_sensors
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)):
        raise InputError(path, key, f"expected {n_sensors} values, one number per sensor")
    try:
        array = np.array(values, dtype=float)
    except OverflowError:
        array = np.array([np.inf])
    if not np.all(np.isfinite(array)):
        raise InputError(path, key, "expected finite numbers")
    return array


class TouchSegmenter:
    """Feed calibrated frames with their time; a completed touch comes out when all are released."""

    def __init__(self, n_sensors: int):
        self.n_sensors = n_sensors
        self._peak = np.zeros(n_sensors)
        self._start: float | None = None

    @property
    def active(self) -> bool:
        return self._start is not None

    def feed(self, intensities: np.ndarray, t: float) -> TouchPattern | None:
        levels = np.asarray(intensities, float)
        if np.any(levels > 0):
            if self._start is None:
                self._start = t
            self._peak = np.maximum(self._peak, levels)
            return None
        if self._start is None:
            return None
        pattern = TouchPattern(self._peak.copy(), self._start, t)
        self._peak[:] = 0.0
        self._start = None
        return pattern

    def pressed_now(self) -> np.ndarray:
        return self._peak > 0


# Pressing both sides of a limb in touch-meaning provision powers it off (thesis 4.2).
LIMB_RELEASES = {
    "right arm": (("rHandpalmT", "rHandpalmB"), ("rHandtopT", "rHandtopB"),
                  ["RshoulderPitch", "RshoulderRoll", "RelbowRoll"]),
    "left arm": (("lHandpalmT", "lHandpalmB"), ("lHandtopT", "lHandtopB"),
                 ["LshoulderPitch", "LshoulderRoll", "LelbowRoll"]),
    "right leg": (("rFoottopL", "rFoottopR", "rFoottopF"), ("rFpalm28", "rFpalm30", "rFpalm32", "rFpalm34"),
                  ["RhipYaw", "RhipPitch", "RhipRoll", "RkneePitch1", "RkneePitch2", "RankleRoll", "RanklePitch"]),
    "left leg": (("lFoottopL", "lFoottopR", "lFoottopF"), ("lFpalm10", "lFpalm12", "lFpalm14", "lFpalm17"),
                 ["LhipYaw", "LhipPitch", "LhipRoll", "LkneePitch1", "LkneePitch2", "LankleRoll", "LanklePitch"]),
    "head": (("Forehead", "lCheek", "rCheek"), ("Headback",), ["neck", "neckYaw"]),
}


def limbs_held(robot: RobotModel, pressed: np.ndarray) -> list[str]:
    """The limbs whose two sides are both pressed now (a hand holding them to move them)."""
    held = []
    for limb, (side_a, side_b, _) in LIMB_RELEASES.items():
        a = [robot.sensor_index[n] for n in side_a if n in robot.sensor_index]
        b = [robot.sensor_index[n] for n in side_b if n in robot.sensor_index]
        if a and b and pressed[a].any() and pressed[b].any():
            held.append(limb)
    return held


def limb_joints(robot: RobotModel, limb: str) -> list[int]:
    return [robot.joint_index[n] for n in LIMB_RELEASES[limb][2] if n in robot.joint_index]
