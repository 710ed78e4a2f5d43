"""The robot.toml sidecar: parsed and validated against the joints and cuboids of the MJCF.

Every error names the file, the TOML key (``[groups].right_arm[2]``) and what was expected.
See docs/robot-description.md for the format.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from robot.errors import RobotDescriptionError
from robot.faces import FACES
from robot.formats.regular_files import open_regular

SUPPORTED_FORMAT_VERSION = 1
SENSOR_KINDS = ("faces", "skin")


@dataclass(frozen=True)
class SkinPatch:
    """One numbered skin sensor as written in the sidecar: on ``face`` of cuboid ``part``."""

    id: int
    name: str
    part: str
    face: str
    at: tuple[float, float]


@dataclass(frozen=True)
class ServoSpec:
    """Hardware mapping of one joint: bus id, offset added to the model angle, and direction."""

    joint: str
    id: int
    offset_rad: float = 0.0
    direction: int = 1


@dataclass
class Sidecar:
    """What robot.toml says, checked for form; cross-checked with the MJCF by ``validate``."""

    path: Path | None
    title: str = ""
    groups: dict[str, list[str]] = field(default_factory=dict)
    mirror_pairs: list[tuple[str, str, int]] = field(default_factory=list)
    mirror_negate: list[str] = field(default_factory=list)
    default_posture_rad: dict[str, float] = field(default_factory=dict)
    sensor_kind: str = "faces"
    skin: list[SkinPatch] = field(default_factory=list)
    patch_size_m: tuple[float, float] = (0.02, 0.02)
    raw_max: int = 1023
    threshold_fraction: float = 0.2
    protocol: str = "ascii"
    baud: int = 115200
    ticks_per_turn: int = 4096  # DYNAMIXEL X series
    servos: dict[str, ServoSpec] = field(default_factory=dict)

    def error(self, where: str, expected: str) -> RobotDescriptionError:
        return RobotDescriptionError(self.path, where, expected)


def _expect(sidecar: Sidecar, value: Any, kind: type | tuple[type, ...], where: str, what: str) -> Any:
    if isinstance(value, bool) and bool not in (kind if isinstance(kind, tuple) else (kind,)):
        raise sidecar.error(where, f"expected {what}, found {value!r}")
    if not isinstance(value, kind):
        raise sidecar.error(where, f"expected {what}, found {value!r}")
    return value


def _number(sidecar: Sidecar, value: Any, where: str) -> float:
    _expect(sidecar, value, (int, float), where, "a number")
    try:
        number = float(value)
    except OverflowError:  # a TOML integer beyond the float range
        number = math.inf
    if not math.isfinite(number):
        found = value if isinstance(value, float) else "an integer beyond the float range"
        raise sidecar.error(where, f"expected a finite number, found {found}")
    return number


def read_sidecar(path: Path | None) -> Sidecar:
    """Parse robot.toml (or return the defaults when ``path`` is None)."""
    sidecar = Sidecar(path=path)
    if path is None:
        return sidecar
    try:
        with open_regular(path, "r", encoding="utf-8") as f:
            data = tomllib.loads(f.read())
    except FileNotFoundError:
        raise RobotDescriptionError(path, "file", "not found") from None
    except UnicodeDecodeError as exc:
        raise RobotDescriptionError(path, f"byte {exc.start}", "expected UTF-8 text") from None
    except tomllib.TOMLDecodeError as exc:
        raise RobotDescriptionError(path, "TOML", str(exc)) from None
    except ValueError as exc:  # an integer with more digits than Python converts
        raise RobotDescriptionError(path, "TOML", f"not usable ({exc})") from None
    except RecursionError:
        raise RobotDescriptionError(path, "TOML", "nested too deeply") from None
    except OSError as exc:
        raise RobotDescriptionError(path, "file", f"cannot be read ({exc.strerror or exc})") from None

    known = {"robot", "groups", "mirror", "default_posture_deg", "sensors", "hardware"}
    for key in data:
        if key not in known:
            raise sidecar.error(f"[{key}]", f"unknown table; expected one of {sorted(known)}")

    info = _expect(sidecar, data.get("robot", {}), dict, "[robot]", "a table")
    version = info.get("format_version", SUPPORTED_FORMAT_VERSION)
    _expect(sidecar, version, int, "[robot].format_version", "an integer")
    if version > SUPPORTED_FORMAT_VERSION:
        raise sidecar.error(
            "[robot].format_version",
            f"version {version} is newer than this program reads ({SUPPORTED_FORMAT_VERSION}); update it",
        )
    sidecar.title = str(info.get("title", info.get("name", "")))

    groups = _expect(sidecar, data.get("groups", {}), dict, "[groups]", "a table of joint lists")
    for group, joints in groups.items():
        _expect(sidecar, joints, list, f"[groups].{group}", "a list of joint names")
        for k, joint in enumerate(joints):
            _expect(sidecar, joint, str, f"[groups].{group}[{k}]", "a joint name")
        sidecar.groups[group] = list(joints)

    mirror = _expect(sidecar, data.get("mirror", {}), dict, "[mirror]", "a table")
    for k, pair in enumerate(_expect(sidecar, mirror.get("pairs", []), list, "[mirror].pairs", "a list")):
        where = f"[mirror].pairs[{k}]"
        if not (isinstance(pair, list) and len(pair) == 3 and all(isinstance(x, str) for x in pair[:2])):
            raise sidecar.error(where, f'expected ["right joint", "left joint", sign], found {pair!r}')
        if pair[2] not in (1, -1) or isinstance(pair[2], bool):
            raise sidecar.error(where, f"expected sign 1 or -1, found {pair[2]!r}")
        sidecar.mirror_pairs.append((pair[0], pair[1], int(pair[2])))
    for k, joint in enumerate(_expect(sidecar, mirror.get("negate", []), list, "[mirror].negate", "a list")):
        sidecar.mirror_negate.append(_expect(sidecar, joint, str, f"[mirror].negate[{k}]", "a joint name"))

    posture = _expect(sidecar, data.get("default_posture_deg", {}), dict, "[default_posture_deg]", "a table")
    for joint, value in posture.items():
        sidecar.default_posture_rad[joint] = math.radians(_number(sidecar, value, f"[default_posture_deg].{joint}"))

    _read_sensors(sidecar, _expect(sidecar, data.get("sensors", {}), dict, "[sensors]", "a table"))
    _read_hardware(sidecar, _expect(sidecar, data.get("hardware", {}), dict, "[hardware]", "a table"))
    return sidecar


def _read_sensors(sidecar: Sidecar, sensors: dict) -> None:
    kind = sensors.get("kind", "faces")
    if kind not in SENSOR_KINDS:
        raise sidecar.error("[sensors].kind", f"expected one of {SENSOR_KINDS}, found {kind!r}")
    sidecar.sensor_kind = kind
    if "patch_size_m" in sensors:
        size = _expect(sidecar, sensors["patch_size_m"], list, "[sensors].patch_size_m", "[width, height]")
        if len(size) != 2:
            raise sidecar.error("[sensors].patch_size_m", f"expected [width, height], found {size!r}")
        sidecar.patch_size_m = (
            _number(sidecar, size[0], "[sensors].patch_size_m[0]"),
            _number(sidecar, size[1], "[sensors].patch_size_m[1]"),
        )
    sidecar.raw_max = int(_number(sidecar, sensors.get("raw_max", 1023), "[sensors].raw_max"))
    sidecar.threshold_fraction = _number(
        sidecar, sensors.get("threshold_fraction", 0.2), "[sensors].threshold_fraction"
    )
    if kind == "faces":
        return
    ids: set[int] = set()
    names: set[str] = set()
    for k, patch in enumerate(_expect(sidecar, sensors.get("skin", []), list, "[sensors].skin", "a list")):
        where = f"[sensors].skin[{k}]"
        _expect(sidecar, patch, dict, where, "a table {id, name, part, face, at}")
        for key in ("id", "name", "part", "face"):
            if key not in patch:
                raise sidecar.error(where, f"missing '{key}'")
        sensor_id = _expect(sidecar, patch["id"], int, f"{where}.id", "an integer id")
        name = _expect(sidecar, patch["name"], str, f"{where}.name", "a name")
        face = patch["face"]
        if not isinstance(face, str) or face not in FACES:
            raise sidecar.error(f"{where}.face", f"expected one of {list(FACES)}, found {face!r}")
        at = patch.get("at", [0.0, 0.0])
        if not (isinstance(at, list) and len(at) == 2):
            raise sidecar.error(f"{where}.at", f"expected [u, v] in [-1, 1], found {at!r}")
        u, v = (_number(sidecar, x, f"{where}.at") for x in at)
        if not (-1 <= u <= 1 and -1 <= v <= 1):
            raise sidecar.error(f"{where}.at", f"expected [u, v] in [-1, 1], found {at!r}")
        if sensor_id in ids:
            raise sidecar.error(f"{where}.id", f"id {sensor_id} is used twice")
        if name in names:
            raise sidecar.error(f"{where}.name", f"name {name!r} is used twice")
        ids.add(sensor_id)
        names.add(name)
        sidecar.skin.append(SkinPatch(sensor_id, name, str(patch["part"]), face, (u, v)))


def _read_hardware(sidecar: Sidecar, hardware: dict) -> None:
    sidecar.protocol = str(hardware.get("protocol", "ascii"))
    sidecar.baud = int(_number(sidecar, hardware.get("baud", 115200), "[hardware].baud"))
    sidecar.ticks_per_turn = int(_number(sidecar, hardware.get("ticks_per_turn", 4096), "[hardware].ticks_per_turn"))
    if sidecar.ticks_per_turn < 16:
        raise sidecar.error("[hardware].ticks_per_turn", f"expected a servo resolution, found {sidecar.ticks_per_turn}")
    servos = _expect(sidecar, hardware.get("servos", {}), dict, "[hardware.servos]", "a table")
    for joint, spec in servos.items():
        where = f"[hardware.servos].{joint}"
        _expect(sidecar, spec, dict, where, "a table {id, offset_rad, direction}")
        if "id" not in spec:
            raise sidecar.error(where, "missing 'id'")
        direction = spec.get("direction", 1)
        if direction not in (1, -1) or isinstance(direction, bool):
            raise sidecar.error(f"{where}.direction", f"expected 1 or -1, found {direction!r}")
        sidecar.servos[joint] = ServoSpec(
            joint=joint,
            id=_expect(sidecar, spec["id"], int, f"{where}.id", "an integer servo id"),
            offset_rad=_number(sidecar, spec.get("offset_rad", 0.0), f"{where}.offset_rad"),
            direction=int(direction),
        )


def validate(sidecar: Sidecar, joint_names: list[str], limits: dict[str, tuple[float, float]],
             part_names: list[str]) -> None:
    """Cross-check the sidecar with the compiled model's joints, limits and cuboid names."""
    known = set(joint_names)

    def joint(name: str, where: str) -> None:
        if name not in known:
            raise sidecar.error(where, f"expected a joint of the robot model, found {name!r} "
                                       f"(joints: {', '.join(joint_names)})")

    seen: dict[str, str] = {}
    for group, joints in sidecar.groups.items():
        for k, name in enumerate(joints):
            joint(name, f"[groups].{group}[{k}]")
            if name in seen:
                raise sidecar.error(f"[groups].{group}[{k}]", f"joint {name!r} is already in group {seen[name]!r}")
            seen[name] = group
    for k, (right, left, _) in enumerate(sidecar.mirror_pairs):
        joint(right, f"[mirror].pairs[{k}][0]")
        joint(left, f"[mirror].pairs[{k}][1]")
    for k, name in enumerate(sidecar.mirror_negate):
        joint(name, f"[mirror].negate[{k}]")
    for name, angle in sidecar.default_posture_rad.items():
        joint(name, f"[default_posture_deg].{name}")
        lo, hi = limits[name]
        if not lo - 1e-9 <= angle <= hi + 1e-9:
            raise sidecar.error(
                f"[default_posture_deg].{name}",
                f"{math.degrees(angle):g} deg is outside the joint range "
                f"[{math.degrees(lo):g}, {math.degrees(hi):g}] deg",
            )
    for name in sidecar.servos:
        joint(name, f"[hardware.servos].{name}")
    parts = set(part_names)
    for k, patch in enumerate(sidecar.skin):
        if patch.part not in parts:
            raise sidecar.error(f"[sensors].skin[{k}].part",
                                f"expected a cuboid of the model, found {patch.part!r} "
                                f"(cuboids: {', '.join(part_names)})")
