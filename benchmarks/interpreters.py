"""Interpreter methods compared on every simulated teacher (issue 12), and their query speed.

    python benchmarks/interpreters.py            # 300 edits per session, 80 probes, seeds 0-5
    python benchmarks/interpreters.py --seeds 12 # the same over seeds 0-11
    python benchmarks/interpreters.py --quick    # 150 edits, 40 probes, 1 seed
    python benchmarks/interpreters.py --speed    # only the query-speed part

The sessions run through sim.runner: a local process pool (``--workers K``, default the CPU
count) or a Dask cluster (``--scheduler tcp://HOST:PORT``); every session carries its own seed,
so the figures are the same however they run.

Learning: per teacher and method (interpret.protocol): taught meanings until the probe error falls
to 50 % and 25 % of the empty interpreter's ("-" never), the final probe error (degrees), the
taught/touch ratio in the first and last third of the session, and whether ``default`` is at or
below the better of ``kernel`` and ``ridge`` at every scored session length: in touches, and at
every number of taught meanings (a method that is wrong more often is taught more per touch, so
at equal touches it has learnt from more examples).  With several seeds the counts are means over
the seeds of the sessions that got there (a count needs every seed); the worst excess is taken
per seed (the harshest reading: one unlucky session decides) and on the curves averaged over
the seeds (the expected error at each session length).

Confidence: ``default``'s confidence of every touch against the judge's verdict on its answer,
in bins (below ``NOT_SURE_BELOW`` the editor says "not sure: show me"), and the chance that an
accepted answer had a higher confidence than a refused one (AUC; 0.5 would be no better than chance).

Speed: a query at 100k examples (1-3 of 90 sensors each) with 6 sensors pressed, for ``kernel``
and ``default`` (also with the ``mirror`` option the editor passes, which also looks up the
mirror image of the query's sensors), against a dense numpy evaluation over all examples in the same run (``kernel``:
interpret.kernel.predict; ``default``: the same method with its index replaced by a full scan);
and for ``default``, a query of one face that examples pressed only together with others (item 10
of interpret.local_meaning: the answers to their other faces are taken off their changes).
"""

from __future__ import annotations

import argparse
import copy
import os
import statistics
import sys
import time
from pathlib import Path

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")  # small solves: threads only contend (30 s instead of 3 on 2 loaded cores)

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from app.cli.experiment import positive  # noqa: E402
from interpret.compared_sessions import robot_of, session, teachers  # noqa: E402
from interpret.kernel import predict  # noqa: E402
from interpret.methods import NOT_SURE_BELOW, make  # noqa: E402
from sim.runner import run_tasks  # noqa: E402

METHOD_ORDER = ("kernel", "ridge", "nadaraya-watson", "default")


def learning(spec, edits, n_probes, seeds, score_every, only=None, workers=None, scheduler=None):
    if Path(spec).exists():  # a folder or file: the same one for a worker on another machine
        spec = str(Path(spec).resolve())
    robot = robot_of(spec)
    skipped: dict[str, str] = {}
    names = list(teachers(robot, 0, skipped))
    for name, why in skipped.items():
        print(f"(no {name} teacher: {why})")
    if only:
        names = [n for n in names if n in only]
    print(f"{robot.name}: {edits} edits per session, {n_probes} probes scored every {score_every} edits, "
          f"seeds {list(seeds)}")
    print(f"{'teacher':11s} {'method':16s} {'empty':>6s} {'to 50%':>7s} {'to 25%':>7s} {'final':>6s} "
          f"{'first':>6s} {'last':>6s}")
    tasks = [(spec, name, seed, method, edits, n_probes, score_every)
             for name in names for seed in seeds for method in METHOD_ORDER]
    results = dict(zip(tasks, run_tasks(session, tasks, workers=workers, scheduler=scheduler), strict=True))
    verdicts = []
    calibration = []  # (confidence, accepted) of every touch answered by default
    for name in names:
        curves = {m: [] for m in METHOD_ORDER}
        for seed in seeds:
            for method in METHOD_ORDER:
                curve, touches = results[(spec, name, seed, method, edits, n_probes, score_every)]
                curves[method].append(curve)
                calibration.extend(touches)
        reach = {}
        for method in METHOD_ORDER:
            cs = curves[method]
            reach[method] = [_mean_count([c.taught_to_reach(f) for c in cs]) for f in (0.5, 0.25)]
            final = np.mean([c.error_deg[-1] for c in cs])
            print(f"{name:11s} {method:16s} {np.mean([c.empty_error_deg for c in cs]):6.1f} "
                  f"{_count(reach[method][0]):>7s} {_count(reach[method][1]):>7s} {final:6.2f} "
                  f"{np.mean([c.taught_ratio(0) for c in cs]):6.2f} {np.mean([c.taught_ratio(2) for c in cs]):6.2f}")
        margin = _worst_margin(curves)
        fewer = _fewer(reach["default"][0], reach["kernel"][0])
        verdicts.append((name, fewer, margin, _worst_margin_of_means(curves), _worst_margin_at_equal_teaching(curves)))
    print("\ndefault vs kernel (taught meanings to reach 50 %) and vs min(kernel, ridge) at every session length"
          "\n(in touches, per seed and of the seeds' mean curves; and, last column, at every number of taught"
          " meanings):")
    for name, fewer, margin, of_means, equal in verdicts:
        print(f"  {name:11s} {fewer:>32s}; worst excess over the better of kernel and ridge {margin:+.2f} deg,"
              f" of the mean curves {of_means:+.2f} deg; at equal teaching {equal:+.2f} deg")
    confidence = np.array([c for c, _ in calibration])
    accepted = np.array([ok for _, ok in calibration], dtype=bool)
    print("\ndefault's confidence against the judges' verdicts, all teachers:")
    for low, high in ((0.0, NOT_SURE_BELOW), (NOT_SURE_BELOW, 0.25), (0.25, 0.5), (0.5, 0.75), (0.75, 1.01)):
        inside = (confidence >= low) & (confidence < high)
        if inside.any():
            print(f"  confidence {low:.2f}-{min(high, 1):.2f}: {inside.sum():5d} touches, "
                  f"{accepted[inside].mean():.0%} accepted")
    if accepted.any() and not accepted.all():
        print(f"  chance that an accepted answer had a higher confidence than a refused one (AUC): "
              f"{_ranking_score(confidence, accepted):.3f}")


def _ranking_score(scores: np.ndarray, positive: np.ndarray) -> float:
    """The probability that a random positive scores above a random negative, ties counting half
    (the area under the ROC curve, by the Mann-Whitney rank sum)."""
    _, inverse, counts = np.unique(scores, return_inverse=True, return_counts=True)
    mid_ranks = np.cumsum(counts) - (counts - 1) / 2  # the mean rank of each tied group (from 1)
    n_pos, n_neg = int(positive.sum()), int((~positive).sum())
    return float((mid_ranks[inverse][positive].sum() - n_pos * (n_pos + 1) / 2) / (n_pos * n_neg))


def _mean_count(counts):
    return None if any(c is None for c in counts) else float(np.mean(counts))


def _count(value):
    return "-" if value is None else f"{value:.0f}"


def _fewer(ours, kernel):
    if ours is None:
        return "default never reaches 50 %"
    if kernel is None:
        return f"default {ours:.0f}, kernel never"
    return f"default {ours:.0f} vs kernel {kernel:.0f} ({100 * (1 - ours / kernel):.0f} % fewer)"


def _worst_margin(curves):
    """Largest (default - min(kernel, ridge)) probe error over the scored lengths and the seeds."""
    worst = -np.inf
    for seed_index in range(len(curves["default"])):
        ours = np.array(curves["default"][seed_index].error_deg)
        best = np.minimum(curves["kernel"][seed_index].error_deg, curves["ridge"][seed_index].error_deg)
        n = min(len(ours), len(best))
        worst = max(worst, float(np.max(ours[1:n] - best[1:n])))  # the empty start is a tie
    return worst


def _worst_margin_of_means(curves):
    """Largest (default - min(kernel, ridge)) over the scored lengths of the curves averaged over
    the seeds: kernel and ridge each averaged first, as the better method, not the better session."""
    methods = ("default", "kernel", "ridge")
    n = min(len(c.error_deg) for method in methods for c in curves[method])
    mean = {method: np.mean([c.error_deg[:n] for c in curves[method]], axis=0) for method in methods}
    return float(np.max(mean["default"][1:] - np.minimum(mean["kernel"], mean["ridge"])[1:]))


def _worst_margin_at_equal_teaching(curves):
    """Largest (default - min(kernel, ridge)) probe error, each of default's scores against the
    others' errors at the same number of taught meanings (interpolated linearly between their
    scores): a method whose answers are wrong more often is taught more per touch, so at equal
    touches it has had more examples.  The worst over the seeds; numbers of taught meanings the
    other methods never reached are left out."""
    worst = -np.inf
    for seed_index, ours in enumerate(curves["default"]):
        for taught, error in zip(ours.taught[1:], ours.error_deg[1:], strict=True):
            others = [_error_at_taught(curves[method][seed_index], taught) for method in ("kernel", "ridge")]
            others = [e for e in others if e is not None]
            if others:
                worst = max(worst, error - min(others))
    return worst


def _error_at_taught(curve, taught):
    """The probe error of ``curve`` when it had taught ``taught`` meanings (linear between its
    scores; the last score of a number scored several times), None beyond its session."""
    counts, last = np.unique(np.array(curve.taught)[::-1], return_index=True)
    errors = np.array(curve.error_deg)[::-1][last]
    return float(np.interp(taught, counts, errors)) if taught <= counts[-1] else None


def speed(count=100_000, n_sensors=90, n_joints=22, pressed=6, repeats=200):
    rng = np.random.default_rng(0)
    touches = np.zeros((count, n_sensors))
    for row in range(count):
        chosen = rng.choice(n_sensors, size=int(rng.integers(1, 4)), replace=False)
        touches[row, chosen] = rng.uniform(0.1, 1.0, len(chosen))
    contexts = rng.normal(size=(count, n_joints + 2))
    deltas = rng.normal(scale=0.1, size=(count, n_joints))
    query = np.zeros(n_sensors)
    query[rng.choice(n_sensors, size=pressed, replace=False)] = rng.uniform(0.2, 1.0, pressed)
    context = contexts[0]
    # left-right pairs of sensors and of joints, as the editor passes for a symmetric robot
    mirror = (np.arange(n_sensors).reshape(-1, 2)[:, ::-1].ravel(), np.arange(n_joints).reshape(-1, 2)[:, ::-1].ravel(),
              -np.ones(n_joints))
    # a face pressed only together with others, never alone: answered by what those examples leave
    paired = touches.copy()
    alone = (paired[:, 0] > 0) & ((paired > 0).sum(axis=1) == 1)
    paired[alone, 1] = 0.5
    lone = np.zeros(n_sensors)
    lone[0] = 0.6
    print(f"\nquery speed: {count:,} examples, {pressed} sensors pressed (median of {repeats})")
    for label, method, options, examples, touch in (
            ("kernel", "kernel", {}, touches, query), ("default", "default", {}, touches, query),
            ("default (mirror)", "default", {"mirror": mirror}, touches, query),
            ("default (paired face)", "default", {}, paired, lone)):
        interpreter = make(method, n_sensors, n_joints, **options)
        start = time.perf_counter()
        interpreter.teach_many(examples, contexts, deltas)
        load_s = time.perf_counter() - start
        ours_ms, answer = _median_ms(lambda i=interpreter, t=touch: i.interpret(t, context), repeats)
        dense = _dense(method, interpreter, examples, contexts, deltas)
        dense_ms, expected = _median_ms(lambda d=dense, t=touch: d(t, context), max(5, repeats // 20))
        assert np.allclose(answer, expected), f"{label}: the fast and the dense answers disagree"
        print(f"  {label:21s} {ours_ms:.3f} ms per query; dense numpy {dense_ms:.2f} ms; "
              f"ratio {dense_ms / ours_ms:.0f}x; teach_many of {count:,} examples {load_s:.2f} s")


def _dense(method, interpreter, touches, contexts, deltas):
    """The same answer with whole-array numpy over every example, no index: for ``kernel`` the
    formula of interpret.kernel; for ``default`` its candidate examples (for the query and its
    mirror image) found by a full scan."""
    if method == "kernel":
        scale = interpreter.spread()
        return lambda q, c: predict(q, c / scale, touches, contexts / scale, deltas)
    pressed = interpreter._store.touches > 0
    dense = copy.copy(interpreter)
    dense._store = copy.copy(interpreter._store)

    def scanned(sensors, ordered=True):  # the examples pressing only ``sensors``, by a full scan (rising)
        allowed = np.zeros(pressed.shape[1], bool)
        allowed[sensors] = True
        return np.flatnonzero(~np.any(pressed & ~allowed, axis=1))

    dense._store._candidates = scanned
    return dense.interpret


def _median_ms(call, repeats):
    answer = call()
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        call()
        samples.append(time.perf_counter() - start)
    return 1000 * statistics.median(samples), answer


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="150 edits, 40 probes, one seed")
    parser.add_argument("--speed", action="store_true", help="only the query-speed part")
    parser.add_argument("--teachers", nargs="*", help="only these teachers")
    parser.add_argument("--seeds", type=positive(int, "whole number of seeds"), default=6,
                        help="seeds 0 .. N-1 (default 6: the expected error at a session length is a mean over "
                             "sessions, and one session's error jumps with what it happened to be taught)")
    parser.add_argument("--robot", default="vision4g")
    parser.add_argument("--workers", type=positive(int, "whole number of worker processes"), metavar="K",
                        help="local worker processes for the sessions (default: the CPU count; 1 runs them here)")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run the sessions on this Dask cluster")
    args = parser.parse_args()
    if not args.speed:
        if args.quick:
            learning(args.robot, 150, 40, [0], 10, args.teachers, args.workers, args.scheduler)
        else:
            learning(args.robot, 300, 80, list(range(args.seeds)), 10, args.teachers, args.workers, args.scheduler)
    speed()


if __name__ == "__main__":
    main()
