"""A keyframe motion as the editor's document (``app.core.document.Document``).  Qt-free.

A touch or a slider stores a posture at the cursor (a keyframe there, made if none); playing
samples the motion at the player's time; undo keeps a copy that shares the keyframes (a keyframe
is replaced on change, never changed in place, so a snapshot costs microseconds at any length).
"""

from __future__ import annotations

import numpy as np

from app.core.document import Frame, MotionDocument, Snapshot
from robot.formats.motion_io import motion_document
from robot.model import RobotModel
from robot.motion import Keyframe, KeyframeMotion


def new_motion(robot: RobotModel) -> KeyframeMotion:
    """An empty-looking motion: one keyframe at 0 s with the robot's default posture."""
    return KeyframeMotion(robot.joint_names, [Keyframe(0.0, robot.default_posture.copy())],
                          robot.default_posture.copy(), robot=robot.name, name="untitled")


class KeyframeDocument(MotionDocument):
    motion_type = KeyframeMotion
    noun = "keyframe"
    kind = "keyframes"
    label = "keyframes"
    suffix = ".json"
    files = "Motions"
    learned_touches = True
    has_keyframes = True
    would_collide: frozenset[int] = frozenset()

    @property
    def revision(self) -> tuple[int, int]:
        return (self._replacements, self.motion.revision)

    @property
    def duration_s(self) -> float:
        return self.motion.duration_s

    def posture_at(self, t: float) -> np.ndarray:
        return self.motion.sample(t)

    def index_at(self, t: float) -> int | None:
        return self.motion.index_at(t)

    def set_posture(self, t: float, posture: np.ndarray) -> int:
        """Store ``posture`` (clamped) at ``t``, making a keyframe there if none; its index."""
        posture = self.robot.clamp(posture)
        index = self.motion.index_at(t)
        if index is None:
            return self.motion.add(Keyframe(t, posture))
        self.motion.set_posture(index, posture, np.ones(self.robot.n_joints, dtype=bool))
        return index

    def keyframes(self) -> KeyframeDocument:
        return self

    def oscillators(self):
        raise ValueError("The motion is a keyframe motion: oscillators belong to a CPG motion "
                         "(File → New CPG motion, or open a .cpg.json file)")

    # -- keyframe edits ------------------------------------------------------------------------

    def delete(self, index: int) -> None:
        if len(self.motion.keyframes) <= 1:
            raise ValueError("a motion keeps at least one keyframe")
        self.motion.remove(index)

    def duplicate(self, index: int, time_s: float) -> int:
        key = self.motion.keyframes[index]
        return self.motion.add(Keyframe(time_s, key.posture.copy(), key.mask.copy(), key.interpolation))

    def move(self, index: int, time_s: float) -> int:
        return self.motion.move(index, max(0.0, time_s))

    def set_interpolation(self, t: float, kind: str) -> None:
        """How the segment that starts at the keyframe at ``t`` is interpolated."""
        index = self.motion.index_at(t)
        if index is None:
            raise ValueError("No keyframe at the cursor: its segment's interpolation cannot be set")
        self.motion.set_interpolation(index, kind)

    def retime(self, start_s: float, end_s: float, new_end_s: float) -> None:
        self.motion.retime(start_s, end_s, new_end_s)

    def set_loop(self, loop: bool) -> None:
        self.motion.set_loop(loop)

    def set_speed(self, speed: float) -> None:
        self.motion.set_speed(speed)

    # -- undo ----------------------------------------------------------------------------------

    def snapshot(self) -> Snapshot:
        return Snapshot(self.kind, self.motion.shared_copy())

    def restore(self, snapshot: Snapshot) -> None:
        """The motion as ``snapshot`` has it: keyframes (shared), loop, duration and speed."""
        source = snapshot.motion
        self.motion.keyframes = list(source.keyframes)
        self.motion.loop = source.loop
        self.motion.duration_s = source.duration_s
        self.motion.speed = source.speed
        self.motion._touch()

    def same(self, a: Snapshot, b: Snapshot) -> bool:
        x, y = a.motion, b.motion
        if (x.loop, x.speed, x.start, len(x.keyframes)) != (y.loop, y.speed, y.start, len(y.keyframes)):
            return False
        if abs(x.duration_s - y.duration_s) > 1e-6:
            return False
        changed = [k for k, (p, q) in enumerate(zip(x.keyframes, y.keyframes, strict=True)) if p is not q]
        if not changed:
            return True  # the same keyframe objects: nothing to compare
        return KeyframeMotion(x.joint_names, [x.keyframes[k] for k in changed], x.rest_posture).equals(
            KeyframeMotion(y.joint_names, [y.keyframes[k] for k in changed], y.rest_posture), atol=0.0)

    # -- touches and playing -------------------------------------------------------------------

    def refuse_pattern(self) -> str | None:
        return None

    def play(self, clock_s: float, shown: np.ndarray) -> None:
        pass

    def pause(self) -> None:
        pass

    def rewind(self) -> None:
        pass

    def frame(self, t: float, clock_s: float) -> Frame:
        return Frame(t)

    def touch_event(self, kind: str, sensor: int, clock_s: float, shown: np.ndarray) -> None:
        return None  # its touches are completed patterns, read by the learned interpreter

    def poll(self, clock_s: float) -> None:
        return None

    # -- what the server and the files read ------------------------------------------------------

    def readout(self, t: float) -> str:
        index = self.motion.index_at(t)
        key = f"  keyframe {index + 1}/{len(self.motion.keyframes)}" if index is not None else ""
        return f"{t:6.3f} s / {self.motion.duration_s:.3f} s{key}"

    def still_copy(self) -> KeyframeMotion:
        """A copy of the motion that no edit changes (what a server play or a save reads)."""
        return self.motion.copy()

    @staticmethod
    def json_of(motion: KeyframeMotion, digits: int | None = None) -> dict:
        return motion_document(motion, digits=digits)

    @staticmethod
    def named_for(motion: KeyframeMotion, robot_name: str) -> KeyframeMotion:
        motion.robot = robot_name
        return motion

    @staticmethod
    def same_motion(a: KeyframeMotion, b: KeyframeMotion, atol: float) -> bool:
        return a.equals(b, atol=atol) and abs(a.speed - b.speed) < 1e-9

    def describe(self) -> tuple[str, int]:
        return self.kind, len(self.motion.keyframes)

