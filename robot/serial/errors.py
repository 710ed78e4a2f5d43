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


class StrayReply(MalformedReply):
    """A whole reply from a servo that was not asked: a late one (it answered after its request's
    timeout, while the next servo was asked), or one whose id was damaged.  ``servo_id``: its id."""

    def __init__(self, servo_id: int, message: str):
        super().__init__(message)
        self.servo_id = servo_id


class PortLost(SerialError):
    """The port vanished or cannot be opened (unplugged, wrong path, no permission)."""


class RobotRefused(SerialError):
    """The robot answered with an error (ASCII ``E <message>;``, Dynamixel error byte)."""
