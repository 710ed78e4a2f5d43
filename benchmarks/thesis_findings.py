"""The thesis's findings on sessions with one dataset per motion, which the shipped sample sessions
(one motion per user) cannot give: Table 3.1 across motions above all.

Each of the direct and the physical simulated teachers builds a walk and, in another session, a
kick in the editor (the same code as resources/sessions/generate.py; the sessions go to a temporary
folder, nothing is shipped), then ``main.py analyze --report`` runs on the four sessions and its
report is printed, with the wall time of the analysis.  Run: ``python benchmarks/thesis_findings.py``.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from app.editor_state import EditorState, new_motion  # noqa: E402
from app.session import SessionRecorder  # noqa: E402
from app.session_teacher import teach_in_editor  # noqa: E402
from app.teaching import Teaching  # noqa: E402
from interpret.teachers import TEACHERS, motion_targets  # noqa: E402
from robot.model import load_robot  # noqa: E402

MOTIONS = ROOT / "resources" / "motions"


def record(teacher_name: str, motion: str, out: Path) -> tuple[int, int]:
    robot = load_robot("vision4g")
    teacher = TEACHERS[teacher_name](robot)
    targets = motion_targets([MOTIONS / f"{motion}.json"] * 2, robot, mirrored=True)
    state = EditorState(robot, new_motion(robot))
    state.motion.name = motion
    teaching = Teaching(state, None, f"{teacher_name}-teacher")
    recorder = SessionRecorder(out, state, teaching)
    result = teach_in_editor(teacher, state, teaching, targets)
    recorder.close()
    return result


def main() -> int:
    with tempfile.TemporaryDirectory(prefix="thesis-findings-") as folder:
        sessions = []
        for teacher in ("direct", "physical"):
            for motion in ("walk", "kick"):
                path = Path(folder) / f"{teacher}-{motion}.jsonl"
                touches, taught = record(teacher, motion, path)
                print(f"{teacher} teacher, {motion}: {touches} touches, {taught} taught")
                sessions.append(str(path))
        started = time.perf_counter()
        done = subprocess.run([sys.executable, str(ROOT / "main.py"), "analyze", *sessions, "--out",
                               str(Path(folder) / "analysis"), "--report"], cwd=ROOT, capture_output=True, text=True)
        elapsed = time.perf_counter() - started
        print(done.stdout)
        if done.returncode != 0:
            print(done.stderr, file=sys.stderr)
            return done.returncode
        print(f"analysis of {len(sessions)} sessions: {elapsed:.1f} s wall")
    return 0


if __name__ == "__main__":
    sys.exit(main())
