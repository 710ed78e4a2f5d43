"""What teaching by touch costs a user in actions against sliders, per simulated teacher and
method (issue 29).

    python benchmarks/actions.py                 # 300 edits, 40 probes, seeds 0-2
    python benchmarks/actions.py --seeds 6       # seeds 0-5
    python benchmarks/actions.py --quick         # 150 edits, 20 probes, seed 0
    python benchmarks/actions.py --teachers cases loose --methods default default+picks

Sessions (interpret.action_sessions) run through sim.runner, as benchmarks/interpreters.py's do
(``--workers K``, ``--scheduler tcp://HOST:PORT``), each carrying its seed.  Per teacher and
method: actions by touch over actions by sliders for the same edits after 150 and 300 touches
(touches, pedal taps for alternatives, pedal presses and one slider drag per joint shown while
teaching, against one drag per joint each edit changed), taught meanings per touch in the last
third (and the share of those answered by a picked alternative), taught meanings until the probe
error halves ("-": never), and the final probe error (degrees).  ``default+picks`` is ``default``
with the user looking at its ranked alternatives, as many as the editor offers
(``app.core.teaching.ALTERNATIVES``), before the sliders; ``perfect`` answers every touch with
what the teacher means: the fewest actions by touch the teacher's habits allow, whatever the
interpreter.  Means over the seeds.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from app.cli.experiment import positive  # noqa: E402
from app.core.teaching import ALTERNATIVES  # noqa: E402
from interpret.compared_sessions import action_session, robot_of, teachers  # noqa: E402
from sim.runner import run_tasks  # noqa: E402

METHODS = ("kernel", "ridge", "nadaraya-watson", "default", "default+picks", "perfect")
LENGTHS = (150, 300)


def _task(spec, name, seed, label, edits, n_probes) -> tuple:
    """interpret.compared_sessions.action_session's task for method ``label`` (scored every 10 touches)."""
    method, picks = ("default", ALTERNATIVES) if label == "default+picks" else (label, 0)
    return spec, name, seed, method, edits, n_probes, 10, picks


def actions(spec, edits, n_probes, seeds, only=None, methods=METHODS, workers=None, scheduler=None) -> None:
    if Path(spec).exists():
        spec = str(Path(spec).resolve())
    robot = robot_of(spec)
    names = [n for n in teachers(robot, 0) if not only or n in only]
    lengths = [n for n in LENGTHS if n <= edits] or [edits]
    print(f"{robot.name}: {edits} edits per session, {n_probes} probes, seeds {list(seeds)}")
    tasks = [_task(spec, name, seed, label, edits, n_probes) for name in names for label in methods for seed in seeds]
    curves = dict(zip(tasks, run_tasks(action_session, tasks, workers=workers, scheduler=scheduler), strict=True))
    header = " ".join(f"{'@' + str(n):>6s}" for n in lengths)
    print(f"{'teacher':12s} {'method':16s} {header} {'taught':>7s} {'picked':>7s} {'to 50%':>7s} {'final':>6s}")
    summary: dict[str, list[float]] = {label: [] for label in methods}
    last_third: dict[str, list[float]] = {label: [] for label in methods}
    for name in names:
        for label in methods:
            cs = [curves[_task(spec, name, seed, label, edits, n_probes)] for seed in seeds]
            ratios = [float(np.mean([c.action_ratio(n) for c in cs])) for n in lengths]
            taught = float(np.mean([c.taught_ratio(2) for c in cs]))
            summary[label].append(ratios[-1])
            last_third[label].append(taught)
            reach = [c.taught_to_reach(0.5) for c in cs]
            to_half = "-" if any(r is None for r in reach) else f"{np.mean(reach):.0f}"
            print(f"{name:12s} {label:16s} " + " ".join(f"{r:6.2f}" for r in ratios)
                  + f" {taught:7.2f} {np.mean([c.picked_ratio(2) for c in cs]):7.2f}"
                  f" {to_half:>7s} {np.mean([c.error_deg[-1] for c in cs]):6.2f}")
    print(f"\nactions by touch / by sliders after {lengths[-1]} edits, over the teachers:")
    for label, values in summary.items():
        print(f"  {label:16s} mean {np.mean(values):.2f}, worst {np.max(values):.2f} "
              f"({names[int(np.argmax(values))]}); taught per touch in the last third: worst "
              f"{np.max(last_third[label]):.2f} ({names[int(np.argmax(last_third[label]))]})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="150 edits, 20 probes, seed 0")
    parser.add_argument("--teachers", nargs="*", help="only these teachers")
    parser.add_argument("--methods", nargs="*", choices=METHODS, default=list(METHODS))
    parser.add_argument("--seeds", type=positive(int, "whole number of seeds"), default=3, help="seeds 0 .. N-1")
    parser.add_argument("--robot", default="vision4g")
    parser.add_argument("--workers", type=positive(int, "whole number of worker processes"), metavar="K")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT")
    args = parser.parse_args()
    if args.quick:
        actions(args.robot, 150, 20, [0], args.teachers, args.methods, args.workers, args.scheduler)
    else:
        actions(args.robot, 300, 40, list(range(args.seeds)), args.teachers, args.methods, args.workers,
                args.scheduler)


if __name__ == "__main__":
    main()
