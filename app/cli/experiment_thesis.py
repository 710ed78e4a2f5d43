"""``main.py experiment thesis [--quick] [--only PART,...] [--out FILE]``: the thesis's chapter-6
experiments run as the thesis ran them, and ``docs/thesis-results.md`` written with every number
of its figures and tables beside ours.  No Qt; the simulated runs of every part go through
``sim.runner.run_tasks`` on one pool (``--workers``, ``--scheduler``), the numpy models run here.

Parts: ``robust`` (6.1.4, ``sim.thesis_robust``), ``chemotaxis`` (6.2.7 at the 3 ms tick,
``sim.chemotaxis_thesis``), ``particles`` (6.2.2-6.2.7, ``sim.particles``), ``wheeled`` (6.2.3,
6.2.6, ``sim.wheeled``), ``cpg`` (5.5: the GA as the thesis ran it and the simulated touch user,
with and without a price on wobbling, every trial through the collision prevention of 5.4),
``table3_1`` (3.4.1: ``main.py analyze`` on the sample sessions in which each simulated teacher
made three motions, ``resources/sessions/three-motions/``).
``--quick`` runs each at a small size (minutes on 2 cores);
``--tiny`` smaller still (for the test).  The report says which size made it.
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
import time
from pathlib import Path

from robot.errors import InputError
from robot.formats.atomic import write_atomic

PARTS = ("robust", "chemotaxis", "particles", "wheeled", "cpg", "table3_1")
ROOT = Path(__file__).resolve().parents[2]
DEFAULT_OUT = ROOT / "docs" / "thesis-results.md"
CRAWL = ROOT / "resources" / "motions" / "crawl.json"
CPG_CRAWL = ROOT / "resources" / "motions" / "crawl.cpg.json"

SIZE_NAMES = ("full", "medium", "quick", "tiny")
SIZES = {  # per part, per size
    "robust": {
        "full": {"graph_runs": 100, "graph_duration_s": 20.0, "runs": 10, "duration_s": 240.0, "noisy_runs": 30},
        "medium": {"graph_runs": 20, "graph_duration_s": 20.0, "runs": 4, "duration_s": 60.0, "noisy_runs": 6},
        "quick": {"graph_runs": 4, "graph_duration_s": 10.0, "runs": 2, "duration_s": 20.0, "noisy_runs": 2},
        "tiny": {"graph_runs": 2, "graph_duration_s": 4.0, "runs": 1, "duration_s": 9.0, "noisy_runs": 1}},
    "chemotaxis": {
        "full": {"runs": 50, "duration_s": 300.0, "ks": list(range(10)), "etas": [0.01 / 2 ** h for h in range(9)],
                 "grid": True},
        "medium": {"runs": 4, "duration_s": 60.0, "ks": [0, 2, 4, 6, 8, 9],
                   "etas": [0.01 / 2 ** h for h in range(0, 9, 2)]},
        "quick": {"runs": 2, "duration_s": 15.0, "ks": [0, 6, 9], "etas": [0.01, 0.005, 0.00125]},
        "tiny": {"runs": 1, "duration_s": 2.0, "ks": [6], "etas": [0.005]}},
    "particles": {
        "full": {"count": 2000, "steps": 1000, "long_steps": 10000},
        "medium": {"count": 1000, "steps": 1000, "long_steps": 10000},
        "quick": {"count": 200, "steps": 1000, "long_steps": 2000},
        "tiny": {"count": 20, "steps": 200, "long_steps": 300}},
    "wheeled": {
        "full": {"duration_s": 20000.0, "targets": 128, "ratios": [1, 2, 3, 4, 5, 6]},
        "medium": {"duration_s": 20000.0, "targets": 64, "ratios": [1, 2, 3, 4, 5, 6]},
        "quick": {"duration_s": 4000.0, "targets": 32, "ratios": [1, 2, 3, 5]},
        "tiny": {"duration_s": 500.0, "targets": 4, "ratios": [3]}},
    "cpg": {
        "full": {"population": 20, "generations": 60, "trial_s": 60.0, "rounds": None, "candidates": None,
                 "check_s": 60.0},
        "medium": {"population": 12, "generations": 6, "trial_s": 20.0, "rounds": 10, "candidates": 6, "check_s": 30.0},
        "quick": {"population": 4, "generations": 3, "trial_s": 10.0, "rounds": 3, "candidates": 4, "check_s": 15.0},
        "tiny": {"population": 2, "generations": 1, "trial_s": 1.0, "rounds": 1, "candidates": 2, "check_s": 2.0}},
    "table3_1": {name: {"teachers": ["primitive"] if name == "tiny" else ["direct", "physical", "primitive"]}
                 for name in SIZE_NAMES},
}
THREE_MOTIONS = ROOT / "resources" / "sessions" / "three-motions"


def add_parser(sub: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    parser = sub.add_parser("thesis", parents=[common], help="the thesis's chapter-6 experiments as it ran them, "
                                                             "and docs/thesis-results.md",
                            description="Run the thesis's experiments (6.1.4, 6.2.3-6.2.7) as the thesis ran them "
                                        "and write the report with the thesis's numbers beside ours.")
    size = parser.add_mutually_exclusive_group()
    size.add_argument("--size", choices=SIZE_NAMES, default="full",
                      help="how large the runs are (default %(default)s: the thesis's; medium: about an hour on "
                           "2 cores)")
    size.add_argument("--quick", dest="size", action="store_const", const="quick",
                      help="--size quick: small runs, a few minutes on 2 cores")
    size.add_argument("--tiny", dest="size", action="store_const", const="tiny",
                      help="--size tiny: smaller still, a smoke test of every part")
    parser.add_argument("--only", default=",".join(PARTS), metavar="PART,...",
                        help=f"parts to run (default all: {', '.join(PARTS)})")
    parser.add_argument("--out", default=str(DEFAULT_OUT), metavar="FILE.md",
                        help="the report (default docs/thesis-results.md); its measurements are kept beside it "
                             "(FILE.json), and the parts not run this time keep theirs from there")
    parser.set_defaults(func=cmd_thesis)


def cmd_thesis(args: argparse.Namespace) -> int:
    from app.cli.thesis_report import write_report
    from sim.runner import Runner, RunnerError

    parts = [p.strip() for p in args.only.split(",") if p.strip()]
    unknown = [p for p in parts if p not in PARTS]
    if unknown or not parts:
        raise InputError(None, "--only", f"expected parts among {', '.join(PARTS)}, found {args.only!r}")
    size_name = args.size
    out_path = Path(args.out)
    results = _previous(out_path.with_suffix(".json"))
    results["seed"] = args.seed
    runners = {"robust": _robust, "chemotaxis": _chemotaxis, "particles": _particles, "wheeled": _wheeled,
               "cpg": _cpg, "table3_1": _table3_1}
    try:
        with Runner(args.workers, args.scheduler):  # one pool for every part's simulated runs
            for part in parts:
                started = time.perf_counter()
                sys.stderr.write(f"{part}...\n")
                out = runners[part](SIZES[part][size_name], args)
                out["wall_s"] = round(time.perf_counter() - started, 1)
                out["size_name"], out["seed"], out["date"] = size_name, args.seed, datetime.date.today().isoformat()
                results["parts"][part] = out
                if args.json:
                    print(json.dumps({"part": part, **out}))
    except RunnerError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    results["parts"] = {part: results["parts"][part] for part in PARTS if part in results["parts"]}
    write_report(results, out_path)
    write_atomic(out_path.with_suffix(".json"), json.dumps(results, indent=1) + "\n")
    if not args.json:
        print(f"wrote {args.out} ({size_name} runs: {', '.join(parts)})")
    return 0


def _previous(path: Path) -> dict:
    """The measurements a previous run left beside the report (none: an empty record)."""
    try:
        previous = json.loads(path.read_text())
    except (OSError, ValueError):
        return {"parts": {}}
    if not isinstance(previous, dict) or not isinstance(previous.get("parts"), dict):
        return {"parts": {}}
    return {"parts": {k: v for k, v in previous["parts"].items() if k in PARTS and isinstance(v, dict)}}


def _robust(size: dict, args) -> dict:
    from robot.model import load_robot
    from sim.thesis_robust import Settings, run

    settings = Settings(seed=args.seed, **size)
    return {"size": size, **run(load_robot("vision4g"), str(CRAWL), settings, args.workers, args.scheduler)}


def _chemotaxis(size: dict, args) -> dict:
    import numpy as np

    from sim.chemotaxis_thesis import ChemotaxisTask, chemotaxis_run
    from sim.environment import Environment
    from sim.runner import run_tasks

    configs = [("open_loop", None, None)]
    if size.get("grid"):  # every (k, eta), as Figs. 6.25 and 6.26
        configs += [("v2", k, eta) for k in size["ks"] for eta in size["etas"]]
    else:  # k swept at eta = 0.005, eta swept at k = 6
        configs += [("v2", k, 0.005) for k in size["ks"]]
        configs += [("v2", 6, eta) for eta in size["etas"] if eta != 0.005]
    tasks, keys = [], []
    for env_name in ("flat", "rough"):
        for player, k, eta in configs:
            for run in range(size["runs"]):
                seed = int(np.random.SeedSequence([args.seed, 627, run]).generate_state(1)[0]) % 2**31
                env = Environment(rough_seed=seed) if env_name == "rough" else Environment()
                tasks.append(ChemotaxisTask("vision4g", str(CPG_CRAWL), player, k or 6, eta or 0.0, env,
                                            size["duration_s"], seed))
                keys.append((env_name, player, k, eta))
    results = run_tasks(chemotaxis_run, tasks, workers=args.workers, scheduler=args.scheduler)
    rows: dict = {}
    for key, result in zip(keys, results, strict=True):
        rows.setdefault(key, []).append(result)
    table = []
    for (env_name, player, k, eta), runs in rows.items():
        table.append({"env": env_name, "player": player, "k": k, "eta": eta, "runs": len(runs),
                      "mean_distance_m": round(float(np.mean([r.distance_m for r in runs])), 4),
                      "falls": sum(r.fell for r in runs)})
    return {"size": size, "rows": table}


def _particles(size: dict, _args) -> dict:
    from sim import particles

    count, steps, long_steps = size["count"], size["steps"], size["long_steps"]
    betas = [0.07, 0.66, 6.6]
    etas = [0.01, 0.05, 0.1, 0.3, 1.0]
    return {"size": size,
            "bias_noise": list(zip(betas, particles.bias_noise_sweep(betas, count, steps), strict=True)),
            "heading_noise": [(eta, *r) for eta, r in zip(etas, particles.heading_noise_sweep(etas, count, steps),
                                                          strict=True)],
            "nonlinear": particles.nonlinear(max(10, count // 4), steps),
            "dead_time": particles.dead_time([0, 1, 2, 4], count, long_steps),
            "low_pass": particles.low_pass([0, 1, 2, 2.4, 3], count, long_steps),
            "dimensions": particles.dimensions([2, 5, 20, 50, 100], count, long_steps)}


def _wheeled(size: dict, _args) -> dict:
    from sim import wheeled

    options = {"duration_s": size["duration_s"], "targets": size["targets"]}
    sweeps = {d: wheeled.ratio_sweep(d, size["ratios"], **options) for d in wheeled.DAMAGES}
    v2 = {d: wheeled.reaching(d, 2, **options) for d in wheeled.DAMAGES}
    return {"size": size, "sweeps": sweeps, "v2": v2}


def _cpg(size: dict, args) -> dict:
    from robot.model import load_robot
    from sim.cpg_ga import GaSettings, evolve
    from sim.cpg_trials import TrialSpec, run_trial
    from sim.cpg_user import SETTINGS, develop

    robot = load_robot("vision4g")
    ga = evolve(robot, GaSettings(size["population"], size["generations"], size["trial_s"], args.seed),
                workers=args.workers, scheduler=args.scheduler)
    check = run_trial(TrialSpec(robot.name, ga.motion, size["check_s"], "forward"))
    rows = [{"maker": "ga", "touches": 0, "speed_cm_s": round(100 * check.speed_m_s, 3),
             "roll_range_deg": round(check.result.roll_range_deg, 2),
             "pitch_range_deg": round(check.result.pitch_range_deg, 2), "fell": check.result.fell,
             "colliding_without_prevention": check.colliding, "trials": ga.trials}]
    users = {"touch, speed less a price on wobbling": (False, False), "touch, speed only": (True, False),
             "touch, speed only, rules on m": (True, True)}
    for maker, (speed_only, on_output) in users.items():
        dev = develop(robot, "crawl", rounds=size["rounds"] or SETTINGS["crawl"]["rounds"],
                      candidates=size["candidates"] or SETTINGS["crawl"]["candidates"], check_s=size["check_s"],
                      seed=args.seed, workers=args.workers, scheduler=args.scheduler, speed_only=speed_only,
                      on_output=on_output)
        r = dev.trial.result
        rows.append({"maker": maker,
                     "touches": len(dev.touches), "speed_cm_s": round(100 * dev.trial.speed_m_s, 3),
                     "roll_range_deg": round(r.roll_range_deg, 2), "pitch_range_deg": round(r.pitch_range_deg, 2),
                     "fell": r.fell, "colliding_without_prevention": dev.trial.colliding, "trials": dev.tried})
    return {"size": size, "rows": rows}


def _table3_1(size: dict, _args) -> dict:
    """``main.py analyze`` on each teacher's three sessions (its own process: the analysis draws
    figures), and the rows of its table3_1.csv; a teacher whose analysis fails keeps its error."""
    import csv
    import subprocess
    import tempfile

    teachers = {}
    for teacher in size["teachers"]:
        sessions = sorted(str(p) for p in THREE_MOTIONS.glob(f"{teacher}-*.jsonl"))
        with tempfile.TemporaryDirectory(prefix="table3_1-") as folder:
            done = subprocess.run([sys.executable, str(ROOT / "main.py"), "analyze", *sessions, "--out", folder],
                                  capture_output=True, text=True, cwd=ROOT)
            table = Path(folder) / "table3_1.csv"
            if done.returncode != 0 or not table.is_file():
                lines = (done.stderr or done.stdout).strip().splitlines()
                teachers[teacher] = {"error": lines[-1] if lines else f"exit status {done.returncode}",
                                     "sessions": len(sessions)}
                continue
            with table.open(newline="") as handle:
                rows = [{"train": r["train"], "test": r["test"], "kernel": float(r["kernel"]),
                         "ridge": float(r["ridge"])} for r in csv.DictReader(handle)]
        teachers[teacher] = {"rows": rows, "sessions": len(sessions)}
    return {"size": size, "teachers": teachers}
