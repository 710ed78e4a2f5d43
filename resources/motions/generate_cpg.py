"""Make the sample CPG motions for vision4g (crawl, sidestep, walk) by touches: the simulated user
of ``sim/cpg_user.py`` develops each from the resting CPG, every touch through the thesis's
protocol, with the settings of ``sim.cpg_user.SETTINGS`` (``main.py experiment cpg-touch`` uses
them too), and the result is written with the touches it took (``cpg_touches.txt``).

This runs the simulation for many minutes (hundreds of trials), so no test runs it; the result
for a name and its settings below is the same whatever ``--workers``.  Run
``python resources/motions/generate_cpg.py [--workers K] [crawl sidestep walk]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent.parent))

from robot.formats.cpg_file import save_cpg  # noqa: E402
from robot.model import load_robot  # noqa: E402
from sim.cpg_user import SETTINGS as USER_SETTINGS  # noqa: E402
from sim.cpg_user import develop  # noqa: E402

SETTINGS = {name: {**settings, "seed": 0} for name, settings in USER_SETTINGS.items()}
TOUCH_LOG = HERE / "cpg_touches.txt"


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("names", nargs="*", metavar="NAME", help=f"some of {', '.join(SETTINGS)} (default: all)")
    parser.add_argument("--workers", type=int, default=None, help="processes for the trials (default: CPU count)")
    args = parser.parse_args(argv)
    unknown = [n for n in args.names if n not in SETTINGS]
    if unknown:
        parser.error(f"unknown motion(s) {', '.join(unknown)}; expected some of {', '.join(SETTINGS)}")
    robot = load_robot("vision4g")
    sections = _read_log()
    for name in args.names or list(SETTINGS):
        start = time.perf_counter()
        dev = develop(robot, name, workers=args.workers, **SETTINGS[name])
        save_cpg(dev.motion, HERE / f"{name}.cpg.json")
        summary = dev.as_dict()
        lines = [f"## {name}: {len(dev.touches)} touches kept of {dev.tried} tried, settings {SETTINGS[name]}",
                 f"# result over 15 s: {summary}"]
        lines += [f"{k + 1}. {text}" for k, text in enumerate(dev.touches)]
        sections[name] = "\n".join(lines)
        print(f"{name}: {len(dev.touches)} touches, {summary} ({time.perf_counter() - start:.0f} s)")
    TOUCH_LOG.write_text("# The touches the simulated user needed (resources/motions/generate_cpg.py)\n\n"
                         + "\n\n".join(sections[n] for n in SETTINGS if n in sections) + "\n")
    return 0


def _read_log() -> dict[str, str]:
    if not TOUCH_LOG.exists():
        return {}
    sections = {}
    for block in TOUCH_LOG.read_text().split("\n## ")[1:]:
        name = block.split(":", 1)[0]
        sections[name] = "## " + block.strip()
    return sections


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
