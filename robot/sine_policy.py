"""A policy that moves joints by sine waves around a base posture (the thesis's ``Y SS`` policy).
Qt-free; a Policy (robot/policy.py) like KeyframeMotion, so the same playback drives it."""

from __future__ import annotations

import math

import numpy as np


class SinePolicy:
    """posture(t) = base + amplitude * sin(2 pi frequency t + phase), per joint (rad, Hz, rad).

    It loops; ``duration_s`` is the period of the slowest moving joint (1 s when none moves)."""

    loop = True

    def __init__(self, joint_names: list[str], base: np.ndarray):
        self.joint_names = list(joint_names)
        n = len(self.joint_names)
        self.base = np.asarray(base, float).copy()
        if self.base.shape != (n,) or not np.all(np.isfinite(self.base)):
            raise ValueError(f"base: expected {n} finite angles (rad)")
        self.amplitude_rad = np.zeros(n)
        self.frequency_hz = np.zeros(n)
        self.phase_rad = np.zeros(n)
        self.speed = 1.0

    def set_wave(self, joint: int, amplitude_rad: float, frequency_hz: float, phase_rad: float = 0.0) -> None:
        values = (float(amplitude_rad), float(frequency_hz), float(phase_rad))
        if not all(math.isfinite(v) for v in values):
            raise ValueError("sine: expected finite amplitude (rad), frequency (Hz) and phase (rad)")
        if not 0 <= values[1] <= 20:
            raise ValueError(f"sine: expected a frequency from 0 to 20 Hz, found {values[1]:g}")
        chosen = slice(None) if joint < 0 else joint
        self.amplitude_rad[chosen], self.frequency_hz[chosen], self.phase_rad[chosen] = values

    @property
    def duration_s(self) -> float:
        moving = self.frequency_hz[(self.frequency_hz > 0) & (self.amplitude_rad != 0)]
        return 1.0 / float(moving.min()) if moving.size else 1.0

    def sample(self, t: float) -> np.ndarray:
        return self.base + self.amplitude_rad * np.sin(2 * math.pi * self.frequency_hz * t + self.phase_rad)

    def playback_time(self, elapsed_s: float) -> float:
        return (elapsed_s * self.speed) % self.duration_s
