"""The reply to ``D JR <joint>``, formatted without per-word checks and kept until the posture
changes.  Qt-free.

It is the reading clients poll most.  Its bytes are those of ``reply("JR", joint, *angles)``
(link.reply, through the serial protocol's number format: radians with up to 6 decimals, no
trailing zeros, ``-0`` written ``0``); tests compare the two.  A non-finite angle is refused
the same way, by ``reply`` itself.  The last reply is kept with the exact bits of the posture it
was made from, so a robot at rest costs one comparison a reading.
"""

from __future__ import annotations

import math

import numpy as np

from app.server.link import reply


class PositionReplies:
    """The last ``D JR`` reply, by joint and posture (one entry: the server's loop alone calls it)."""

    def __init__(self) -> None:
        self._key: tuple[int, bytes] | None = None
        self._reply = b""

    def __call__(self, joint: int, posture: np.ndarray) -> bytes:
        """The reply for ``joint`` (-1: all) at ``posture`` (radians, model joint order)."""
        posture = np.asarray(posture, float)
        key = (joint, posture.tobytes())
        if key != self._key:
            self._reply = position_reply(joint, posture)
            self._key = key
        return self._reply


def position_reply(joint: int, posture: np.ndarray) -> bytes:
    """``reply("JR", joint, *angles)`` for all joints (-1) or one, without its per-word checks."""
    angles_rad = np.asarray(posture, float).tolist() if joint == -1 else [float(posture[joint])]
    if not angles_rad or not all(map(math.isfinite, angles_rad)):
        return reply("JR", joint, *angles_rad)  # a non-finite angle: the protocol's ValueError
    return (f"JR {joint} " + " ".join(map(_number, angles_rad)) + ";").encode("ascii")


def _number(value: float) -> str:
    """The serial protocol's number (ascii_protocol._number) for a finite float."""
    text = f"{value:.6f}".rstrip("0").rstrip(".")
    return "0" if text == "-0" else text
