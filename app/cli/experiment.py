"""``main.py experiment NAME ...``: the thesis's experiments, each in a module of its own that
registers its subcommand here.  No Qt.

An experiment module has ``add_parser(sub, common)``, which adds its subcommand to ``sub`` with
``parents=[common]`` (the options every experiment shares: ``--workers``, ``--scheduler``,
``--seed``, ``--json``) and sets ``func`` to the function that runs it and returns the exit status.
Its rollouts go through ``sim.runner.run_tasks(fn, tasks, workers=args.workers,
scheduler=args.scheduler)``.  Modules are imported when the parser is built, so they import
MuJoCo and the simulation inside ``func``, not at module level.
"""

from __future__ import annotations

import argparse
import importlib
import math

# one line per experiment module
EXPERIMENT_MODULES: list[str] = [
    "app.cli.experiment_cpg",
    "app.cli.experiment_robust",
    "app.cli.experiment_chemotaxis",
    "app.cli.experiment_thesis",
]


MAX_SIMULATED_S = 3600.0  # a run's control ticks are laid out in memory beforehand: an hour is 360k of them


def positive(kind: type = float, what: str = "number", most: float = math.inf, least: float = 0.0):
    """An argparse type: a finite ``kind`` (int or float) above 0 (at least ``least``, when given) and
    at most ``most``, or a message naming ``what`` was expected."""
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            value = 0
        if not (value > 0 and value >= least and math.isfinite(value) and value <= most):
            limit = (f" from {least:g}" if least > 0 else "") + (f" up to {most:g}" if math.isfinite(most) else "")
            raise argparse.ArgumentTypeError(f"expected a positive {what}{limit}, found {text[:40]!r}")
        return value
    return parse


MIN_SIMULATED_S = 0.01  # one control tick (sim.run.CONTROL_PERIOD_S): a shorter run has none, and fails
simulated_seconds = positive(float, "number of seconds", MAX_SIMULATED_S, MIN_SIMULATED_S)  # a run's length
MAX_WORKERS = 1024  # local worker processes, each started at once: beyond any machine's CPU count


def seed(text: str) -> int:
    """An argparse type: a random seed, a whole number from 0 (numpy's generators take no negative seed)."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number from 0 up, found {text[:40]!r}")
    return value


def common_options() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--workers", type=positive(int, "whole number of worker processes", MAX_WORKERS), metavar="K",
                        help="local worker processes for the rollouts (default: the CPU count; 1 runs them here)")
    common.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                        help="run the rollouts on this Dask cluster instead (see README, Experiments)")
    common.add_argument("--seed", type=seed, default=0, help="random seed (default %(default)s): the same seed "
                                                            "gives the same results however the rollouts run")
    common.add_argument("--json", action="store_true", help="print JSON lines instead of a table")
    return common


def add_experiment_parser(sub: argparse._SubParsersAction) -> None:
    experiment = sub.add_parser("experiment", help="run one of the thesis's experiments (many rollouts)",
                                description="Run one of the thesis's experiments; the rollouts run on a local "
                                            "process pool or, with --scheduler, on a Dask cluster.")
    names = experiment.add_subparsers(dest="experiment", metavar="NAME", required=True)
    common = common_options()
    for module in EXPERIMENT_MODULES:
        importlib.import_module(module).add_parser(names, common)


def cmd_experiment(args: argparse.Namespace) -> int:
    return args.func(args)
