"""Playing policies and slow moves (Table A.1: ZPP L, T, Y, S, RS, RSZ and ZMP R).  Qt-free.

The frame policy (``Y SF``, the default) is the editor's document: ``S`` sets frames of one of its
joints as one undo step, and ``L`` plays a copy of it taken when it starts.  The CPG policy
(``Y SC [<file>]``) makes the document a CPG motion (a file's, or the robot's resting network) and
``Y PC`` sets its oscillators, each one undo step; ``L`` plays the network on from rest (its motion
time does not wrap: the network runs on).  The sine policy
(``Y SS``, ``Y PS``) moves joints by sine waves around the posture the robot had when it was
selected.  Every posture played goes through the safety layer (RobotLink.command).
"""

from __future__ import annotations

import asyncio
import math
import time

import numpy as np

from app.server.editor_commands import open_file, run_saying
from app.server.link import reply
from app.server.parsing import CommandError, CommandParser, integer, number, numbers
from robot.motion import KeyframeMotion
from robot.sine_policy import SinePolicy

PLAY_STEP_S = 0.02  # each posture of a played policy is one command this long
MAX_MOVE_S = 600.0  # a slow move longer than ten minutes is a typing error
MAX_FRAME_S = 3600.0  # S: frame times up to an hour (the editor's cursor reaches them all)
MAX_FRAMES = 1000  # S: frames in one command (each is an edit of the document on the editor's thread)


class Playing:
    """The policy the server plays (the document's frames, or a SinePolicy) and the play running."""

    def __init__(self) -> None:
        self.sine: SinePolicy | None = None
        self.stop_requested: asyncio.Event | None = None
        self.slow_move: tuple[asyncio.Event, str] | None = None  # ZMP R in progress: (superseded, id)

    def stop(self) -> bool:
        """Ask the running play to stop; False when nothing plays."""
        if self.stop_requested is None:
            return False
        self.stop_requested.set()
        return True


def _motion_time(tau: float, duration: float, iterations: int) -> float:
    if duration <= 0:
        return 0.0
    if iterations == 1:
        return min(tau, duration)
    return tau % duration


async def play(ctx, words):
    link, playing = ctx.link, ctx.server.playing
    start_s = number(words, 0, "start time (s)") if words else 0.0
    speed = number(words, 1, "playing speed") if len(words) > 1 else 1.0
    iterations = integer(words, 2, "iterations") if len(words) > 2 else 1
    if not 0.05 <= speed <= 20:
        raise CommandError(f"playing speed: expected 0.05 to 20, found {speed:g}")
    if iterations == 0 or iterations < -1:
        raise CommandError(f"iterations: expected 1 or more, or -1 (forever), found {iterations}")
    link.safety()
    policy = playing.sine if playing.sine is not None else await link.call(_document_policy, link.editor)
    duration = float(policy.duration_s)
    runs_on = not isinstance(policy, KeyframeMotion)  # a CPG or a sine runs on: no wrap-around
    if not 0 <= start_s <= max(duration, 0.0) + 1e-9:
        raise CommandError(f"start time: expected 0 to {duration:g} s, found {start_s:g}")
    playing.stop()  # one play at a time: the new one takes over
    stop = playing.stop_requested = asyncio.Event()
    end = math.inf if iterations == -1 else iterations * duration
    origin = time.monotonic()
    try:
        while True:
            tau = start_s + (time.monotonic() - origin) * speed
            done = tau >= end
            t = min(tau, end) if runs_on else _motion_time(min(tau, end), duration, iterations)
            await link.command(policy.sample(t), PLAY_STEP_S)
            if done:
                return reply("OK")
            try:
                await asyncio.wait_for(stop.wait(), PLAY_STEP_S)
            except TimeoutError:
                continue
            link.hold()
            return reply("OK", "stopped")
    except asyncio.CancelledError:
        link.hold()
        raise
    finally:
        if playing.stop_requested is stop:
            playing.stop_requested = None


def _document_policy(editor):
    """What L plays of the document: a copy nobody edits meanwhile."""
    return editor.document.still_copy()


async def stop_playing(ctx, words):
    ctx.server.playing.stop()
    return reply("OK")


async def policy(ctx, words):
    link, playing = ctx.link, ctx.server.playing
    choice = words[0].upper() if words else ""
    if choice == "SF":
        playing.sine = None
        return reply("OK")
    if choice == "SS":
        playing.sine = SinePolicy(link.robot.joint_names, link.last_target())
        return reply("OK")
    if choice == "PS":
        if playing.sine is None:
            raise CommandError("Y PS: select the sine policy first (Y SS)")
        joint = link.joint(words[1] if len(words) > 1 else "")
        values = numbers(words[2:], "sine")
        if len(values) not in (2, 3):
            raise CommandError("expected Y PS <joint> <amplitude_rad> <frequency_hz> [<phase_rad>]")
        try:
            playing.sine.set_wave(joint, *values)
        except ValueError as exc:
            raise CommandError(str(exc)) from None
        return reply("OK")
    if choice == "PF":
        if len(words) != 2:
            raise CommandError("expected Y PF <motion file> (opened as the document: the frame policy)")
        await open_file(ctx, words[1])
        return reply("OK")
    if choice == "SC":
        if len(words) > 2:
            raise CommandError("expected Y SC [<file.cpg.json>] (a CPG motion as the document)")
        playing.sine = None
        if len(words) == 2:
            await open_file(ctx, words[1])
        else:
            await link.call(link.editor.new_cpg)
        return reply("OK")
    if choice == "PC":
        return await _cpg_parameters(link, words[1:])
    if choice == "G":
        if playing.sine is not None:
            return reply("Y", "S")
        return reply("Y", "C" if await link.call(lambda: _has_oscillators(link.editor)) else "F")
    raise CommandError("expected Y SF, Y SS, Y SC [<file>] (select frames, sines or a CPG), "
                       "Y PS <joint> <amp> <freq> [<phase>], Y PC <joint> <offset> <amplitude> <phase> <multiple>, "
                       "Y PC W <rad_s>, Y PF <motion file> or Y G (which is selected)")


def _has_oscillators(editor) -> bool:
    try:
        editor.document.oscillators()
    except ValueError:
        return False
    return True


async def _cpg_parameters(link, words):
    """Y PC <joint> <offset_rad> <amplitude> <phase_rad> <multiple>, or Y PC W <base frequency rad/s>."""
    editor = link.editor
    if not await link.call(lambda: _has_oscillators(editor)):
        raise CommandError("Y PC: the document is not a CPG motion (select one with Y SC)")
    if words and words[0].upper() == "W":
        rad_s = number(words, 1, "base frequency (rad/s)") if len(words) == 2 else math.nan
        if not rad_s > 0:
            raise CommandError("expected Y PC W <base frequency rad/s above 0>")
        await _cpg_edit(link, lambda: editor.set_base_frequency(rad_s))
        return reply("OK")
    if len(words) != 5:
        raise CommandError("expected Y PC <joint> <offset_rad> <amplitude> <phase_rad> <multiple>")
    joint = link.joint(words[0], allow_all=False)
    offset, amplitude, phase = numbers(words[1:4], "oscillator")
    multiple = integer(words, 4, "frequency multiple")
    await _cpg_edit(link, lambda: editor.set_oscillator(joint, offset=offset, amplitude=amplitude, phase=phase,
                                                            multiple=multiple))
    return reply("OK")


async def _cpg_edit(link, call) -> None:
    """An edit of the CPG on the editor's thread; CommandError with what the editor said when it
    refused it (a value out of range changes nothing, and is not answered OK)."""
    editor = link.editor

    def run() -> None:
        revision = editor.state.revision
        _, said = run_saying(editor, call)
        if said and editor.state.revision == revision:
            raise CommandError(said[-1])
    try:
        await link.call(run)
    except ValueError as exc:
        raise CommandError(str(exc)) from None


async def frames(ctx, words):
    """S <joint> <t0> <angle0> <t1> <angle1> ...: frames of one joint in the document (one undo step)."""
    link = ctx.link
    joint = link.joint(words[0] if words else "", allow_all=False)
    values = numbers(words[1:], "time-position")
    if not values or len(values) % 2:
        raise CommandError("expected S <joint> <time_s> <angle_rad> [<time_s> <angle_rad> ...]")
    pairs = list(zip(values[::2], values[1::2], strict=True))
    if len(pairs) > MAX_FRAMES:
        raise CommandError(f"expected at most {MAX_FRAMES} frames in one S, found {len(pairs)}")
    if any(not 0 <= t <= MAX_FRAME_S for t, _ in pairs):
        raise CommandError(f"time-position: expected times from 0 to {MAX_FRAME_S:g} s")
    editor = link.editor

    def edit() -> None:
        if not editor.document.has_keyframes:
            raise CommandError(f"S: the document is a {editor.document.label} motion, which has no frames "
                               "(set its oscillators with Y PC, or select the frame policy: Y SF, "
                               "Y PF <motion file>)")
        # the robot takes the result, not each frame on the way (one path check, not one a frame)
        editor.edit(f"Frames of {link.robot.joint_names[joint]}", lambda: editor.state.set_joint_frames(joint, pairs))
    await link.call(edit)
    return reply("OK")


async def slow_move(ctx, words, via_zero: bool = False):
    link = ctx.link
    n = link.robot.n_joints
    values = numbers(words, "value")
    times = 2 if via_zero else 1
    rest = values[times:]
    if len(values) < times or len(rest) not in (n, 2 * n):
        usage = "RSZ <ms> <ms2>" if via_zero else "RS <ms>"
        raise CommandError(f"expected {usage} <{n} target angles> [<{n} start angles>], found {len(values)} numbers")
    durations = [v / 1000 for v in values[:times]]
    if any(not 0 <= d <= MAX_MOVE_S for d in durations):
        raise CommandError(f"expected durations from 0 to {MAX_MOVE_S * 1000:g} ms")
    target = np.array(rest[:n])
    collisions = frozenset()
    if len(rest) == 2 * n:
        collisions |= (await link.move(np.array(rest[n:]), 0.0))[1]
    if via_zero:
        collisions |= (await link.move(np.zeros(n), durations[0]))[1]
    collisions |= (await link.move(target, durations[-1]))[1]
    return reply("OK", *link.collision_words(collisions))


async def slow_move_via_zero(ctx, words):
    return await slow_move(ctx, words, via_zero=True)


async def superseding_move(ctx, words):
    """ZMP R <ms> <id> <angles>: answers ``R <id>`` when done, ``R <id> superseded`` when a newer ZMP R came."""
    link, playing = ctx.link, ctx.server.playing
    n = link.robot.n_joints
    if len(words) != n + 2:
        raise CommandError(f"expected ZMP R <ms> <id> <{n} angles>")
    duration_s = number(words, 0, "ms") / 1000
    move_id = words[1]
    target = np.array(numbers(words[2:], "angle"))
    if not 0 <= duration_s <= MAX_MOVE_S:
        raise CommandError(f"expected a duration from 0 to {MAX_MOVE_S * 1000:g} ms")
    if playing.slow_move is not None:
        playing.slow_move[0].set()
    superseded = asyncio.Event()
    playing.slow_move = (superseded, move_id)
    try:
        _, duration, _ = await link.command(target, duration_s)
        try:
            await asyncio.wait_for(superseded.wait(), duration)
        except TimeoutError:
            return reply("R", move_id)
        return reply("R", move_id, "superseded")
    except asyncio.CancelledError:
        if not superseded.is_set():
            link.hold()
        raise
    finally:
        if playing.slow_move is not None and playing.slow_move[0] is superseded:
            playing.slow_move = None


def play_parser() -> CommandParser:
    zpp = CommandParser("PP", "policies and playing")
    zpp.add("L", play, "L <start_s> <speed> [<iterations>]: play the policy (-1 forever)", shortcut=True)
    zpp.add("T", stop_playing, "T: stop playing", shortcut=True)
    zpp.add("Y", policy, "Y <S|P><F|S> [<params>]: select (S) or set (P) the frame (F) or sine (S) policy; "
                         "Y PS <joint> <amp_rad> <freq_hz> [<phase_rad>]; Y PF <motion file>", shortcut=True)
    zpp.add("S", frames, "S <joint> <t_s> <angle_rad> ...: frames of a joint in the document", shortcut=True)
    zpp.add("RS", slow_move, "RS <ms> <angles> [<start angles>]: all joints slowly to the angles", shortcut=True)
    zpp.add("RSZ", slow_move_via_zero, "RSZ <ms> <ms2> <angles> [<start angles>]: via the zero posture",
            shortcut=True)
    return zpp


def superseding_parser() -> CommandParser:
    zmp = CommandParser("MP", "superseding slow moves")
    zmp.add("R", superseding_move, "ZMP R <ms> <id> <angles>: a slow move a newer ZMP R supersedes")
    return zmp
