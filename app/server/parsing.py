"""Command syntax of the thesis's AsciiServer (appendix A.3.4): ``Z<parser> <action> <params…>;``, or
``<action> <params…>;`` for the actions a parser exports to the shortcut mode.  A trailing ``&``
runs the command asynchronously.  The words come from robot.serial.ascii_protocol.decode, the
same as the serial protocol's.  Qt-free.
"""

from __future__ import annotations

import math
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field

from robot.serial import ascii_protocol as ap


class CommandError(ValueError):
    """A command that cannot be done; the client gets ``E <message>;``."""


class NotSupported(CommandError):
    def __init__(self, backend: str):
        super().__init__(f"not supported by {backend}")


@dataclass(frozen=True)
class Command:
    """One action of a parser: ``run(context, words)`` answers one reply (bytes, ``encode``d) or,
    for a ``stream``, returns an async iterator of replies (continuous readings)."""

    action: str
    run: Callable[..., Awaitable]
    usage: str
    shortcut: bool = False
    stream: Callable[[tuple[str, ...]], bool] = field(default=lambda words: False)
    kind: str = ""  # what a stream reads ("position", "touch", "imu"): TD, TU and TG stop them
    listed: bool = True  # HP lists it while it runs (not the server's own H, HP, K, AUTH)
    # now(context, words): the same reply as ``run``, at once and without waiting, for the words it
    # can answer so (a reading of the latest state), else None; the server calls it as it reads
    now: Callable[..., bytes | None] | None = None


class CommandParser:
    """A named set of commands (thesis: ``CommandParser``); ``name`` without the Z (``MO`` for ZMO)."""

    def __init__(self, name: str, title: str):
        self.name = name.upper()
        self.title = title
        self.commands: dict[str, Command] = {}

    def add(self, action: str, run, usage: str, shortcut: bool = False, stream=None, kind: str = "",
            listed: bool = True, now=None) -> None:
        self.commands[action.upper()] = Command(action.upper(), run, usage, shortcut,
                                                stream or (lambda words: False), kind, listed, now)


@dataclass(frozen=True)
class Request:
    parser: CommandParser
    command: Command
    words: tuple[str, ...]
    text: str  # the command as received (for HP)
    background: bool  # ``&``: answer the process id at once

    @property
    def streams(self) -> bool:
        return self.command.stream(self.words)


def parse_request(message: bytes, parsers: list[CommandParser],
                  by_name: dict[str, CommandParser] | None = None) -> Request:
    """The parser and command one message names; CommandError (or MalformedReply for bytes that
    are not ASCII words) naming what was expected."""
    decoded = ap.decode(message)
    words = [decoded.name, *decoded.words]
    background = False
    if words[-1] == "&":
        words.pop()
        background = True
    elif words[-1].endswith("&"):
        words[-1] = words[-1][:-1]
        background = True
    if not words:
        raise CommandError("expected a command before &")
    text = " ".join(words)
    first = words[0].upper()
    by_name = by_name if by_name is not None else {f"Z{p.name}": p for p in parsers}
    if first in by_name:
        parser = by_name[first]
        if len(words) < 2:
            raise CommandError(f"{first}: expected an action ({', '.join(parser.commands)})")
        action = words[1].upper()
        if action not in parser.commands:
            raise CommandError(f"{first}: unknown action {words[1]!r}; expected one of {', '.join(parser.commands)}")
        return Request(parser, parser.commands[action], tuple(words[2:]), text, background)
    for parser in parsers:  # the shortcut mode: the first parser (by priority) that exports it
        command = parser.commands.get(first)
        if command is not None and command.shortcut:
            return Request(parser, command, tuple(words[1:]), text, background)
    raise CommandError(f"unknown command {words[0][:40]!r}; H lists the commands")


MAX_INTEGER = 2**31 - 1  # a whole number beyond is refused: no count, id or index of ours is near it
MAX_NUMBER_CHARS = 64  # a number written longer is refused before it is converted


def _found(word: str) -> str:
    return repr(word[:40]) + (f" ({len(word)} characters)" if len(word) > 40 else "")


def integer(words: tuple[str, ...], k: int, what: str) -> int:
    try:
        word = words[k]
    except IndexError:
        raise CommandError(f"expected {what}") from None
    try:
        value = int(word) if len(word) <= MAX_NUMBER_CHARS else None
    except ValueError:
        raise CommandError(f"{what}: expected a whole number, found {_found(word)}") from None
    if value is None or not -MAX_INTEGER <= value <= MAX_INTEGER:
        raise CommandError(f"{what}: expected a whole number from {-MAX_INTEGER} to {MAX_INTEGER}, "
                           f"found {_found(word)}")
    return value


def number(words: tuple[str, ...], k: int, what: str) -> float:
    """The finite number ``words[k]`` (CommandError naming ``what`` otherwise: missing, not a
    number, infinite, NaN, or written with more than MAX_NUMBER_CHARS characters)."""
    try:
        word = words[k]
    except IndexError:
        raise CommandError(f"expected {what}") from None
    if len(word) > MAX_NUMBER_CHARS:
        raise CommandError(f"{what}: expected a number of at most {MAX_NUMBER_CHARS} characters, found {_found(word)}")
    try:
        value = float(word)
    except ValueError:
        raise CommandError(f"{what}: expected a number, found {_found(word)}") from None
    if not math.isfinite(value):
        raise CommandError(f"{what}: expected a finite number, found {_found(word)}")
    return value


def numbers(words: tuple[str, ...], what: str) -> list[float]:
    return [number(words, k, f"{what} {k}") for k in range(len(words))]
