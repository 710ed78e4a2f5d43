"""What the benchmarks share: the median wall time of a call, after one warm-up call."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable


def median_s(call: Callable[[], object], repeat: int) -> tuple[float, object]:
    """(median wall time in s of ``repeat`` calls after one warm-up call, the last result)."""
    result = call()
    samples = []
    for _ in range(repeat):
        start = time.perf_counter()
        result = call()
        samples.append(time.perf_counter() - start)
    return statistics.median(samples), result


def median_ms(fn: Callable[[], object], repeat: int = 30) -> float:
    return 1000 * median_s(fn, repeat)[0]
