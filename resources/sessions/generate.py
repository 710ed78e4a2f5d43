"""Write the sample sessions: each simulated teacher builds a motion on vision4g in the editor core
as a person would (touch, judge, pedal, sliders).  Run ``python resources/sessions/generate.py
[NAME ...]``.

- ``direct``, ``physical``, ``primitive`` (interpret/teachers.py): short sessions taught with the
  thesis kernel, the interpreter of their time.
- ``cases`` (meanings that depend on the posture), ``loose`` (loose same-limb meanings) and
  ``pairs`` (two faces pressed together, expecting both changes) from interpret/hard_teachers.py:
  long sessions (about 900 touches, like the thesis's users) with the editor's default interpreter.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(ROOT))

from app.core.editor import Editor  # noqa: E402
from app.core.session_log import SessionRecorder  # noqa: E402
from app.core.session_teacher import teach_in_editor  # noqa: E402
from interpret.hard_teachers import hard_teachers  # noqa: E402
from interpret.teachers import TEACHERS, motion_targets  # noqa: E402
from robot.model import load_robot  # noqa: E402

MOTIONS = ROOT / "resources" / "motions"
SHORT = ("direct", "physical", "primitive")
LONG = ("cases", "loose", "pairs")
LONG_TOUCHES = 900


def make(name: str, out: Path) -> tuple[int, int]:
    robot = load_robot("vision4g")
    rng = np.random.default_rng(1)
    if name in SHORT:
        teacher, method = TEACHERS[name](robot), "kernel"
        if name == "primitive":
            targets = teacher.targets(100, rng)
        else:
            targets = motion_targets([MOTIONS / "walk.json", MOTIONS / "kick.json"], robot)
    else:
        teacher, method = hard_teachers(robot, seed=1)[name], "default"
        base = motion_targets([MOTIONS / "walk.json", MOTIONS / "kick.json", MOTIONS / "squat_and_stand.json"],
                              robot, mirrored=True)
        # the motions' postures again and again, a little different each time (a long session)
        targets = [robot.clamp(p + rng.normal(0, 0.08, robot.n_joints)) for _ in range(60) for p in base]
    editor = Editor(robot, None, f"{name}-teacher", method=method, clock=lambda: 0.0)
    editor.motion.name = f"{name} teacher's motion"
    out.unlink(missing_ok=True)
    recorder = SessionRecorder(out, editor)
    budget = LONG_TOUCHES if name in LONG else None
    result = teach_in_editor(teacher, editor, targets, max_total_touches=budget)
    recorder.close()
    return result


def main(names: list[str]) -> int:
    for name in names or [*SHORT, *LONG]:
        touches, taught = make(name, HERE / f"{name}-teacher.jsonl")
        print(f"{name}: {touches} touches, {taught} taught")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
