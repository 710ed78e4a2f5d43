"""Write the servo mapping into a robot.toml without disturbing the rest of it.  Qt-free.

``tomllib`` reads TOML but cannot write it, and a rewrite from a dict would lose the user's
comments, order and other tables; so the text is edited surgically: in ``[hardware.servos]`` the
inline table of each joint given is replaced (its line's indentation and trailing comment kept:
such a comment names the joint or its servo, e.g. ``# left elbow``) or a line is appended after the
table's last entry; in ``[hardware]`` a key's value is replaced or the key appended.  A ``[hardware]``
line's trailing comment describes its value (``ticks_per_turn = 4096  # DYNAMIXEL resolution``), so
it is dropped when the value changes or the protocol does (it described the old bus); comments on
lines of their own are always kept.  A missing table is added (``[hardware]`` at the end, ``[hardware.servos]`` after
``[hardware]``).  Two joints never share a servo: another joint whose line names the id of a servo
written is commented out (its line kept after ``# ``, with why), so the file cannot drive one servo
as two joints; the backend then says that joint has no servo until it is set up.  The result is
parsed again and must say what was written; the file is replaced atomically (temporary file,
fsync, rename).
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

from robot.description import ServoSpec
from robot.formats.atomic import write_atomic

_HEADER = re.compile(r"^\s*\[\[?\s*([^\]]+?)\s*\]\]?\s*(#.*)?$")
_KEY = r'(?:"(?P<quoted>[^"\\]*)"|(?P<bare>[A-Za-z0-9_-]+))'
_ENTRY = re.compile(r"^(?P<head>\s*" + _KEY + r"\s*=\s*)(?P<value>.*?)(?P<tail>\s*(#.*)?)$")
_INLINE = re.compile(r"^(?P<head>\s*" + _KEY + r"\s*=\s*)\{[^}]*\}(?P<tail>.*)$")
_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(name: str) -> str:
    return name if _BARE.match(name) else '"' + name.replace('"', '\\"') + '"'


def _number(value: float) -> str:
    text = f"{value:.6f}".rstrip("0")
    return text + "0" if text.endswith(".") else text


def servo_line(spec: ServoSpec) -> str:
    """The inline table of one servo, as robot.toml writes it."""
    return f"{{ id = {spec.id}, offset_rad = {_number(spec.offset_rad)}, direction = {spec.direction} }}"


def _tables(lines: list[str]) -> list[tuple[str, int, int]]:
    """(table name, header line, line after its last) for each table header in ``lines``."""
    heads = [(m.group(1).replace(" ", ""), k) for k, line in enumerate(lines) if (m := _HEADER.match(line))]
    return [(name, start, heads[i + 1][1] if i + 1 < len(heads) else len(lines))
            for i, (name, start) in enumerate(heads)]


def _span(lines: list[str], name: str) -> tuple[int, int] | None:
    found = [(start, end) for table, start, end in _tables(lines) if table == name]
    return found[0] if found else None


def _last_entry(lines: list[str], start: int, end: int) -> int:
    """The line after the table's last non-blank, non-comment line (new keys go there)."""
    last = start
    for k in range(start + 1, end):
        text = lines[k].strip()
        if text and not text.startswith("#"):
            last = k
    return last + 1


def _entry_name(match: re.Match) -> str:
    return match.group("quoted") if match.group("quoted") is not None else match.group("bare")


def sharing(text: str, servos: dict[str, ServoSpec]) -> dict[str, tuple[int, str]]:
    """The joints of ``text``'s ``[hardware.servos]`` not in ``servos`` whose servo id one of
    ``servos`` takes: joint -> (id, the joint given that id)."""
    given = {spec.id: joint for joint, spec in servos.items()}
    named = tomllib.loads(text).get("hardware", {}).get("servos", {}) if text.strip() else {}
    return {joint: (entry["id"], given[entry["id"]]) for joint, entry in named.items()
            if joint not in servos and isinstance(entry, dict) and entry.get("id") in given}


def update_text(text: str, servos: dict[str, ServoSpec], hardware: dict[str, object] | None = None) -> str:
    """``text`` with the servos (joint -> spec) and the ``[hardware]`` keys given written in, and
    the lines of other joints naming their ids commented out (``sharing``)."""
    shared = sharing(text, servos)
    lines = text.splitlines()
    for table, _start, _end in _tables(lines):
        if table.startswith("hardware.servos."):
            raise ValueError(f"[{table}]: write each servo as an inline table in [hardware.servos] "
                             "(joint = { id = 1, offset_rad = 0.0, direction = 1 }) for the setup to edit it")
    if _span(lines, "hardware") is None:
        lines += ["", "[hardware]"]
    before = tomllib.loads(text).get("hardware", {}) if text.strip() else {}
    new_bus = "protocol" in (hardware or {}) and before.get("protocol", "ascii") != hardware["protocol"]
    for key, value in (hardware or {}).items():
        start, end = _span(lines, "hardware")
        rendered = f'"{value}"' if isinstance(value, str) else str(value)
        for k in range(start + 1, end):
            m = _ENTRY.match(lines[k])
            if m and _entry_name(m) == key:
                stale = new_bus or before.get(key) != value  # the comment described the old value or bus
                lines[k] = m.group("head") + rendered + ("" if stale else m.group("tail"))
                break
        else:
            lines.insert(_last_entry(lines, start, end), f"{_key(key)} = {rendered}")
    if servos and _span(lines, "hardware.servos") is None:
        start, end = _span(lines, "hardware")
        at = _last_entry(lines, start, end)
        lines[at:at] = ["", "[hardware.servos]"]
    for joint, spec in servos.items():
        start, end = _span(lines, "hardware.servos")
        for k in range(start + 1, end):
            m = _INLINE.match(lines[k])
            if m and _entry_name(m) == joint:
                lines[k] = m.group("head") + servo_line(spec) + m.group("tail")
                break
            m = _ENTRY.match(lines[k])
            if m and _entry_name(m) == joint:
                raise ValueError(f"[hardware.servos].{joint}: expected an inline table on one line, "
                                 f"found {lines[k].strip()!r}")
        else:
            lines.insert(_last_entry(lines, start, end), f"{_key(joint)} = {servo_line(spec)}")
    if shared:
        start, end = _span(lines, "hardware.servos")
        for k in range(start + 1, end):
            m = _ENTRY.match(lines[k])
            if m and _entry_name(m) in shared:
                servo_id, taker = shared[_entry_name(m)]
                lines[k] = f"# {lines[k].strip()}  # servo {servo_id} drives {taker}: set this joint up again"
    new = "\n".join(lines) + "\n"
    _check(new, servos, hardware or {})
    left = set(tomllib.loads(new).get("hardware", {}).get("servos", {})) & set(shared)
    if left:
        raise ValueError(f"[hardware.servos]: {', '.join(sorted(left))} still name a servo written for another "
                         "joint (not on a line of its own?)")
    return new


def _check(text: str, servos: dict[str, ServoSpec], hardware: dict[str, object]) -> None:
    parsed = tomllib.loads(text).get("hardware", {})
    for key, value in hardware.items():
        if parsed.get(key) != value:
            raise ValueError(f"[hardware].{key}: wrote {value!r}, reads back {parsed.get(key)!r}")
    for joint, spec in servos.items():
        entry = parsed.get("servos", {}).get(joint, {})
        if (entry.get("id"), entry.get("direction")) != (spec.id, spec.direction) or \
                abs(entry.get("offset_rad", 0.0) - spec.offset_rad) > 1e-6:
            raise ValueError(f"[hardware.servos].{joint}: wrote {servo_line(spec)}, reads back {entry}")


def write_servos(path: str | Path, servos: dict[str, ServoSpec],
                 hardware: dict[str, object] | None = None) -> dict[str, tuple[int, str]]:
    """Edit the robot.toml at ``path`` in place (atomically); a missing file is created.  Returns
    the joints whose line was commented out (``sharing``)."""
    path = Path(path)
    text = path.read_text(encoding="utf-8") if path.exists() else ""
    shared = sharing(text, servos)
    write_atomic(path, update_text(text, servos, hardware))
    return shared
