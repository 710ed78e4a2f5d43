"""Query latency of the interpreters at E = 1k, 10k, 100k examples of neony (its skin's sensors
and joints), with 2 and 6 sensors pressed: ``kernel`` (the thesis kernel, indexed) and
``default`` with the robot's options on (mirror images, opposite faces, the joints each face
moves, the push response), as the editor runs it.

Baseline, in the same process: the kernel evaluated densely with numpy over every example, with
everything that does not depend on the query computed once beforehand (the pressed masks, the
logs of the examples' intensities and their sums, the scaled contexts and their squared norms), so
a query costs two matrix-vector products over the examples and a few whole-array operations: the
strongest plain evaluation of the same examples.  Its answer is checked against ``kernel``'s.
Each figure is the median of calls of ours and of the baseline in turns, both on one core (BLAS
limited to one thread: on this shared 2-core machine a threaded matrix product waits for a core).
Goal (issue 34): ``default`` at 100k examples, 6 pressed: <= 2 ms (aim 0.5).

    .venv/bin/python benchmarks/interpreter.py [--rows] [--quick]
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")  # before numpy loads its BLAS

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.rows import Row, emit, paired_median_s  # noqa: E402
from interpret.methods import make  # noqa: E402
from interpret.robot_options import robot_options  # noqa: E402
from robot.model import load_robot  # noqa: E402


class DenseKernel:
    """The kernel over every example with numpy, the query-independent parts precomputed."""

    def __init__(self, touches: np.ndarray, contexts: np.ndarray, deltas: np.ndarray, spread: np.ndarray):
        self.pressed = np.ascontiguousarray((touches > 0).T, dtype=float)  # (n, E): the faster layout
        self.log_sums = np.log(np.where(touches > 0, touches, 1.0)).sum(axis=1)  # log prod of each example's presses
        self.spread2 = spread * spread
        self.contexts = contexts  # c_i . c* / s^2 needs the raw contexts against the scaled query
        self.norms = np.sum(contexts * contexts / self.spread2, axis=1)  # |c_i / s|^2
        self.deltas = deltas

    def interpret(self, touch: np.ndarray, context: np.ndarray) -> np.ndarray:
        on = touch > 0
        columns = np.stack([~on, np.log(np.where(on, touch, 1.0)), touch * touch], axis=1)  # (n, 3)
        outside, log_query, shared = columns.T @ self.pressed
        scaled = context / self.spread2
        distance2 = self.norms - 2 * (self.contexts @ scaled) + context @ scaled + (touch @ touch - shared)
        weights = np.exp(log_query - self.log_sums) / (1 + np.sqrt(np.maximum(distance2, 0.0)))
        return np.where(outside == 0, weights, 0.0) @ self.deltas


def dataset(count: int, n: int, n_context: int, m: int, rng: np.random.Generator):
    touches = np.zeros((count, n))
    for row in range(count):
        pressed = rng.choice(n, size=int(rng.integers(1, 4)), replace=False)
        touches[row, pressed] = rng.uniform(0.1, 1.0, len(pressed))
    return touches, rng.normal(scale=0.3, size=(count, n_context)), rng.normal(scale=0.1, size=(count, m))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--rows", action="store_true", help="also print each row as ROW {json} (run_all.py)")
    parser.add_argument("--quick", action="store_true", help="1k and 10k examples, fewer repeats")
    args = parser.parse_args()
    counts, repeat = ((1_000, 10_000), 30) if args.quick else ((1_000, 10_000, 100_000), 100)
    robot = load_robot("neony")
    options = robot_options(robot)
    n, m = robot.n_sensors, robot.n_joints
    rng = np.random.default_rng(0)
    print(f"neony: {n} sensors, {m} joints; load average {os.getloadavg()[0]:.1f}")
    for count in counts:
        kernel = make("kernel", n, m)
        default = make("default", n, m, **options)
        touches, contexts, deltas = dataset(count, n, kernel.n_context, m, rng)
        kernel.teach_many(touches, contexts, deltas)
        default.teach_many(touches, contexts, deltas)
        dense = DenseKernel(touches, contexts, deltas, kernel.spread())
        for pressed in (2, 6):
            query = np.zeros(n)
            query[rng.choice(n, size=pressed, replace=False)] = rng.uniform(0.2, 1.0, pressed)
            context = contexts[int(rng.integers(count))] + rng.normal(scale=0.05, size=kernel.n_context)
            assert np.allclose(kernel.interpret(query, context), dense.interpret(query, context)), \
                "the indexed and the dense kernel disagree"
            for name, interpreter in (("kernel", kernel), ("default", default)):
                ours_s, dense_s = paired_median_s(lambda i=interpreter, q=query, c=context: i.interpret(q, c),
                                                  lambda d=dense, q=query, c=context: d.interpret(q, c), repeat)
                goal = "<= 2 ms (aim 0.5)" if (name, count, pressed) == ("default", 100_000, 6) else "-"
                emit(Row(f"interpreter: {name} query, {count // 1000}k examples, {pressed} pressed (neony"
                         f"{', robot options' if name == 'default' else ''})", 1000 * ours_s, 1000 * dense_s, "ms",
                         "dense numpy kernel, fixed parts precomputed", ours_s / dense_s, goal), args.rows)


if __name__ == "__main__":
    main()
