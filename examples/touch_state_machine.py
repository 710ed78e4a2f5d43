"""A touch-driven state machine in the spirit of the thesis's sensor demo (appendix A.4), written
as a plain client of ``main.py serve`` with AsciiClient (the state design pattern).

    Sleeping  the robot rests; a touch on the head wakes it            -> Crying
    Crying    the arms wave (a sine policy, played in the background);
              a touch on the belly calms it                             -> Laughing
    Laughing  each touch on the belly is a laugh (the head shakes);
              after three laughs it falls asleep again                  -> Sleeping

The thesis's robot also heard a clap and followed red objects; ours has no microphone or camera,
so touches drive every step.  It needs a robot with a skin (``U N`` readings): the neony robot on
a serial port, or the emulator:

    python main.py emulate                       # prints a device, e.g. /dev/pts/5
    python main.py serve --robot neony --backend serial:/dev/pts/5 --port 7650
    python examples/touch_state_machine.py --port 7650
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from app.server.client import AsciiClient

HEAD = ("HeadtopL", "HeadtopC", "HeadtopR", "Forehead", "Headback")
BELLY = ("BellyL", "BellyR", "ChestC")
LAUGHS_TO_SLEEP = 3


class State:
    name = "state"

    def enter(self, machine: Machine) -> None:
        pass

    def step(self, machine: Machine) -> State | None:
        """The next state, or None to stay."""
        return None

    def leave(self, machine: Machine) -> None:
        pass


class Sleeping(State):
    name = "sleeping"

    def enter(self, machine):
        machine.robot.call("P", -1, 1)
        machine.robot.call("Y", "SF")

    def step(self, machine):
        return Crying() if machine.pressed(machine.head) else None


class Crying(State):
    name = "crying"

    def enter(self, machine):
        robot = machine.robot
        robot.call("Y", "SS")
        robot.call("Y", "PS", "RshoulderRoll", 0.3, 1.5)
        robot.call("Y", "PS", "LshoulderRoll", 0.3, 1.5, 3.1416)
        self.play = robot.play(0.0, 1.0, -1)

    def step(self, machine):
        return Laughing() if machine.pressed(machine.belly) else None

    def leave(self, machine):
        machine.robot.stop()
        machine.robot.result(self.play)  # "OK stopped": the arms hold where they were


class Laughing(State):
    name = "laughing"

    def __init__(self):
        self.laughs = 0
        self.was_pressed = True  # the touch that calmed it is not a laugh

    def step(self, machine):
        pressed = bool(machine.pressed(machine.belly))
        if pressed and not self.was_pressed:
            self.laughs += 1
            machine.say(f"laugh {self.laughs}")
            for angle in (0.25, -0.25, 0.0):
                machine.robot.rotate("neckYaw", angle)
        self.was_pressed = pressed
        return Sleeping() if self.laughs >= LAUGHS_TO_SLEEP else None


class Machine:
    def __init__(self, robot: AsciiClient, head=HEAD, belly=BELLY, say=print):
        self.robot = robot
        self.head, self.belly = list(head), list(belly)
        self.say = say
        self.state: State = Sleeping()
        self.state.enter(self)
        self.say(self.state.name)

    def pressed(self, sensors) -> list[int]:
        """The ids of ``sensors`` pressed now (U N: notified above the server's threshold)."""
        values = self.robot.call("UN", *sensors)[1:]
        return [int(v) for v in values[::2]]

    def step(self) -> None:
        following = self.state.step(self)
        if following is not None:
            self.state.leave(self)
            self.state = following
            self.state.enter(self)
            self.say(self.state.name)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, default=7650)
    parser.add_argument("--token")
    parser.add_argument("--seconds", type=float, default=120.0, help="stop after this long")
    args = parser.parse_args()
    with AsciiClient(args.host, args.port, token=args.token) as robot:
        machine = Machine(robot)
        end = time.monotonic() + args.seconds
        while time.monotonic() < end:
            machine.step()
            time.sleep(0.05)
        if isinstance(machine.state, Crying):
            machine.state.leave(machine)
    return 0


if __name__ == "__main__":
    sys.exit(main())
