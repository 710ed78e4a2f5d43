"""The bus-servo humanoid presets' shared generator: the ROBOTIS OP3's 20-joint layout and cuboid
links (``op3/generate.py``, read, never changed) with another bus's servos: its protocol, baud
rate and resolution in robot.toml ``[hardware]``, its torque and speed in the actuators, and every
joint range cut to the servo's travel around its centre tick (0 rad with offset 0).

Each preset's own ``generate.py`` names its servos and calls ``write``; a test checks that the
committed files are what it writes.  UNTESTED ON HARDWARE: ``main.py setup-servos`` sets ids,
zeros and directions first (a zero moved by an offset also moves the travel the range was cut to).
"""

from __future__ import annotations

import importlib.util
import re
from dataclasses import dataclass
from pathlib import Path

OP3_GENERATOR = Path(__file__).resolve().parent / "op3" / "generate.py"


def _op3():
    spec = importlib.util.spec_from_file_location("op3_generate", OP3_GENERATOR)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@dataclass(frozen=True)
class BusPreset:
    """One preset: ``name`` (its folder), ``title``, the bus (``protocol``, ``baud``,
    ``ticks_per_turn`` with a comment saying which servos), the servos' ``travel_deg`` (either
    side of the centre), ``stall_torque_nm`` and ``no_load_speed_rad_s``."""

    name: str
    title: str
    protocol: str
    baud: int
    ticks_per_turn: int
    ticks_comment: str
    travel_deg: float
    stall_torque_nm: float
    no_load_speed_rad_s: float


def _once(text: str, old: str, new: str) -> str:
    """``text`` with ``old`` (which must occur exactly once: a changed OP3 file fails here) replaced."""
    if text.count(old) != 1:
        raise ValueError(f"op3/generate.py's output no longer has {old!r} exactly once")
    return text.replace(old, new)


def _cut(match: re.Match, travel_deg: float) -> str:
    limit = min(float(match.group(1)), travel_deg)
    return f'range="{-limit:g} {limit:g}"'


def robot_xml(preset: BusPreset) -> str:
    op3 = _op3()
    text = op3.robot_xml()
    text = _once(text, f"<!-- {op3.TITLE}.", f"<!-- {preset.title}.")
    text = _once(text, '<mujoco model="op3">', f'<mujoco model="{preset.name}">')
    damping = round(op3.STALL_TORQUE_NM / op3.NO_LOAD_SPEED_RAD_S, 3)
    text = _once(text, f'<joint damping="{damping}"',
                 f'<joint damping="{round(preset.stall_torque_nm / preset.no_load_speed_rad_s, 3)}"')
    text = text.replace(f'forcerange="-{op3.STALL_TORQUE_NM:g} {op3.STALL_TORQUE_NM:g}"',
                        f'forcerange="-{preset.stall_torque_nm:g} {preset.stall_torque_nm:g}"')
    return re.sub(r'range="-([0-9.]+) \1"', lambda m: _cut(m, preset.travel_deg), text)


def robot_toml(preset: BusPreset) -> str:
    op3 = _op3()
    text = op3.robot_toml()
    text = _once(text, f"# {op3.TITLE}.", f"# {preset.title}.")
    text = _once(text, 'name = "op3"', f'name = "{preset.name}"')
    text = _once(text, f'title = "{op3.TITLE}"', f'title = "{preset.title}"')
    text = _once(text, "The OP3's left and right axes", "The OP3 layout's left and right axes")
    text = _once(text, "(the OP3 has no skin: these are on-screen)", "(no skin: these are on-screen)")
    text = _once(text, 'protocol = "dynamixel"', f'protocol = "{preset.protocol}"')
    text = _once(text, "baud = 1000000", f"baud = {preset.baud}")
    text = _once(text, "ticks_per_turn = 4096  # XM430-W350",
                 f"ticks_per_turn = {preset.ticks_per_turn}  # {preset.ticks_comment}")
    return _once(text, "# ids as ROBOTIS numbers them;", "# ids as ROBOTIS numbers the OP3's;")


def write(preset: BusPreset, folder: Path) -> None:
    (folder / "robot.xml").write_text(robot_xml(preset))
    (folder / "robot.toml").write_text(robot_toml(preset))
