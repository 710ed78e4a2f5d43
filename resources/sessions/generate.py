"""Write the sample sessions: each simulated teacher builds a motion on vision4g in the editor
(>= 30 touches, >= 5 taught meanings each).  Run ``python resources/sessions/generate.py``."""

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
from interpret.teachers import TEACHERS, motion_targets  # noqa: E402
from robot.model import load_robot  # noqa: E402

MOTIONS = ROOT / "resources" / "motions"


def make(name: str, out: Path) -> tuple[int, int]:
    robot = load_robot("vision4g")
    teacher = TEACHERS[name](robot)
    if name == "primitive":
        targets = teacher.targets(100, np.random.default_rng(1))
    else:
        targets = motion_targets([MOTIONS / "walk.json", MOTIONS / "kick.json"], robot)
    editor = Editor(robot, None, f"{name}-teacher", clock=lambda: 0.0)
    editor.motion.name = f"{name} teacher's motion"
    out.unlink(missing_ok=True)
    recorder = SessionRecorder(out, editor)
    result = teach_in_editor(teacher, editor, targets)
    recorder.close()
    return result


def main() -> int:
    for name in TEACHERS:
        touches, taught = make(name, HERE / f"{name}-teacher.jsonl")
        print(f"{name}: {touches} touches, {taught} taught")
    return 0


if __name__ == "__main__":
    sys.exit(main())
