"""The editor's cost of a running CPG: one ``Editor.tick`` (16 ms of wall clock: the network's
steps, the self-collision check along the path, the posture on show).

Each figure is printed with a baseline measured in the same process:
- a tick with the CPG playing: against a tick with a keyframe motion playing (the same editor, no
  robot connected), and against the window's tick budget (16 ms);
- a swing into the body (the check stops it short every few ticks): against the free swing.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from app.core import Editor  # noqa: E402
from app.core.documents import new_cpg_motion  # noqa: E402
from benchmarks.timing import median_ms  # noqa: E402
from robot.model import load_robot  # noqa: E402

TICK_S = 0.016


class Clock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def playing_editor(robot, motion=None, path=None) -> Editor:
    editor = Editor(robot, None, clock=Clock())
    if path is not None:
        editor.open(path)
    else:
        editor.new_cpg()
        editor.state.put_motion(motion)
    editor.play()
    return editor


def tick_ms(editor: Editor) -> float:
    def tick():
        editor.clock.now += TICK_S
        editor.tick()

    return median_ms(tick, repeat=300)


def main() -> None:
    robot = load_robot("vision4g")
    arms = new_cpg_motion(robot)
    for name, phase in (("RshoulderPitch", 0.0), ("LshoulderPitch", 3.14), ("RhipPitch", 0.0), ("LhipPitch", 3.14)):
        arms = arms.with_oscillator(robot.joint_index[name], amplitude=0.1, phase=phase)
    keyframes = tick_ms(playing_editor(robot, path=ROOT / "resources" / "motions" / "walk.json"))
    cpg = tick_ms(playing_editor(robot, arms))
    print(f"one editor tick, CPG playing: {cpg:.3f} ms; keyframe motion playing {keyframes:.3f} ms; "
          f"ratio {cpg / keyframes:.1f}x; {100 * cpg / (1000 * TICK_S):.1f}% of the 16 ms tick")
    into_body = arms.with_oscillator(robot.joint_index["RshoulderRoll"], amplitude=0.3)
    editor = playing_editor(robot, into_body)
    colliding = tick_ms(editor)
    print(f"one editor tick, an arm swinging into the body (stopped short on {editor.document.run.stopped_short} "
          f"ticks): {colliding:.3f} ms; free swing {cpg:.3f} ms; ratio {colliding / cpg:.1f}x")


if __name__ == "__main__":
    main()
