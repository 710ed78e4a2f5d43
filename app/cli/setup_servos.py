"""``main.py setup-servos BUS``: the servo setup assistant in a terminal (Qt-free).  It asks the
user through ``ask`` (a prompt in, an answer out: ``input`` by default), so a test answers for the
user; every step is robot.servo_setup's, as in the Qt dialog."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

import numpy as np

from robot.errors import InputError


def add_setup_servos_parser(sub) -> None:
    setup = sub.add_parser(
        "setup-servos", help="find the servos on a bus and write their ids, zeros and directions to robot.toml",
        description="Scan the bus for servos, wiggle each so you can say which joint it drives, set the zeros "
                    "from the robot posed by hand in its reference posture, check each direction with a small "
                    "move, read or set the limits, and write [hardware.servos] into the robot's robot.toml "
                    "(comments and other tables kept).")
    setup.add_argument("bus", metavar="BUS", help="dynamixel|feetech|hiwonder:DEVICE[@BAUD], e.g. "
                                                  "feetech:/dev/ttyUSB0 (or the path `main.py emulate` prints)")
    setup.add_argument("--robot", default="vision4g", help="bundled robot name or path (default %(default)s)")
    setup.add_argument("--toml", help="robot.toml to write (default: the robot's own; for a bundled robot, "
                                      "your copy of it in the user data folder, robots/NAME/)")
    setup.add_argument("--ids", default="0-252", help="ids to scan, FIRST-LAST (default %(default)s)")
    setup.add_argument("--reference", choices=["default", "zero"], default="default",
                       help="the posture to pose the robot in: its default posture or all joints at 0")
    setup.add_argument("--set-limits", action="store_true", help="write the model's joint ranges into the servos")


def _ids(text: str) -> range:
    first, _, last = text.partition("-")
    try:
        ids = range(int(first), int(last or first) + 1)
    except ValueError:
        raise InputError(None, "--ids", f"expected FIRST-LAST such as 0-252, found {text!r}") from None
    if not ids or ids.start < 0 or ids.stop > 254:
        raise InputError(None, "--ids", f"expected ids from 0 to 253, found {text!r}")
    return ids


def _joint(answer: str, names: list[str]) -> str | None:
    answer = answer.strip()
    if answer.isdigit() and 1 <= int(answer) <= len(names):
        return names[int(answer) - 1]
    return answer if answer in names else None


def posture_words(robot, reference: np.ndarray, shown: int = 4) -> str:
    """The posture ``reference`` in words: which it is and the angles of a few joints."""
    bent = [(name, np.degrees(reference[k])) for k, name in enumerate(robot.joint_names)
            if abs(reference[k]) > 1e-6]
    if not bent:
        return "the zero posture (every joint at 0°: upright, arms down, as `main.py edit` shows it at 0)"
    which = "its default posture" if np.allclose(reference, robot.default_posture) else "the reference posture"
    angles = ", ".join(f"{name} {angle:.0f}°" for name, angle in bent[:shown])
    rest = f" and {len(bent) - shown} more" if len(bent) > shown else ""
    said = " as robot.toml's [default_posture_deg] says" if which == "its default posture" else ""
    return f"{which} ({angles}{rest}; every other joint at 0°{said})"


def run_setup(setup, ask: Callable[[str], str], say: Callable[[str], None], ids: range, set_limits: bool) -> bool:
    """The terminal dialogue over a ServoSetup; False when no servo answered."""
    robot = setup.robot
    found = setup.scan(ids)
    if not found:
        say(f"No servo answered on ids {ids.start}-{ids.stop - 1}: check power, cable and baud rate.")
        return False
    say("Found " + ", ".join(f"{s.servo_id} ({s.model})" for s in found))
    say("Joints: " + "  ".join(f"{k + 1}:{name}" for k, name in enumerate(robot.joint_names)))
    for servo in found:
        while True:
            setup.wiggle(servo.servo_id)
            answer = ask(f"Servo {servo.servo_id} wiggled. Which joint moved? (name or number; "
                         "Enter: again; - : skip) ")
            if answer.strip() == "-":
                break
            joint = _joint(answer, robot.joint_names)
            if joint is not None:
                setup.assign(servo.servo_id, joint)
                break
            if answer.strip():
                say(f"{answer.strip()!r} is not a joint of {robot.name}.")
    setup.release()
    ask(f"The servos are limp. Pose the robot in {posture_words(robot, setup.reference_rad)}, then press Enter ")
    setup.capture_reference()
    for joint in [setup.joint_of[s.servo_id] for s in found if s.servo_id in setup.joint_of]:
        while True:
            turned = setup.probe_direction(joint)
            answer = ask(f"{joint} turned a little and back. Did it turn the way its slider's + goes "
                         "in the editor? [y/n; Enter: again] ").strip().lower()
            if answer in ("y", "n"):
                setup.set_direction(joint, answer == "y", turned)
                break
    if set_limits:
        for joint, (low, high) in setup.write_limits().items():
            say(f"{joint}: servo limits set to {low}..{high} ticks")
    for joint, (low, high) in setup.read_limits().items():
        say(f"{joint}: the servo allows {np.degrees(low):.1f}..{np.degrees(high):.1f} deg")
    return True


def cmd_setup_servos(args: argparse.Namespace, ask: Callable[[str], str] = input,
                     say: Callable[[str], None] = print) -> int:
    from app.core.backends import bus_spec, open_bus
    from robot.backend import BackendError
    from robot.model import load_robot
    from robot.serial.errors import SerialError
    from robot.servo_setup import ServoSetup, make_user_copy, toml_to_write, user_data_folder

    try:
        spec = bus_spec(args.bus)
    except BackendError as exc:
        raise InputError(None, "BUS", str(exc)) from None
    robot = load_robot(args.robot)
    copied = False
    if args.toml:
        toml = Path(args.toml)
    elif robot.sidecar.path is None:
        raise InputError(None, "--toml", f"{robot.name} has no robot.toml: name the file to write")
    else:
        toml, copied = toml_to_write(robot, user_data_folder())  # never the program's own resources/
    reference = np.zeros(robot.n_joints) if args.reference == "zero" else robot.default_posture
    try:
        bus = open_bus(spec, robot)
        try:
            setup = ServoSetup(robot, bus, reference)
            if not run_setup(setup, ask, say, _ids(args.ids), args.set_limits):
                return 1
            if copied:
                make_user_copy(robot, toml)
            specs = setup.write_toml(toml, spec.kind, spec.baud)
        finally:
            bus.port.close()
    except SerialError as exc:
        say(f"{spec.device}: {type(exc).__name__}: {exc}")
        return 1
    say(f"Wrote {len(specs)} servos to {toml}: " + ", ".join(
        f"{j}={s.id}{'' if s.direction > 0 else ' reversed'}" for j, s in specs.items()))
    if setup.unset:
        say(f"No servo now for {len(setup.unset)} joints, their line in {toml.name} commented out (two joints "
            "never share a servo): " + "; ".join(f"{j} (servo {i} drives {taker})"
                                                  for j, (i, taker) in setup.unset.items())
            + ". Set them up (run again with their servos) before connecting.")
    if copied:
        say(f"{robot.name} is a robot the program ships, whose files are never written: this is your copy of it "
            f"({toml.parent}). The editor uses it for {robot.name} from now on; to connect: main.py edit "
            f"--robot {toml.parent} --backend {spec}.")
    return 0
