"""``make bench``: run the benchmarks and write one table (docs/benchmarks.md).

The benchmarks that print rows (``--rows``: benchmarks/rows.py) run ``--runs`` times each (3), each
run its own process; the table gives, per measure, the min and median over the runs of ours, of
the baseline run beside it, and of their ratio, with the goal.  The machine's load average is
written before and after each benchmark: the baselines run in the same process as ours, so the
ratios hold on a loaded machine better than the times.  The other benchmarks run once each and
their own output follows the table (not with ``--quick``, which also makes the row benchmarks
smaller).

    .venv/bin/python benchmarks/run_all.py [--quick] [--runs 3] [--out docs/benchmarks.md] [--only NAME ...]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
ROWS = {  # benchmark: its extra arguments
    "store.py": [],
    "interpreter.py": [],
    "simulation.py": [],
    "editor_view.py": [],
    "screenshot.py": ["--runs", "1"],
    "robust_scaling.py": [],
    "server.py": [],
}
ALSO_QUICK: dict[str, list[str]] = {}  # benchmarks without rows run once even with --quick
OTHERS_ARGS = {"interpreters.py": ["--speed"]}  # the others run once as they are, these with these
LAST = {"thesis_findings.py", "teaching_curve.py", "actions.py"}  # long simulated-teacher sessions: at the end
SKIP = {"run_all.py", "rows.py", "timing.py"}  # not benchmarks
TIMEOUT_S = 1800


def run(script: str, args: list[str]) -> tuple[str, float]:
    """(stdout and stderr of one run, its wall time); a failure is written into the output."""
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    start = time.perf_counter()
    try:
        done = subprocess.run([sys.executable, str(ROOT / "benchmarks" / script), *args], cwd=ROOT, env=env,
                              capture_output=True, text=True, timeout=TIMEOUT_S)
        output = done.stdout + ("" if done.returncode == 0 else f"\n[exit status {done.returncode}]\n{done.stderr}")
    except subprocess.TimeoutExpired:
        output = f"[stopped after {TIMEOUT_S} s]"
    return output, time.perf_counter() - start


def rows_of(output: str) -> list[dict]:
    return [json.loads(line[4:]) for line in output.splitlines() if line.startswith("ROW ")]


def number(value: float) -> str:
    return f"{value:.3g}" if abs(value) < 1000 else f"{value:,.0f}"


def table(rows: dict[str, list[dict]]) -> list[str]:
    lines = ["| measure | ours min / median | baseline (same run) min / median | ratio min / median | goal |",
             "|---|---|---|---|---|"]
    for measure, runs in rows.items():
        first = runs[0]
        ours = [r["ours"] for r in runs]
        base = [r["baseline"] for r in runs]
        ratio = [r["ratio"] for r in runs]
        unit = first["unit"]
        lines.append(f"| {measure} ({len(runs)} runs) | {number(min(ours))} / {number(statistics.median(ours))} {unit} "
                     f"| {first['baseline_is']}: {number(min(base))} / {number(statistics.median(base))} {unit} "
                     f"| {first['ratio_is']}: {number(min(ratio))} / {number(statistics.median(ratio))} "
                     f"| {first['goal']} |")
    return lines


def write(args, started: str, collected: dict, notes: list[str], others: list) -> None:
    """The table and the others' output so far (written after each benchmark: a stopped run keeps
    what it measured)."""
    command = "make bench" + (" ARGS=--quick" if args.quick else "")
    lines = ["# Benchmarks", "",
             f"`{command}` (benchmarks/run_all.py{' --quick' if args.quick else ''}), {started}, "
             f"{os.cpu_count()} cores; load average now {os.getloadavg()[0]:.1f}. Each baseline runs in the "
             "same process as ours (the docstring of each benchmark says what it is); a shared machine's load shows "
             "in the times more than in the ratios.", "", *table(collected), "", "Runs:", *notes]
    for name, wall, before, output in others:
        lines += ["", f"## {name} (one run, {wall:.0f} s, load average {before:.1f} at its start)", "", "```",
                  output.rstrip(), "```"]
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n")


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true", help="smaller row benchmarks, and no others")
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--out", default=str(ROOT / "docs" / "benchmarks.md"))
    parser.add_argument("--only", nargs="*", help="only these benchmarks (file names)")
    args = parser.parse_args()
    every = sorted(p.name for p in (ROOT / "benchmarks").glob("*.py") if p.name not in SKIP)
    chosen = [name for name in every if not args.only or name in args.only]
    collected: dict[str, list[dict]] = {}
    notes, others = [], []
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    for name in [n for n in chosen if n in ROWS]:
        for k in range(args.runs):
            before = os.getloadavg()[0]
            output, wall = run(name, [*ROWS[name], "--rows", *(["--quick"] if args.quick else [])])
            print(f"== {name} run {k + 1}/{args.runs}: {wall:.0f} s, load average {before:.1f} -> "
                  f"{os.getloadavg()[0]:.1f}", flush=True)
            print(output, flush=True)
            notes.append(f"- {name} run {k + 1}: {wall:.0f} s, load average {before:.1f} -> {os.getloadavg()[0]:.1f}")
            found = rows_of(output)
            if "[exit status" in output or "[stopped after" in output:
                notes.append(f"  - {output[output.index('['):].splitlines()[0]} (rows printed before it are kept)")
            if not found:
                notes.append(f"  - no rows: {output.strip().splitlines()[-1] if output.strip() else 'no output'}")
            for row in found:
                collected.setdefault(row["measure"], []).append(row)
            write(args, started, collected, notes, others)
    rest = sorted((n for n in chosen if n not in ROWS and (not args.quick or n in ALSO_QUICK)),
                  key=lambda n: (n not in ALSO_QUICK, n in LAST, n))
    for name in rest:
        before = os.getloadavg()[0]
        output, wall = run(name, ALSO_QUICK.get(name, OTHERS_ARGS.get(name, [])))
        print(f"== {name}: {wall:.0f} s\n{output}", flush=True)
        others.append((name, wall, before, output))
        write(args, started, collected, notes, others)
    write(args, started, collected, notes, others)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
