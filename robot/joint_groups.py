"""Slider groups and left/right mirror pairs inferred from joint names and the kinematic tree, for
robots whose robot.toml does not give them.  Qt-free.

Sides come from names: ``left``/``right`` anywhere (any case), ``_l``/``_r`` or ``l_``/``r_``,
and ``L``/``R`` before the rest of the name (``RshoulderPitch``); a joint is paired only when
swapping its side gives another joint of the robot.  The sign of a pair follows from the joints'
axes reflected through the robot's sagittal plane (the plane between the paired joints).
Groups: a sided joint belongs to the limb of its topmost sided ancestor, an arm or a leg (by the
limb's name, else a leg when the limb reaches down to the robot's lowest point); a joint with no
side is in ``head`` when it carries the robot's highest point and no limb, else in ``torso``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import mujoco
import numpy as np

from robot.skin_fit import geom_reach

GROUP_ORDER = ("head", "torso", "right_arm", "left_arm", "right_leg", "left_leg", "arm", "body")
LEG_WORDS = ("hip", "knee", "ankle", "leg", "thigh", "shin", "foot", "toe", "calf")
ARM_WORDS = ("shoulder", "elbow", "wrist", "arm", "hand", "finger", "grip", "claw")
HEAD_WORDS = ("head", "neck")
TORSO_WORDS = ("torso", "waist", "abdomen", "chest", "spine", "trunk", "pelvis")
LEG_REACH = 0.2  # a limb is a leg when it reaches the lowest 20 % of the robot's height

_SWAPS = {"left": "right", "right": "left", "Left": "Right", "Right": "Left", "LEFT": "RIGHT", "RIGHT": "LEFT",
          "l": "r", "r": "l", "L": "R", "R": "L"}
_SIDE_PATTERNS = (
    re.compile(r"(left|right|Left|Right|LEFT|RIGHT)"),
    re.compile(r"(?:^|_)([lrLR])(?:_|$)"),
    re.compile(r"^([LR])(?=[A-Za-z0-9])"),
    re.compile(r"(?<=[a-z0-9])([LR])$"),
)


@dataclass
class JointLayout:
    """Groups (display order), mirror pairs (right, left, sign) and the centre joints to negate."""

    groups: dict[str, list[str]] = field(default_factory=dict)
    mirror_pairs: list[tuple[str, str, int]] = field(default_factory=list)
    mirror_negate: list[str] = field(default_factory=list)

    def to_toml(self) -> str:
        """The layout as robot.toml tables, to copy into a sidecar."""
        lines = ["[groups]"]
        lines += [f"{group} = [{', '.join(_quote(j) for j in joints)}]" for group, joints in self.groups.items()]
        lines += ["", "[mirror]", "pairs = ["]
        lines += [f"  [{_quote(r)}, {_quote(l_)}, {s}]," for r, l_, s in self.mirror_pairs]
        lines += ["]", f"negate = [{', '.join(_quote(j) for j in self.mirror_negate)}]"]
        return "\n".join(lines) + "\n"


def _quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def side_partner(name: str, names: set[str]) -> tuple[str, str] | None:
    """(side 'left' or 'right', partner joint name) when ``name`` names a side and the partner exists."""
    for pattern in _SIDE_PATTERNS:
        for match in pattern.finditer(name):
            token = match.group(1)
            partner = name[:match.start(1)] + _SWAPS[token] + name[match.end(1):]
            if partner != name and partner in names:
                return ("left" if token.lower().startswith("l") else "right"), partner
    return None


def _has_word(name: str, words: tuple[str, ...]) -> bool:
    lower = name.lower()
    return any(w in lower for w in words)


def infer_layout(m: mujoco.MjModel, joints: list[int], names: list[str], qpos: np.ndarray) -> JointLayout:
    """Groups and mirror pairs of the hinge ``joints`` (ids, with ``names``) at pose ``qpos``."""
    data = mujoco.MjData(m)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(m, data)
    known = set(names)
    side: dict[str, str] = {}
    pairs: list[tuple[str, str]] = []
    for name in names:
        found = side_partner(name, known)
        if found is None:
            continue
        side[name] = found[0]
        if found[0] == "right" and side_partner(found[1], known) == ("left", name):
            pairs.append((name, found[1]))
    by_name = dict(zip(names, joints, strict=True))

    # the sagittal plane: its normal runs from the right joints to the left ones
    lateral = np.array([0.0, 1.0, 0.0])
    if pairs:
        spread = sum(data.xanchor[by_name[left]] - data.xanchor[by_name[right]] for right, left in pairs)
        if np.linalg.norm(spread) > 1e-6:
            lateral = spread / np.linalg.norm(spread)
    reflect = np.eye(3) - 2 * np.outer(lateral, lateral)
    layout = JointLayout()
    for right, left in pairs:
        mirrored = -reflect @ data.xaxis[by_name[right]]  # a reflection turns a rotation's sense
        layout.mirror_pairs.append((right, left, 1 if data.xaxis[by_name[left]] @ mirrored > 0 else -1))
    for name in names:
        if name not in side:
            axis = data.xaxis[by_name[name]]
            if axis @ reflect @ axis > 0:
                layout.mirror_negate.append(name)
    layout.groups = _groups(m, data, joints, names, side)
    return layout


def _groups(m: mujoco.MjModel, data: mujoco.MjData, joints: list[int], names: list[str],
            side: dict[str, str]) -> dict[str, list[str]]:
    parent = m.body_parentid
    low = np.full(m.nbody, np.inf)
    high = np.full(m.nbody, -np.inf)
    down = np.array([0.0, 0.0, -1.0])
    for g in range(m.ngeom):
        body = int(m.geom_bodyid[g])
        if body == 0 or m.geom_type[g] in (mujoco.mjtGeom.mjGEOM_PLANE, mujoco.mjtGeom.mjGEOM_HFIELD):
            continue
        rotation = data.xmat[body].reshape(3, 3)
        reach = geom_reach(m, g, np.stack((rotation.T @ down, -(rotation.T @ down))))
        low[body] = min(low[body], data.xpos[body][2] - reach[0])
        high[body] = max(high[body], data.xpos[body][2] + reach[1])
    for body in range(m.nbody - 1, 0, -1):  # children come after their parents
        low[parent[body]] = min(low[parent[body]], low[body])
        high[parent[body]] = max(high[parent[body]], high[body])
    lowest, highest = low[0], high[0]
    height = max(highest - lowest, 1e-6)

    def ancestors(body: int) -> list[int]:
        chain = []
        while body > 0:
            chain.append(body)
            body = int(parent[body])
        return chain

    sided_bodies = {int(m.jnt_bodyid[j]): n for j, n in zip(joints, names, strict=True) if n in side}
    group_of = {}
    for j, name in zip(joints, names, strict=True):
        body = int(m.jnt_bodyid[j])
        limb_root = next((sided_bodies[b] for b in reversed(ancestors(body)) if b in sided_bodies), None)
        if limb_root is not None:
            if _has_word(limb_root, LEG_WORDS):
                kind = "leg"
            elif _has_word(limb_root, ARM_WORDS):
                kind = "arm"
            else:
                root_body = int(m.jnt_bodyid[joints[names.index(limb_root)]])
                kind = "leg" if low[root_body] <= lowest + LEG_REACH * height else "arm"
            group_of[name] = f"{side[limb_root]}_{kind}"
        elif not side:
            group_of[name] = "arm" if any(_has_word(n, ARM_WORDS) for n in names) else "body"
        elif _has_word(name, HEAD_WORDS):
            group_of[name] = "head"
        elif _has_word(name, TORSO_WORDS):
            group_of[name] = "torso"
        else:
            carries_limb = any(b in sided_bodies and body in ancestors(b) for b in sided_bodies)
            carries_top = high[body] >= highest - 0.02 * height
            group_of[name] = "head" if carries_top and not carries_limb else "torso"
    groups: dict[str, list[str]] = {}
    for group in sorted(set(group_of.values()), key=lambda g: (GROUP_ORDER + (g,)).index(g)):
        groups[group] = [n for n in names if group_of[n] == group]
    return groups
