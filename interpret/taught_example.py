"""A taught meaning (``Example``: a touch in a context means this posture change), the bound
on what a posture or context can hold, and the error a meaning database or meaning file reports.

The store (``interpret.store``) keeps examples and the import/export files
(``interpret.meaning_files``) read and write them; both build on this module and neither on the
other's internals.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from robot.errors import InputError

MAGNITUDE_LIMIT = 100.0  # rad (and m/s): no angle, posture change or speed of a small humanoid comes near


class MeaningStoreError(InputError):
    """A meaning database that cannot be used (damaged, newer, locked, read-only, full, or a bad import file)."""


@dataclass(frozen=True)
class Example:
    """One taught meaning: a touch in a context means this posture change."""

    touch: np.ndarray
    context: np.ndarray
    delta: np.ndarray
    robot: str = ""
    motion: str = ""
    keyframe_time_s: float | None = None
    created: float = field(default_factory=time.time)
    id: int | None = None

    def __post_init__(self) -> None:
        for name in ("touch", "context", "delta"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.ndim != 1 or not np.all(np.isfinite(value)):
                raise ValueError(f"example.{name}: expected a 1-D array of finite numbers")
            problem = magnitude_problem(value) if name != "touch" else None
            if problem:
                raise ValueError(f"example.{name}: {problem}")
            object.__setattr__(self, name, value)


def magnitude_problem(values: np.ndarray) -> str | None:
    """What is wrong with a context or posture change whose values reach beyond
    ``MAGNITUDE_LIMIT`` (damage, not a posture), or None."""
    largest = float(np.max(np.abs(values), initial=0.0))
    if largest <= MAGNITUDE_LIMIT:
        return None
    return f"expected angles in radians (and speeds in m/s) within ±{MAGNITUDE_LIMIT:g}, found {largest:.3g}"


def meanings(count: int) -> str:
    """"1 meaning", "2 meanings"."""
    return f"{count} meaning{'' if count == 1 else 's'}"
