"""Command line: ``edit`` (the default: the editor window) and the headless commands.

Headless commands never import Qt except ``screenshot``, which renders the window offscreen.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from robot.errors import InputError

DEFAULT_ROBOT = "vision4g"
PROTOCOLS = ["ascii", "dynamixel", "feetech", "hiwonder"]  # robot.emulators.pty_robot.PROTOCOLS (no MuJoCo)


def _size(text: str) -> tuple[int, int]:
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT such as 1280x800, found {text!r}") from None
    if not (64 <= width <= 8192 and 64 <= height <= 8192):
        raise argparse.ArgumentTypeError(f"expected a size from 64x64 to 8192x8192, found {text!r}")
    return width, height


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="main.py",
        description="Teaching-by-touching motion editor for small humanoid robots.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    edit = sub.add_parser("edit", help="open the editor window (the default)",
                          description="Open the editor window.")
    edit.add_argument("motion", nargs="?", help="motion file to open (.json, .cpg.json, .motion, .csv)")
    edit.add_argument("--robot", default=DEFAULT_ROBOT,
                      help="bundled robot name or path (default: %(default)s); serial:DEVICE connects the "
                           "skin robot (neony) on DEVICE, as --robot neony --port DEVICE")
    edit.add_argument("--port", help="connect the robot on this serial port (e.g. /dev/ttyUSB0, or the path "
                                     "`main.py emulate` prints)")
    edit.add_argument("--baud", type=int, default=115200, help="serial baud rate (default %(default)s)")
    edit.add_argument("--protocol", choices=PROTOCOLS, default="ascii",
                      help="the robot's serial protocol (default ascii)")
    edit.add_argument("--backend", metavar="SPEC",
                      help="connect this backend at start: model, sim[:ENV][,stand] (e.g. sim:flat+rough:3), "
                           "serial:DEVICE[@BAUD], dynamixel|feetech|hiwonder:DEVICE[@BAUD]")

    info = sub.add_parser("info", help="print a robot's joints, sensors and parts",
                          description="Print a robot description: joints (name, limits, group), "
                                      "touch sensors and cuboid parts.")
    info.add_argument("robot", help="bundled robot name (vision4g, neony) or a path to a folder, MJCF or URDF")
    info.add_argument("--json", action="store_true", help="print one JSON object")

    convert = sub.add_parser("convert", help="convert a motion between JSON, Webots .motion, CSV, MuJoCo keyframes "
                                             "and ROS 2 YAML",
                             description="Read a motion file (.json, .motion, .csv, .xml MuJoCo <key> keyframes) and "
                                         "write it in the format of OUT's suffix (.json, .motion, .csv, .xml, .yaml "
                                         "for ROS 2 play_motion2), checking it against the robot's joints.")
    convert.add_argument("input", help="motion file to read")
    convert.add_argument("output", help="file to write")
    convert.add_argument("--robot", default=DEFAULT_ROBOT, help="robot whose joints the motion must use")

    emulate = sub.add_parser("emulate", help="a robot on a pseudo-terminal, for trying the serial link",
                             description="Open a pseudo-terminal that behaves like the robot (servos, skin, IMU) "
                                         "and print its device path as the first line; serve until Ctrl+C.")
    emulate.add_argument("--protocol", choices=PROTOCOLS, default="ascii",
                         help="wire protocol (default ascii)")
    emulate.add_argument("--robot", default="neony", help="robot to emulate (default %(default)s)")
    emulate.add_argument("--scan-ms", type=float, default=110.0, help="skin scan time (thesis: 110 ms)")
    emulate.add_argument("--baud", type=int, help="delay replies by their time on a wire at this baud rate")
    emulate.add_argument("--quiet", action="store_true",
                         help="do not tell on stderr what the bus servos are told (which servo moved which "
                              "joint, which are limp); told by default, to a terminal, a pipe or a log")

    replay = sub.add_parser("replay", help="replay a recorded session and check it reproduces",
                            description="Feed a recorded session's events through the editor's code and check "
                                        "that the motion and the taught meanings come out as recorded.")
    replay.add_argument("session", help="session file (.jsonl)")
    replay.add_argument("--robot", help="robot description (default: the one the session names)")
    replay.add_argument("--headless", action="store_true", help="no window: replay at once and report")
    replay.add_argument("--speed", type=float, default=1.0, help="window replay speed factor (default 1)")
    replay.add_argument("--json", action="store_true", help="print one JSON line")

    analyze = sub.add_parser("analyze", help="the thesis's analyses of recorded sessions (CSV and PNG)",
                             description="Replay sessions and write the analyses of how their users touched: "
                                         "teaching curve, sensor-joint usage, mutual information, rules, PCA, "
                                         "user distances with an MDS map, kernel vs ridge errors.")
    analyze.add_argument("sources", nargs="+", metavar="SESSION_OR_DB",
                         help="session files (.jsonl) or meaning databases (.sqlite)")
    analyze.add_argument("--user", action="append", help="only these users (repeatable)")
    analyze.add_argument("--robot", help="robot description (default: the sessions')")
    analyze.add_argument("--out", required=True, help="folder for the CSV and PNG files")
    analyze.add_argument("--report", action="store_true",
                         help="print the thesis's findings beside the measured numbers (also report.txt)")

    simulate = sub.add_parser("simulate", help="run a motion in the MuJoCo simulation and measure it",
                              description="Run a motion (looping ones loop) in the MuJoCo simulation, headless "
                                          "and as fast as possible; print distance, speed, roll and pitch "
                                          "ranges and whether the robot fell.")
    simulate.add_argument("motion", help="motion file (.json, .motion, .csv)")
    simulate.add_argument("--robot", default=DEFAULT_ROBOT, help="bundled robot name or path")
    simulate.add_argument("--duration", type=float, help="seconds to simulate (default: 10 for a loop, "
                                                         "else the motion plus 1)")
    simulate.add_argument("--env", default="flat", help="flat, friction:F, mass:M, slope:DEG, rough[:SEED]; "
                                                        "combine with + (default flat)")
    simulate.add_argument("--video", metavar="OUT.mp4", help="write the rendering (640x480, 30 fps, mp4v)")
    simulate.add_argument("--json", action="store_true", help="print one JSON line")

    from app.cli.experiment import add_experiment_parser

    add_experiment_parser(sub)

    shot = sub.add_parser("screenshot", help="render the editor window offscreen to a PNG",
                          description="Render the whole editor window offscreen to a PNG.")
    shot.add_argument("output", help="PNG file to write")
    shot.add_argument("--robot", default=DEFAULT_ROBOT, help="bundled robot name or path")
    shot.add_argument("--motion", help="motion file to open")
    shot.add_argument("--time", type=float, default=0.0, help="timeline cursor time in seconds")
    shot.add_argument("--size", type=_size, default=(1280, 800), help="window size WxH (default 1280x800)")
    shot.add_argument("--touch", action="append", default=[], metavar="SENSOR=INTENSITY",
                      help="show a pressed sensor, e.g. bodyFront=0.8 (repeatable)")

    from app.cli.serve import add_serve_parser

    add_serve_parser(sub)
    from app.cli.setup_servos import add_setup_servos_parser

    add_setup_servos_parser(sub)
    return parser


def entry_point() -> int:
    """The ``touchmotion`` command that ``pip install .`` makes: what ``python main.py`` does."""
    import os

    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy: small solves are slower with threads
    from sim.gl_backend import choose_gl_backend

    choose_gl_backend()  # before anything imports mujoco
    return main(sys.argv[1:])


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    command = args.command or "edit"
    try:
        if command == "info":
            return cmd_info(args)
        if command == "convert":
            return cmd_convert(args)
        if command == "analyze":
            from app.cli.analyze import cmd_analyze

            return cmd_analyze(args)
        if command == "replay":
            return cmd_replay(args)
        if command == "emulate":
            return cmd_emulate(args)
        if command == "simulate":
            from app.cli.simulate import cmd_simulate

            return cmd_simulate(args)
        if command == "experiment":
            from app.cli.experiment import cmd_experiment

            return cmd_experiment(args)
        if command == "serve":
            from app.cli.serve import cmd_serve

            return cmd_serve(args)
        if command == "setup-servos":
            from app.cli.setup_servos import cmd_setup_servos

            return cmd_setup_servos(args)
        if command == "screenshot":
            from app.gui.screenshot import take_screenshot

            return take_screenshot(args)
        from app.gui.launch import run_editor

        robot, port = getattr(args, "robot", DEFAULT_ROBOT), getattr(args, "port", None)
        if robot.startswith("serial:"):
            robot, port = "neony", robot.removeprefix("serial:")
        backend = getattr(args, "backend", None)
        if backend is not None or port:
            from app.core.backends import BackendError, backend_kind, parse_backend_spec

        if backend is None and port:
            backend = f"{backend_kind(getattr(args, 'protocol', 'ascii'))}:{port}@{getattr(args, 'baud', 115200)}"
        if backend is not None:

            try:
                parse_backend_spec(backend)
            except BackendError as exc:
                raise InputError(None, "--backend", str(exc)) from None
        return run_editor(robot, getattr(args, "motion", None), backend)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into `head`: not an error
        sys.stderr.close()
        return 0
    except OSError as exc:  # a file that cannot be used (a name too long, a folder that cannot be searched)
        if exc.filename is None:  # no file to name: not bad input, a failure to see
            raise
        print(f"error: {exc.filename}: {exc.strerror or exc}", file=sys.stderr)
        return 2


def cmd_info(args: argparse.Namespace) -> int:
    from robot.model import load_robot

    robot = load_robot(args.robot)
    info = robot.describe()
    if args.json:
        print(json.dumps(info))
        return 0
    print(f"{robot.name}: {robot.title}")
    print(f"  model {robot.model_name!r} in {robot.model_file}" if robot.model_name else
          f"  unnamed model in {robot.model_file}")
    print(f"  {len(robot.joints)} joints, {robot.n_sensors} touch sensors ({info['sensor_kind']}), "
          f"{len(robot.parts)} parts, {info['mass_kg']} kg")
    print("joints:")
    for joint in robot.joints:
        print(f"  {joint.index:2d} {joint.name:16s} {math.degrees(joint.min_rad):7.1f} .. "
              f"{math.degrees(joint.max_rad):6.1f} deg  {joint.group}")
    print("sensors:")
    for sensor in robot.sensors:
        print(f"  {sensor.id:3d} {sensor.name:18s} on {sensor.part}{sensor.face}")
    print("parts:")
    for part in info["parts"]:
        size = " x ".join(f"{100 * s:.1f}" for s in part["size_m"])
        fitted = ", fitted around its geoms" if part["fitted"] else ""
        print(f"  {part['name']:12s} {size} cm  (body {part['body']}{fitted})")
    if info["servos_added"]:
        print(f"position servos added for simulation: {', '.join(info['servos_added'])}")
    if robot.inferred:
        print(f"\n# {' and '.join(robot.inferred)} inferred from the joint names and the kinematic tree;")
        print("# copy into robot.toml to keep or edit them:")
        print(robot.layout.to_toml(), end="")
    return 0


def cmd_convert(args: argparse.Namespace) -> int:
    from robot.formats.motion_io import load_motion, save_motion
    from robot.model import load_robot

    robot = load_robot(args.robot)
    motion = load_motion(args.input, robot.joint_names, robot)
    motion.robot = motion.robot or robot.name
    save_motion(motion, args.output, robot)
    print(f"wrote {Path(args.output)}: {len(motion.keyframes)} keyframes, {motion.duration_s:.3f} s")
    return 0


def _tell(line: str) -> None:
    """The emulator's narration: one line on stderr (stdout's first line is the device path)."""
    print(line, file=sys.stderr, flush=True)


def cmd_emulate(args: argparse.Namespace) -> int:
    import time

    from robot.emulators.pty_robot import EmulatedRobot, PtyEmulator
    from robot.model import load_robot

    robot = load_robot(args.robot)
    narrate = None if args.quiet or args.protocol == "ascii" else _tell  # the ASCII robot has no servos to tell
    server = PtyEmulator(EmulatedRobot(robot, scan_s=args.scan_ms / 1000), baud=args.baud,
                         protocol=args.protocol, narrate=narrate).start()
    print(server.device, flush=True)
    told = "" if narrate is None else "; what the servos are told is told here (--quiet: not)"
    print(f"emulating {robot.name} ({robot.n_joints} joints, {robot.n_sensors} touch sensors), "
          f"{args.protocol} protocol{told}; Ctrl+C to stop", file=sys.stderr, flush=True)
    try:
        while True:
            time.sleep(0.5)
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
    return 0


def cmd_replay(args: argparse.Namespace) -> int:
    from app.core.session_log import Replayer, read_session, robot_name
    from interpret.taught_example import meanings
    from robot.model import load_robot

    path = Path(args.session)
    events = read_session(path)
    robot = load_robot(args.robot or robot_name(events[0]["robot"], path, "line 1: robot"))
    if not (args.headless or args.json):
        from app.gui.launch import make_app
        from app.gui.replay_window import open_replay_window

        app = make_app()
        window, bar = open_replay_window(events, robot, path)
        bar.speed.setValue(max(0.1, min(20.0, args.speed)))
        window.show()
        bar.play.setChecked(True)
        return app.exec()
    result = Replayer(events, robot, path).run()
    if args.json:
        print(json.dumps(result.as_dict()))
    else:
        print(f"{path.name}: {result.events} events, {result.touches} touches, {meanings(len(result.examples))} "
              f"taught, {result.keyframes} keyframes")
        print("  matches the recording" if result.matches_recording else "  DIFFERS from the recording: "
              + "; ".join(result.mismatches[:5]))
    return 0 if result.matches_recording else 1
