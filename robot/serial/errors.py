"""Typed serial errors; the editor shows their message in the status bar."""

from __future__ import annotations

try:
    import termios

    PORT_ERRORS: tuple[type[BaseException], ...] = (OSError, termios.error)  # pyserial flushes with termios
except ImportError:  # not POSIX
    PORT_ERRORS = (OSError,)


class SerialError(Exception):
    """Base of everything that can go wrong on the serial line."""


class ReplyTimeout(SerialError):
    """No complete reply within the timeout (robot off, wrong baud rate, cable pulled)."""


class ChecksumError(SerialError):
    """A packet arrived damaged."""


class MalformedReply(SerialError):
    """A reply that is not what the protocol says."""


class PortLost(SerialError):
    """The port vanished or cannot be opened (unplugged, wrong path, no permission)."""


class RobotRefused(SerialError):
    """The robot answered with an error (ASCII ``E <message>;``, Dynamixel error byte)."""
