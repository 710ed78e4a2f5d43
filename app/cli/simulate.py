"""``main.py simulate``: run a motion in the MuJoCo simulation headless, print the measurements,
optionally write a video.  No Qt."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from app.cli.experiment import MAX_SIMULATED_S, MIN_SIMULATED_S
from robot.errors import InputError

VIDEO_FPS = 30
VIDEO_SIZE = (640, 480)


_last_percent = [-1]


def progress(done_s: float, total_s: float, stream=sys.stderr) -> None:
    """A one-line progress bar on the terminal, redrawn when the whole percent changes."""
    percent = int(100 * min(1.0, done_s / total_s))
    if percent == _last_percent[0]:
        return
    _last_percent[0] = percent
    width = 30
    filled = int(width * min(1.0, done_s / total_s))
    stream.write(f"\r[{'#' * filled}{' ' * (width - filled)}] {100 * done_s / total_s:5.1f}%  "
                 f"{done_s:5.1f}/{total_s:.1f} s")
    stream.flush()


def cmd_simulate(args: argparse.Namespace) -> int:
    from robot.formats.motion_io import load_motion
    from robot.model import load_robot
    from sim.environment import parse_environment
    from sim.run import run_policy
    from sim.simulation import Simulation

    robot = load_robot(args.robot)
    motion = load_motion(args.motion, robot.joint_names)
    env = parse_environment(args.env)
    duration = args.duration if args.duration is not None else (10.0 if motion.loop else motion.duration_s + 1.0)
    if not MIN_SIMULATED_S <= duration <= MAX_SIMULATED_S:
        raise InputError(None, "--duration", f"expected a positive number of seconds from {MIN_SIMULATED_S:g} up to "
                                             f"{MAX_SIMULATED_S:g}, found {duration}")
    sim = Simulation(robot, env)
    show_progress = not args.json and sys.stderr.isatty()  # a log or a pipe gets no carriage returns
    writer = renderer = None
    on_step = None
    if args.video:
        import cv2

        from sim.render import RobotRenderer

        out = Path(args.video)
        writer = cv2.VideoWriter(str(out), cv2.VideoWriter_fourcc(*"mp4v"), VIDEO_FPS, VIDEO_SIZE)
        if not writer.isOpened():
            raise InputError(out, "video", "cannot be written (mp4v codec or folder missing)")
        renderer = RobotRenderer(robot, *VIDEO_SIZE, mj_model=sim.model)
        renderer.set_preset("perspective")

        def on_step(simulation, t):
            renderer.follow(simulation.base_qpos())
            writer.write(renderer.render(simulation.data.qpos)[:, :, ::-1])
            if show_progress:
                progress(t, duration)
    elif show_progress:
        def on_step(simulation, t):
            progress(t, duration)

    frame_every = 1.0 / VIDEO_FPS if writer is not None else max(duration / 100, 0.05)
    try:
        result = run_policy(sim, motion, duration, motion.start, on_step=on_step, frame_every_s=frame_every)
    finally:
        if writer is not None:
            writer.release()
            renderer.close()
    if show_progress:
        sys.stderr.write("\n")
    report = {**result.as_dict(), "motion": str(args.motion), "env": env.describe(), "robot": robot.name,
              "physics_problems": sim.problems}
    if sim.last_problem is not None:  # the run is not to be trusted: say so, on stderr too
        problem = sim.last_problem
        report["last_physics_problem"] = f"at {problem.time_s:.2f} s: {problem.message}"
        print(f"warning: {args.motion}: the simulation warned {sim.problems} time(s)"
              f"{' and diverged (the robot was put back at rest)' if problem.diverged else ''}; last at "
              f"{problem.time_s:.2f} s: {problem.message}", file=sys.stderr)
    if args.json:
        print(json.dumps(report))
    else:
        print(f"{Path(args.motion).name} on {robot.name}, {env.describe()}: {result.sim_time_s:.1f} s simulated "
              f"in {result.wall_time_s:.2f} s ({result.sim_time_s / max(result.wall_time_s, 1e-9):.0f}x real time)")
        print(f"  moved {result.distance_m:.3f} m ({result.forward_m:+.3f} m forward), "
              f"{100 * result.mean_speed_m_s:.2f} cm/s; roll range {result.roll_range_deg:.1f} deg, "
              f"pitch range {result.pitch_range_deg:.1f} deg; {'FELL' if result.fell else 'did not fall'}")
        if args.video:
            print(f"  video: {args.video}")
    return 0
