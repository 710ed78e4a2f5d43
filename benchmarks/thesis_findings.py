"""The thesis's findings on sessions with one dataset per motion, which the shipped sample sessions
(one motion per user) cannot give: Table 3.1 across motions above all.

1. Each of the direct and the physical simulated teachers builds a walk and, in another session, a
   kick in the editor (the same code as resources/sessions/generate.py; the sessions go to a
   temporary folder, nothing is shipped); ``main.py analyze --report`` runs on the four sessions
   and its report is printed.
2. Users' separation with more than three users: six users, two of each teacher kind (the direct
   and physical teachers on the walk and on the kick, the primitive teacher on two random target
   sequences), each session its own user; the distances and section 3 of the report are printed.
   The same kind means the same touch protocol, so a working distance puts each pair together.
Run: ``python benchmarks/thesis_findings.py`` (a few minutes).
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from app.core.editor import Editor  # noqa: E402
from app.core.session_log import SessionRecorder  # noqa: E402
from app.core.session_teacher import teach_in_editor  # noqa: E402
from interpret.teachers import TEACHERS, motion_targets  # noqa: E402
from robot.model import load_robot  # noqa: E402

MOTIONS = ROOT / "resources" / "motions"


def record(teacher_name: str, motion: str, out: Path, user: str | None = None, seed: int | None = None
           ) -> tuple[int, int]:
    robot = load_robot("vision4g")
    teacher = TEACHERS[teacher_name](robot)
    if seed is not None:  # the primitive teacher draws its own targets
        targets = teacher.targets(60, np.random.default_rng(seed))
    else:
        targets = motion_targets([MOTIONS / f"{motion}.json"] * 2, robot, mirrored=True)
    editor = Editor(robot, None, user or f"{teacher_name}-teacher", clock=lambda: 0.0)
    editor.motion.name = motion
    recorder = SessionRecorder(out, editor)
    result = teach_in_editor(teacher, editor, targets)
    recorder.close()
    return result


def analyze(sessions: list[str], out: Path) -> str:
    started = time.perf_counter()
    done = subprocess.run([sys.executable, str(ROOT / "main.py"), "analyze", *sessions, "--out", str(out), "--report"],
                          cwd=ROOT, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(done.stderr)
    print(f"(analysis of {len(sessions)} sessions: {time.perf_counter() - started:.1f} s wall)")
    return done.stdout


def main() -> int:
    with tempfile.TemporaryDirectory(prefix="thesis-findings-") as folder:
        sessions = []
        for teacher in ("direct", "physical"):
            for motion in ("walk", "kick"):
                path = Path(folder) / f"{teacher}-{motion}.jsonl"
                touches, taught = record(teacher, motion, path)
                print(f"{teacher} teacher, {motion}: {touches} touches, {taught} taught")
                sessions.append(str(path))
        print(analyze(sessions, Path(folder) / "per-motion"))

        six = []
        for teacher, motion, seed in (("direct", "walk", None), ("direct", "kick", None), ("physical", "walk", None),
                                      ("physical", "kick", None), ("primitive", "random", 1),
                                      ("primitive", "random", 2)):
            user = f"{teacher}-{motion if seed is None else seed}"
            path = Path(folder) / f"user-{user}.jsonl"
            record(teacher, motion, path, user=user, seed=seed)
            six.append(str(path))
        report = analyze(six, Path(folder) / "six-users")
        print(report[report.index("3. Users"):report.index("4. Responses")])
    return 0


if __name__ == "__main__":
    sys.exit(main())
