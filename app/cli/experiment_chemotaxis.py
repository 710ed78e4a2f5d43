"""``main.py experiment chemotaxis``: the humanoid chemotaxis experiment of thesis 6.2.7 (the
crawl open loop and with chemotaxis v1 / v2, on the flat floor and the rough tiles), printing one
JSON line per configuration or a table, with the thesis's distances beside ours.  No Qt.

``--k 0-9`` (and a list of ``--eta`` values) gives the thesis's sweep over the motion subsampling
``T_q = 2^k * 3 ms`` and the noise (its Figs. 6.25 and 6.26: ``eta = 0.01 / 2^h``, h = 0..8).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from app.cli.experiment import positive, simulated_seconds
from robot.errors import InputError

DEFAULT_MOTION = Path(__file__).resolve().parents[2] / "resources" / "motions" / "crawl.json"
DEFAULT_ROBOT = "vision4g"
THESIS_RUNS = 50
THESIS_DURATION_S = 300.0


def _whole_numbers(text: str) -> list[int]:
    """``6``, ``4,6,8`` or ``0-9``."""
    values: list[int] = []
    try:
        for item in text.split(","):
            first, dash, last = item.strip().partition("-")
            values += list(range(int(first), int(last) + 1)) if dash else [int(first)]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected whole numbers such as 6, 4,6,8 or 0-9, found {text!r}") from None
    if not values or any(not 0 <= v <= 16 for v in values):
        raise argparse.ArgumentTypeError(f"expected values of k in 0..16 (T_q = 2^k * 3 ms), found {text!r}")
    return values


def _etas(text: str) -> list[float]:
    try:
        values = [float(item) for item in text.split(",")]
    except ValueError:
        values = []
    if not values or any(not (v >= 0 and v < float("inf")) for v in values):
        raise argparse.ArgumentTypeError(f"expected noise levels >= 0 such as 0.005 or 0.01,0.005, found {text!r}")
    return values


def add_parser(sub: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    parser = sub.add_parser(
        "chemotaxis", parents=[common], help="chemotaxis playback of a motion vs open loop (thesis 6.2.7)",
        description="Play a motion open loop and with the chemotaxis player (v1: Eq. 6.1, v2: Eqs. 6.2-6.6) "
                    "on each environment, --runs seeded runs of --duration seconds each, and print the "
                    "average distance travelled beside the thesis's (5 minutes, 50 runs: open loop 5.40 m "
                    "flat / 1.16 m rough, v2 with k=6, eta=0.005: 3.76 m / 2.07 m).")
    parser.add_argument("--version", choices=["1", "2", "both"], default="both",
                        help="chemotaxis rule(s) to run (default %(default)s)")
    parser.add_argument("--motion", default=str(DEFAULT_MOTION), help="reference motion (default: the crawl)")
    parser.add_argument("--robot", default=DEFAULT_ROBOT, help="bundled robot name or path (default %(default)s)")
    parser.add_argument("--env", default="flat,rough",
                        help="comma-separated environments (default %(default)s): flat, friction:F, mass:M, "
                             "slope:DEG, rough (new tiles for each run: seed + run) or rough:SEED")
    parser.add_argument("--runs", type=positive(int, "whole number"), default=THESIS_RUNS,
                        help="runs per configuration (default %(default)s, as the thesis)")
    parser.add_argument("--duration", type=simulated_seconds,
                        default=THESIS_DURATION_S,
                        help="seconds per run after settling (default %(default)s, as the thesis)")
    parser.add_argument("--k", type=_whole_numbers, default=[6], metavar="K",
                        help="motion subsampling T_q = 2^K * 3 ms; a list (4,6,8) or range (0-9) sweeps it "
                             "(default 6)")
    parser.add_argument("--eta", type=_etas, default=[0.005], metavar="E",
                        help="noise level: v2's eta (fixed, as the thesis's humanoid runs) and v1's beta "
                             "(alpha = 3 beta); a list sweeps it (default 0.005)")
    parser.add_argument("--offset-range", type=positive(float), default=0.1, metavar="RAD",
                        help="the player's command space: offsets of the motion's targets within ±RAD "
                             "(default %(default)s; the thesis does not say, see sim/chemotaxis.py)")
    parser.add_argument("--adapt-eta", action="store_true",
                        help="v2 adapts eta from --eta by the variance rule (Eqs. 6.3-6.6) instead of fixing it")
    parser.set_defaults(func=run_chemotaxis)


def run_chemotaxis(args: argparse.Namespace) -> int:
    from sim.chemotaxis_experiment import ROUGH_PER_RUN, configurations, summarise, tasks_for
    from sim.environment import parse_environment
    from sim.rollouts import rollout_task
    from sim.runner import RunnerError, run_tasks

    envs = [item.strip() for item in args.env.split(",") if item.strip()]
    if not envs:
        raise InputError(None, "--env", f"expected at least one environment, found {args.env!r}")
    for env in envs:
        if env != ROUGH_PER_RUN:
            parse_environment(env)  # a bad item is an InputError naming it
    motion = Path(args.motion)
    if not motion.is_file():
        raise InputError(motion, "--motion", "expected a motion file, found none there")
    versions = [1, 2] if args.version == "both" else [int(args.version)]
    configs = configurations(envs, versions, args.k, args.eta, args.adapt_eta, args.offset_range)
    tasks = tasks_for(configs, args.robot, str(motion), args.runs, args.duration, args.seed)
    show_progress = not args.json and sys.stderr.isatty()

    def progress(done: int, total: int) -> None:
        if show_progress:
            sys.stderr.write(f"\r{done}/{total} runs")
            sys.stderr.flush()

    try:
        results = run_tasks(rollout_task, tasks, workers=args.workers, scheduler=args.scheduler,
                            progress=progress)
    except RunnerError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    if show_progress:
        sys.stderr.write("\n")
    rows = summarise(configs, results, args.runs, args.duration, thesis_motion=motion.stem == "crawl")
    if args.json:
        for row in rows:
            print(json.dumps(row))
    else:
        print_table(rows, motion.name)
    return 0


def _number(value, digits: int = 2) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def print_table(rows: list[dict], motion_name: str) -> None:
    first = rows[0]
    print(f"{motion_name}: {first['runs']} runs of {first['duration_s']:g} s per configuration "
          f"(thesis: 50 runs of 300 s)")
    header = (f"{'env':<14} {'player':<9} {'k':>2} {'T_q ms':>7} {'eta':>8} {'distance m':>15} "
              f"{'forward m':>9} {'falls':>5} {'/open':>6} {'thesis m':>8} {'/open':>6}")
    print(header)
    print("-" * len(header))
    for row in rows:
        spread = f"{row['mean_distance_m']:.2f} ± {row['std_distance_m']:.2f}"
        eta = "-" if row["eta"] is None else f"{row['eta']:g}{'*' if row['adapt_eta'] else ''}"
        print(f"{row['env']:<14} {row['player']:<9} {'-' if row['k'] is None else row['k']:>2} "
              f"{_number(row['t_q_ms'], 0):>7} {eta:>8} {spread:>15} {row['mean_forward_m']:>9.2f} "
              f"{row['falls']:>5} {_number(row['ratio_to_open_loop']):>6} {_number(row['thesis_distance_m']):>8} "
              f"{_number(row['thesis_ratio_to_open_loop']):>6}")
    if any(row["adapt_eta"] for row in rows):
        print("* eta adapted by the variance rule from this value")
