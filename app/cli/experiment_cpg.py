"""``main.py experiment cpg-touch`` and ``main.py experiment cpg-ga``: the thesis's CPG experiments
(5.5).  A simulated user develops a crawl, a side step or a walk from the resting CPG by touches
(``sim.cpg_user``); the genetic algorithm makes a crawl with forward speed as its only fitness
(``sim.cpg_ga``).  Each prints one JSON line (``--json``) or a table, and writes the motion with
``--out FILE.cpg.json``.  No Qt; MuJoCo is imported when a command runs."""

from __future__ import annotations

import argparse
import json
import sys

from app.cli.experiment import positive, simulated_seconds
from robot.errors import InputError

DEFAULT_ROBOT = "vision4g"
# thesis 5.5 (Fig. 5.13): roll / pitch ranges of the crawls, in degrees
THESIS = {"touch": {"roll_range_deg": 15.4, "pitch_range_deg": 14.5, "touches": 120},
          "ga": {"roll_range_deg": 34.7, "pitch_range_deg": 23.9}}
THESIS_TOUCHES = {"crawl": 120, "sidestep": 109, "walk": 235}  # amplitude + phase + offset + frequency changes


def add_parser(sub: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    touch = sub.add_parser("cpg-touch", parents=[common], help="a simulated user makes a CPG motion by touches",
                           description="A simulated user develops a crawl, side step or walk from the resting CPG "
                                       "by touches only (thesis 5.5) and reports the touches it needed.")
    touch.add_argument("--motion", choices=("crawl", "sidestep", "walk"), default="crawl")
    touch.add_argument("--robot", default=DEFAULT_ROBOT, help="bundled robot name or path (default %(default)s)")
    touch.add_argument("--rounds", type=positive(int, "whole number"),
                       help="at most this many rounds of trying touches (default: as for the sample motion: "
                            "40 for the crawl, 50 for the side step, 60 for the walk)")
    touch.add_argument("--candidates", type=positive(int, "whole number"),
                       help="touches the user tries per round (default: as for the sample motion: 16, "
                            "12 for the side step)")
    touch.add_argument("--trial-seconds", type=simulated_seconds,
                       help="seconds the user watches each try (default: 4 for the crawl, 8 on its feet)")
    touch.add_argument("--check-seconds", type=simulated_seconds, default=15.0,
                       help="seconds the user watches the result at the end (default %(default)s)")
    touch.add_argument("--speed-only", action="store_true",
                       help="the user scores a try by its speed alone, as the GA does (no price on wobbling)")
    touch.add_argument("--on-output", action="store_true",
                       help="medium presses and taps by the thesis's rules on m = Re z + o (Eq. 5.1), not on the "
                            "swing Re z")
    touch.add_argument("--out", metavar="FILE.cpg.json", help="write the motion made")
    touch.set_defaults(func=cmd_cpg_touch)

    ga = sub.add_parser("cpg-ga", parents=[common], help="the genetic-algorithm crawl (thesis baseline)",
                        description="A genetic algorithm over the CPG parameters with forward speed as fitness "
                                    "(population 20, 60 generations, roulette selection; thesis 5.5).")
    ga.add_argument("--robot", default=DEFAULT_ROBOT, help="bundled robot name or path (default %(default)s)")
    ga.add_argument("--population", type=positive(int, "whole number"), default=20, help="default %(default)s")
    ga.add_argument("--generations", type=positive(int, "whole number"), default=60, help="default %(default)s")
    ga.add_argument("--trial-seconds", type=simulated_seconds, default=60.0,
                    help="seconds of simulation per fitness evaluation (default %(default)s: one minute, as the "
                         "thesis)")
    ga.add_argument("--elitism", type=int, default=0, metavar="N",
                    help="keep the N best of each generation unchanged (default %(default)s, as the thesis)")
    ga.add_argument("--no-collision-prevention", action="store_true",
                    help="play the trials without the self-collision prevention of thesis 5.4")
    ga.add_argument("--check-seconds", type=simulated_seconds, default=15.0,
                    help="seconds the best crawl is measured for at the end (default %(default)s)")
    ga.add_argument("--out", metavar="FILE.cpg.json", help="write the best motion")
    ga.set_defaults(func=cmd_cpg_ga)


def _check_out(out: str | None) -> None:
    if out and not out.lower().endswith(".cpg.json"):
        raise InputError(None, "--out", f"expected a file name ending in .cpg.json, found {out!r}")


def _print(report: dict, rows: list[tuple[str, str]], as_json: bool) -> None:
    if as_json:
        print(json.dumps(report))
        return
    width = max(len(name) for name, _ in rows)
    for name, value in rows:
        print(f"{name:<{width}}  {value}")


def cmd_cpg_touch(args: argparse.Namespace) -> int:
    from robot.formats.cpg_file import save_cpg
    from robot.model import load_robot
    from sim.cpg_user import SETTINGS, develop

    _check_out(args.out)
    robot = load_robot(args.robot)
    rounds = args.rounds or SETTINGS[args.motion]["rounds"]
    candidates = args.candidates or SETTINGS[args.motion]["candidates"]

    def progress(round_index, dev):
        if not args.json:
            sys.stderr.write(f"\rround {round_index}/{rounds}: score {dev.score:.3f}")
            sys.stderr.flush()

    dev = develop(robot, args.motion, rounds=rounds, candidates=candidates, trial_s=args.trial_seconds,
                  check_s=args.check_seconds, seed=args.seed, workers=args.workers, scheduler=args.scheduler,
                  speed_only=args.speed_only, on_output=args.on_output,
                  progress=progress if sys.stderr.isatty() else None)
    if not args.json and sys.stderr.isatty():
        sys.stderr.write("\n")
    if args.out:
        save_cpg(dev.motion, args.out)
    report = {"experiment": "cpg-touch", **dev.as_dict(), "robot": robot.name, "seed": args.seed,
              "check_seconds": args.check_seconds, "thesis_touches": THESIS_TOUCHES[args.motion],
              **({"thesis_roll_range_deg": THESIS["touch"]["roll_range_deg"],
                  "thesis_pitch_range_deg": THESIS["touch"]["pitch_range_deg"]} if args.motion == "crawl" else {}),
              **({"out": args.out} if args.out else {})}
    kinds = ", ".join(f"{n} {k}" for k, n in sorted(dev.kinds.items())) or "none"
    rows = [("motion", f"{args.motion} on {robot.name} (seed {args.seed})"),
            ("touches", f"{len(dev.touches)} kept ({kinds}); {dev.tried} tried; thesis "
                        f"{THESIS_TOUCHES[args.motion]}"),
            ("speed", f"{100 * dev.trial.speed_m_s:.2f} cm/s over {args.check_seconds:g} s"),
            ("roll range", f"{dev.trial.result.roll_range_deg:.1f} deg"
                           + (f" (thesis {THESIS['touch']['roll_range_deg']})" if args.motion == "crawl" else "")),
            ("pitch range", f"{dev.trial.result.pitch_range_deg:.1f} deg"
                            + (f" (thesis {THESIS['touch']['pitch_range_deg']})" if args.motion == "crawl" else "")),
            ("fell", "yes" if dev.trial.result.fell else "no")]
    if args.out:
        rows.append(("written", args.out))
    _print(report, rows, args.json)
    return 0


def cmd_cpg_ga(args: argparse.Namespace) -> int:
    from robot.formats.cpg_file import save_cpg
    from robot.model import load_robot
    from sim.cpg_ga import GaSettings, evolve
    from sim.cpg_trials import TrialSpec, run_trial

    _check_out(args.out)
    robot = load_robot(args.robot)
    try:
        settings = GaSettings(args.population, args.generations, args.trial_seconds, args.seed,
                              elitism=args.elitism, collision_prevention=not args.no_collision_prevention)
    except ValueError as error:
        raise InputError(None, "--elitism", str(error)) from None

    def progress(generation, best):
        if not args.json:
            sys.stderr.write(f"\rgeneration {generation}/{args.generations}: best {100 * best:.2f} cm/s")
            sys.stderr.flush()

    result = evolve(robot, settings, workers=args.workers, scheduler=args.scheduler,
                    progress=progress if sys.stderr.isatty() else None)
    if not args.json and sys.stderr.isatty():
        sys.stderr.write("\n")
    check = run_trial(TrialSpec(robot.name, result.motion, args.check_seconds, "forward",
                                collision_prevention=not args.no_collision_prevention))
    if args.out:
        save_cpg(result.motion, args.out)
    r = check.result
    report = {"experiment": "cpg-ga", "motion": "crawl", "touches": 0, "speed_m_s": round(check.speed_m_s, 4),
              "roll_range_deg": round(r.roll_range_deg, 2), "pitch_range_deg": round(r.pitch_range_deg, 2),
              "fell": r.fell, "colliding": check.colliding, "fitness_m_s": round(result.fitness, 4),
              "population": args.population, "generations": args.generations, "trials": result.trials,
              "elitism": args.elitism, "collision_prevention": not args.no_collision_prevention,
              "trial_seconds": args.trial_seconds, "check_seconds": args.check_seconds, "seed": args.seed,
              "robot": robot.name, "thesis_roll_range_deg": THESIS["ga"]["roll_range_deg"],
              "thesis_pitch_range_deg": THESIS["ga"]["pitch_range_deg"], **({"out": args.out} if args.out else {})}
    rows = [("motion", f"GA crawl on {robot.name}: population {args.population}, {args.generations} generations, "
                       f"seed {args.seed}"),
            ("speed", f"{100 * check.speed_m_s:.2f} cm/s over {args.check_seconds:g} s "
                      f"(fitness {100 * result.fitness:.2f} cm/s over {args.trial_seconds:g} s)"),
            ("roll range", f"{r.roll_range_deg:.1f} deg (thesis {THESIS['ga']['roll_range_deg']})"),
            ("pitch range", f"{r.pitch_range_deg:.1f} deg (thesis {THESIS['ga']['pitch_range_deg']})"),
            ("fell", "yes" if r.fell else "no"), ("self-collision", "yes" if check.colliding else "no")]
    if args.out:
        rows.append(("written", args.out))
    _print(report, rows, args.json)
    return 0
