"""Meanings import/export files (JSON or CSV by suffix), read in a streaming way.  Qt-free.

JSON: ``{"format": "touchmotion.meanings", "version": 1, "user": ..., "robots": {name: {"joints": [...],
"sensors": [...]}}, "examples": [{"robot", "motion", "keyframe_time_s", "created", "touch", "context",
"delta"}, ...]}``, one example per line.  CSV: a header ``robot,motion,keyframe_time_s,created,touch,
context,delta`` with the three vectors as JSON arrays.

Reading hands the examples over in batches as they are parsed (``add``), so a 100k-example file
never exists as Python lists of floats all at once.  Every problem raises ``MeaningStoreError``
naming the file, the line or element, and what was expected.
"""

from __future__ import annotations

import csv
import io
import json
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from interpret.taught_example import Example, MeaningStoreError, magnitude_problem
from robot.formats.atomic import write_atomic
from robot.formats.regular_files import open_regular

FORMAT_NAME = "touchmotion.meanings"
FORMAT_VERSION = 1
CSV_COLUMNS = ["robot", "motion", "keyframe_time_s", "created", "touch", "context", "delta"]
BATCH = 1000
_EXAMPLE = object()  # what the JSON decoder keeps in place of an example it has handed over


def write_meanings(path: str | Path, user: str, examples: list[Example],
                   robots: dict[str, tuple[list[str], list[str]]]) -> int:
    """Write ``examples`` atomically as JSON (default) or CSV (``.csv``); returns the count."""
    path = Path(path)
    if path.suffix.lower() == ".csv":
        out = io.StringIO()
        writer = csv.writer(out, lineterminator="\n")
        writer.writerow(CSV_COLUMNS)
        for e in examples:
            writer.writerow([e.robot, e.motion, "" if e.keyframe_time_s is None else e.keyframe_time_s, e.created,
                             json.dumps(e.touch.tolist()), json.dumps(e.context.tolist()),
                             json.dumps(e.delta.tolist())])
        text = out.getvalue()
    else:
        text = json_text(user, [example_line(e) for e in examples], robots)
    write_atomic(path, text)
    return len(examples)


def example_line(example: Example) -> str:
    """One example as the JSON file holds it (one line), for ``json_text``."""
    e = example
    return json.dumps({"robot": e.robot, "motion": e.motion, "keyframe_time_s": e.keyframe_time_s,
                       "created": e.created, "touch": e.touch.tolist(), "context": e.context.tolist(),
                       "delta": e.delta.tolist()})


def json_text(user: str, lines: list[str], robots: dict[str, tuple[list[str], list[str]]]) -> str:
    """A JSON meanings file of the examples ``lines`` (``example_line``): a writer that keeps
    the lines of what it wrote before formats each example once."""
    head = {"format": FORMAT_NAME, "version": FORMAT_VERSION, "user": user,
            "robots": {name: {"joints": joints, "sensors": sensors} for name, (joints, sensors) in robots.items()}}
    return json.dumps(head)[:-1] + ', "examples": [\n' + ",\n".join(lines) + "\n]}\n"


def read_meanings(path: Path, add: Callable[[list[Example]], None]
                  ) -> tuple[str | None, dict[str, tuple[list[str], list[str]]], int]:
    """Parse a meanings file, calling ``add(batch)`` with its examples in order.

    Returns (the file's user or None, {robot: (joints, sensors)}, the number of examples).
    """
    try:
        with open_regular(path, "r", encoding="utf-8", newline="") as f:
            if path.suffix.lower() == ".csv":
                return None, {}, _read_csv(path, f, add)
            return _read_json(path, _JsonStream(path, f), add)
    except UnicodeDecodeError:
        raise MeaningStoreError(path, "file", "expected UTF-8 text") from None
    except OSError as exc:
        raise MeaningStoreError(path, "file", f"cannot be read ({exc.strerror or exc})") from None


def _vector(path: Path, where: str, value: Any) -> np.ndarray:
    if isinstance(value, str):
        try:
            value = json.loads(value)
        except (ValueError, RecursionError):
            raise MeaningStoreError(path, where, f"expected a JSON array of numbers, found {value[:40]!r}") from None
    if not isinstance(value, list):
        raise MeaningStoreError(path, where, f"expected an array of numbers, found {type(value).__name__}")
    try:
        array = np.array(value)
    except (ValueError, OverflowError, RecursionError):
        array = np.array([], dtype=object)
    if array.ndim != 1 or array.dtype.kind not in "if" or (array.size == 0 and value):
        raise MeaningStoreError(path, where, "expected a flat array of numbers")
    try:
        array = array.astype(float)
    except OverflowError:
        raise MeaningStoreError(path, where, "expected numbers a float can hold") from None
    if not np.all(np.isfinite(array)):
        raise MeaningStoreError(path, where, "expected finite numbers (found NaN or infinity)")
    return array


def _number(path: Path, where: str, value: Any, default: float | None) -> float | None:
    if value is None or value == "":
        return default
    if isinstance(value, bool):
        raise MeaningStoreError(path, where, f"expected a number, found {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError, OverflowError):
        raise MeaningStoreError(path, where, f"expected a number, found {str(value)[:40]!r}") from None
    if not math.isfinite(number):
        raise MeaningStoreError(path, where, f"expected a finite number, found {value!r}")
    return number


def _text(path: Path, where: str, value: Any) -> str:
    if value is None:
        return ""
    if not isinstance(value, str):
        raise MeaningStoreError(path, where, f"expected text, found {type(value).__name__}")
    try:
        value.encode("utf-8")
    except UnicodeEncodeError:
        raise MeaningStoreError(path, where, "expected text (found an unpaired surrogate escape)") from None
    return value


def parse_example(path: Path, where: str, item: dict) -> Example:
    """One example object (JSON) or row (CSV: vectors as JSON text)."""
    vectors = []
    for name in ("touch", "context", "delta"):
        if item.get(name) is None:
            raise MeaningStoreError(path, f"{where}.{name}", "missing; expected an array of numbers")
        vectors.append(_vector(path, f"{where}.{name}", item[name]))
        problem = magnitude_problem(vectors[-1]) if name != "touch" else None
        if problem:
            raise MeaningStoreError(path, f"{where}.{name}", problem)
    return Example(*vectors, _text(path, f"{where}.robot", item.get("robot")),
                   _text(path, f"{where}.motion", item.get("motion")),
                   _number(path, f"{where}.keyframe_time_s", item.get("keyframe_time_s"), None),
                   _number(path, f"{where}.created", item.get("created"), None) or time.time())


def _read_csv(path: Path, f, add: Callable[[list[Example]], None]) -> int:
    count, batch, line = 0, [], 1
    try:
        reader = csv.DictReader(f)
        if reader.fieldnames is None or not {"touch", "context", "delta"} <= set(reader.fieldnames):
            raise MeaningStoreError(path, "line 1", "expected a header with the columns " + ",".join(CSV_COLUMNS))
        for item in reader:
            line = reader.line_num
            batch.append(parse_example(path, f"line {line}", item))
            count += 1
            if len(batch) >= BATCH:
                add(batch)
                batch = []
    except csv.Error as exc:
        raise MeaningStoreError(path, f"line {line + 1}", f"not valid CSV ({exc})") from None
    except UnicodeDecodeError:
        raise MeaningStoreError(path, f"near line {line + 1}", "expected UTF-8 text") from None
    if batch:
        add(batch)
    return count


class _JsonStream:
    """A JSON text read in pieces: one value at a time with ``json.JSONDecoder.raw_decode``, the
    buffer refilled when a value runs past its end, so memory stays at a few megabytes."""

    CHUNK = 1 << 20

    def __init__(self, path: Path, f, object_hook: Callable[[dict], Any] | None = None):
        self.path, self.f = path, f
        self.decoder = json.JSONDecoder(object_hook=object_hook)
        self.buf, self.pos, self.eof, self.lines_before = "", 0, False, 0

    def error(self, expected: str) -> MeaningStoreError:
        line = self.lines_before + self.buf.count("\n", 0, self.pos) + 1
        column = self.pos - (self.buf.rfind("\n", 0, self.pos) + 1) + 1
        return MeaningStoreError(self.path, f"line {line} column {column}", expected)

    def _refill(self) -> None:
        self.lines_before += self.buf.count("\n", 0, self.pos)
        chunk = self.f.read(max(self.CHUNK, len(self.buf) - self.pos))  # grows: no quadratic re-parsing
        self.buf, self.pos = self.buf[self.pos:] + chunk, 0
        self.eof = not chunk

    def peek(self) -> str:
        """The next character after white space ('' at the end of the file)."""
        while True:
            while self.pos < len(self.buf) and self.buf[self.pos] in " \t\r\n":
                self.pos += 1
            if self.pos < len(self.buf) or self.eof:
                return self.buf[self.pos:self.pos + 1]
            self._refill()

    def expect(self, chars: str, what: str) -> str:
        char = self.peek()
        if not char or char not in chars:
            raise self.error(f"not valid JSON: expected {what}")
        self.pos += 1
        return char

    def value(self) -> Any:
        self.peek()
        while True:
            try:
                value, end = self.decoder.raw_decode(self.buf, self.pos)
            except json.JSONDecodeError as exc:
                if not self.eof:
                    self._refill()
                    continue
                self.pos = exc.pos
                raise self.error(f"not valid JSON: {exc.msg}") from None
            except RecursionError:
                raise self.error("expected a meanings file; this JSON is nested too deeply") from None
            except ValueError as exc:  # an integer with more digits than Python converts
                raise self.error(f"not valid JSON ({exc})") from None
            if end == len(self.buf) and not self.eof and self.buf[end - 1] not in '}]"':  # a number may go on
                self._refill()
                continue
            self.pos = end
            return value


def _read_json(path: Path, stream: _JsonStream, add: Callable[[list[Example]], None]
               ) -> tuple[str | None, dict[str, tuple[list[str], list[str]]], int]:
    state = {"count": 0, "batch": []}

    def on_object(obj: dict) -> Any:
        if not ({"touch", "context", "delta"} & obj.keys()):
            return obj
        state["batch"].append(parse_example(path, f"examples[{state['count']}]", obj))
        state["count"] += 1
        if len(state["batch"]) >= BATCH:
            add(state["batch"])
            state["batch"] = []
        return _EXAMPLE

    stream.decoder = json.JSONDecoder(object_hook=on_object)
    if stream.peek() != "{":
        raise MeaningStoreError(path, "top level", "expected a JSON object (a touchmotion.meanings file)")
    stream.pos += 1
    doc: dict[str, Any] = {}
    while stream.peek() != "}":
        key = stream.value()
        if not isinstance(key, str):
            raise stream.error("not valid JSON: expected a key in double quotes")
        stream.expect(":", "':'")
        if key == "examples":
            if key in doc:
                raise MeaningStoreError(path, "examples", "given twice")
            doc[key] = _read_examples(path, stream)
        else:
            doc[key] = stream.value()
        if stream.expect(",}", "',' or '}'") == "}":
            stream.pos -= 1
    stream.pos += 1
    if stream.peek():
        raise stream.error("not valid JSON: extra data after the object")
    if doc.get("format") != FORMAT_NAME:
        raise MeaningStoreError(path, "format", f"expected {FORMAT_NAME!r}")
    version = doc.get("version", 1)
    if isinstance(version, bool) or not isinstance(version, int) or version < 1:
        raise MeaningStoreError(path, "version", f"expected a format version from 1 to {FORMAT_VERSION}, "
                                                 f"found {str(version)[:40]!r}")
    if version > FORMAT_VERSION:
        raise MeaningStoreError(path, "version", f"version {version} is newer than this program reads (1)")
    user = doc.get("user")
    if user is not None and not isinstance(user, str):
        raise MeaningStoreError(path, "user", f"expected a user name, found {type(user).__name__}")
    if doc.get("examples", 0) != state["count"]:
        raise MeaningStoreError(path, "file", "found example objects outside 'examples'")
    if state["batch"]:
        add(state["batch"])
    return _text(path, "user", user) or None, _robots(path, doc.get("robots", {})), state["count"]


def _read_examples(path: Path, stream: _JsonStream) -> int:
    """The 'examples' list, one element at a time; returns its length."""
    stream.expect("[", "'[' (a list of examples)")
    k = 0
    while stream.peek() != "]":
        if stream.value() is not _EXAMPLE:
            raise MeaningStoreError(path, f"examples[{k}]", "expected an object {touch, context, delta}")
        k += 1
        if stream.expect(",]", "',' or ']'") == "]":
            stream.pos -= 1
    stream.pos += 1
    return k


def _robots(path: Path, robots: Any) -> dict[str, tuple[list[str], list[str]]]:
    if not isinstance(robots, dict):
        raise MeaningStoreError(path, "robots", "expected an object {robot: {joints, sensors}}")
    out = {}
    for name, names in robots.items():
        where = f"robots.{name}"
        if not isinstance(names, dict):
            raise MeaningStoreError(path, where, "expected an object {joints, sensors}")
        lists = []
        for key in ("joints", "sensors"):
            value = names.get(key)
            if not (isinstance(value, list) and all(isinstance(v, str) for v in value)):
                raise MeaningStoreError(path, f"{where}.{key}", "expected a list of names")
            lists.append([_text(path, f"{where}.{key}", v) for v in value])
        out[_text(path, where, name)] = (lists[0], lists[1])
    return out
