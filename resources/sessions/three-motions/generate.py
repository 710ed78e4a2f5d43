"""Write sample sessions in which each simulated teacher makes three different motions, as the
thesis's subjects did (3.3-3.5: the same user's database reused from one motion to the next), so
that Table 3.1 is the full 3x3 per user with its combined row.  Run ``python
resources/sessions/three-motions/generate.py`` (a few minutes); it writes ``<teacher>-<motion>.jsonl``
here and nothing else (the teachers' meaning stores live in a temporary folder).

Each teacher of ``interpret/teachers.py`` (direct, physical, primitive) builds the walk, then the
kick, then the squat-and-stand of ``resources/motions/`` (each motion's keyframes and their
mirrors) in the editor core, taught with the thesis's kernel; its user name is the same in its
three sessions and the header's motion name tells them apart.  Then ``main.py analyze
resources/sessions/three-motions/*.jsonl --out DIR`` gives ``table3_1.csv`` with nine rows per
user (train on one motion, test on each) and three more trained on the union.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent.parent
sys.path.insert(0, str(ROOT))

from app.core.editor import Editor  # noqa: E402
from app.core.session_log import SessionRecorder  # noqa: E402
from app.core.session_teacher import teach_in_editor  # noqa: E402
from interpret.teachers import TEACHERS, motion_targets  # noqa: E402
from robot.model import load_robot  # noqa: E402

MOTIONS = ROOT / "resources" / "motions"
TEACHER_NAMES = ("direct", "physical", "primitive")
MOTION_NAMES = ("walk", "kick", "squat_and_stand")


def make(teacher_name: str, store: Path) -> list[tuple[str, int, int]]:
    """The teacher's three sessions, one after the other on one meaning store."""
    robot = load_robot("vision4g")
    teacher = TEACHERS[teacher_name](robot)
    done = []
    for motion in MOTION_NAMES:
        editor = Editor(robot, store, f"{teacher_name}-teacher", method="kernel", clock=lambda: 0.0)
        editor.motion.name = motion
        out = HERE / f"{teacher_name}-{motion}.jsonl"
        out.unlink(missing_ok=True)
        recorder = SessionRecorder(out, editor)
        touches, taught = teach_in_editor(teacher, editor, motion_targets([MOTIONS / f"{motion}.json"], robot,
                                                                          mirrored=True))
        recorder.close()
        editor.close()
        done.append((motion, touches, taught))
    return done


def main(names: list[str]) -> int:
    with tempfile.TemporaryDirectory(prefix="three-motions-") as folder:
        for name in names or TEACHER_NAMES:
            for motion, touches, taught in make(name, Path(folder) / f"{name}.sqlite"):
                print(f"{name} teacher, {motion}: {touches} touches, {taught} taught")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
