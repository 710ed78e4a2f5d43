"""Rows of the benchmark table (``make bench``, benchmarks/run_all.py): one measure, ours against
the baseline run beside it in the same process, and their ratio.

A benchmark prints its rows for people; with ``--rows`` it also prints each as one line
``ROW {json}``, which run_all.py collects from three runs into min and median.
"""

from __future__ import annotations

import json
import statistics
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass

from benchmarks.timing import median_s  # noqa: F401 (benchmarks/store.py imports it from here)


@dataclass(frozen=True)
class Row:
    """``ratio`` is ``ours / baseline`` for a time (lower is better) unless the measure says
    otherwise (a speed-up, a share of the bare loop's speed): ``ratio_is`` says which."""

    measure: str
    ours: float
    baseline: float
    unit: str
    baseline_is: str
    ratio: float
    goal: str
    ratio_is: str = "ours / baseline"


def emit(row: Row, as_rows: bool) -> None:
    print(f"  {row.measure}: {row.ours:.4g} {row.unit}; {row.baseline_is} {row.baseline:.4g} {row.unit}; "
          f"{row.ratio_is} {row.ratio:.3g} (goal {row.goal})")
    if as_rows:
        print("ROW " + json.dumps(asdict(row)), flush=True)


def paired_median_s(ours: Callable[[], object], baseline: Callable[[], object], repeat: int
                    ) -> tuple[float, float]:
    """Median wall times of ``ours`` and ``baseline`` called in turns (after one warm-up call each),
    so that the machine's load falls on both alike."""
    ours(), baseline()
    mine, base = [], []
    for _ in range(repeat):
        start = time.perf_counter()
        ours()
        middle = time.perf_counter()
        baseline()
        base.append(time.perf_counter() - middle)
        mine.append(middle - start)
    return statistics.median(mine), statistics.median(base)
