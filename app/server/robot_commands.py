"""The robot's commands of Table A.1: motors (ZMO), raw servo access (ZSM), touch sensors (ZTS) and
the accelerometer and gyro (ZGY).  Qt-free.  Moves go through RobotLink (the safety layer);
continuous readings (``<times>`` -1, or ``C``) are streams the server runs as processes.
"""

from __future__ import annotations

import asyncio
import functools
import re

import mujoco
import numpy as np

from app.server.link import printable, reply
from app.server.parsing import CommandError, CommandParser, integer, number
from app.server.position_replies import PositionReplies

READ_SIMILAR_RAD = 1e-3  # D JR <joint> <times>: readings this close count as similar
READ_GAP_S = 0.01
READ_LIMIT_S = 1.0
MAX_REASON = 200  # characters of a stop's reason kept (it is told to every client)
TOUCH_NOTIFY = 0.05  # U N: the intensity above which a sensor is notified (and, U P, held)


def _joints(link, joint: int) -> slice | int:
    """The index for one joint, or all of them (-1)."""
    return slice(None) if joint == -1 else joint


# -- ZMO: the motors ---------------------------------------------------------------------------

async def power(ctx, words):
    link = ctx.link
    joint = link.joint(words[0] if words else "")
    if len(words) < 2 or words[1] not in ("0", "1"):
        raise CommandError("P <joint> <0|1>: expected 0 (off) or 1 (on)")
    link.require("power")

    def apply() -> None:
        mask = link.session.requested_power.copy()
        mask[_joints(link, joint)] = words[1] == "1"
        link.session.set_power(mask)
    await link.call(apply)
    return reply("OK")


async def rotate(ctx, words):
    if words[:1] == ("JI",):
        return await raw_command(ctx, words)
    if words[:1] != ("JR",) or len(words) != 3:
        raise CommandError("expected R JR <joint> <angle_rad> (or ZMP R <ms> <id> <angles>)")
    link = ctx.link
    joint, angle = link.joint(words[1]), number(words, 2, "angle (rad)")
    posture = link.last_target()
    unchanged = np.all(np.abs(posture[_joints(link, joint)] - angle) < 1e-9)
    force, ctx.client.force_rotate = ctx.client.force_rotate, False
    if unchanged and not force:  # the optimisation FR bypasses: a move to where it goes already
        return reply("OK")
    posture[_joints(link, joint)] = angle
    _, _, collision = await link.command(posture, 0.0)
    return reply("OK", *link.collision_words(collision))


async def force_rotate(ctx, words):
    ctx.client.force_rotate = True
    return reply("OK")


def _reads_continuously(words) -> bool:
    return len(words) >= 3 and words[2] == "-1"


async def read(replies: PositionReplies, ctx, words):
    if words[:1] == ("JI",):
        return await raw_command(ctx, words)
    if words[:1] != ("JR",) or len(words) not in (2, 3):
        raise CommandError("expected D JR <joint> [<times>]")
    link = ctx.link
    joint = link.joint(words[1])
    times = integer(words, 2, "times") if len(words) == 3 else 1
    if times == -1:
        return _position_stream(ctx, joint, replies)
    if times < 1:
        raise CommandError(f"times: expected 1 or more, or -1 (continuous), found {times}")
    return replies(joint, await _similar_reading(link, times))


def read_now(replies: PositionReplies, ctx, words) -> bytes | None:
    """``D JR <joint>`` (one reading) answered at once: ``read`` gives the same reply, later."""
    if len(words) != 2 or words[0] != "JR":
        return None
    return replies(ctx.link.joint(words[1]), ctx.link.state().posture)


async def _similar_reading(link, times: int) -> np.ndarray:
    """The posture once ``times`` readings in a row agree (the last one after READ_LIMIT_S)."""
    posture = np.asarray(link.state().posture, float)
    similar, waited = 1, 0.0
    while similar < times and waited < READ_LIMIT_S:
        await asyncio.sleep(READ_GAP_S)
        waited += READ_GAP_S
        new = np.asarray(link.state().posture, float)
        similar = similar + 1 if np.max(np.abs(new - posture), initial=0.0) < READ_SIMILAR_RAD else 1
        posture = new
    return posture


async def _position_stream(ctx, joint: int, replies: PositionReplies):
    while True:
        yield replies(joint, ctx.link.state().posture)
        await asyncio.sleep(ctx.server.config.stream_period_s)


async def stop_positions(ctx, words):
    ctx.server.stop_streams(ctx.client, "position")
    return reply("OK")


def stop_now(link, words) -> bytes:
    """ZMO STOP, done at once on the calling thread (the server calls it as soon as it reads it)."""
    reason = printable(" ".join(words), MAX_REASON) or "emergency stop (server)"
    return reply("OK") if link.emergency_stop(reason) else reply("E", "no robot connected")


async def emergency_stop(ctx, words):
    return stop_now(ctx.link, words)


async def resume(ctx, words):
    ctx.link.safety()
    await ctx.link.call(ctx.link.session.resume)
    return reply("OK")


# -- ZSM: raw servo access (potentiometer values, calibration, PID, ROM) ---------------------------

async def raw_command(ctx, words):
    """No backend of ours exposes the servos' raw values: each says so."""
    ctx.link.require("raw")
    raise CommandError("raw servo access is not implemented")


async def stop_raw(ctx, words):
    ctx.server.stop_streams(ctx.client, "raw position")
    return reply("OK")


# -- ZTS: the touch sensors ----------------------------------------------------------------------

_TOUCH = re.compile(r"U([NPI]?)(C?)")


def _touch_request(action: str, words: tuple[str, ...]) -> tuple[str, bool, tuple[str, ...]]:
    """(mode, continuous, sensor ids) of ``U I``, ``UI``, ``UIC 3 4``, ``UC I`` (the serial form) ..."""
    match = _TOUCH.fullmatch(action)
    mode, continuous = match.group(1), bool(match.group(2))
    if not mode and words and _TOUCH.fullmatch("U" + words[0].upper()) and words[0]:
        extra = _TOUCH.fullmatch("U" + words[0].upper())
        mode, continuous, words = extra.group(1), continuous or bool(extra.group(2)), words[1:]
    if not mode:
        raise CommandError("expected U<mode>[C] [<sensor ids>] with mode N (notify), P (power off the limbs "
                           "grabbed) or I (raw values)")
    return mode, continuous, words


def _touch_continuous(action: str, words) -> bool:
    try:
        return _touch_request(action, words)[1]
    except CommandError:
        return False


def _sensor_ids(link, words) -> np.ndarray:
    n = link.robot.n_sensors
    ids = []
    for k, word in enumerate(words):
        if word in link.robot.sensor_index:
            ids.append(link.robot.sensor_index[word])
            continue
        sensor = integer(words, k, "sensor id")
        if not 0 <= sensor < n:
            raise CommandError(f"sensor {sensor}: expected 0 .. {n - 1} or a sensor name")
        ids.append(sensor)
    return np.array(ids, dtype=int) if ids else np.arange(n)


async def _touch_reading(link, mode: str, ids: np.ndarray) -> bytes:
    backend = link.require("touch")
    touch = np.asarray(link.state().touch, float)
    if mode == "I":
        raw = np.asarray(backend.raw_touch, float) if "calibrate" in backend.capabilities else touch
        return reply("U", *(float(v) for v in raw[ids]))
    pressed = ids[touch[ids] > TOUCH_NOTIFY]
    if mode == "N":
        return reply("U", *(w for k in pressed for w in (int(k), float(touch[k]))))
    mask = np.zeros(link.robot.n_sensors, dtype=bool)
    mask[pressed] = True
    return reply("U", "P", *await link.call(link.session.hold_limbs, mask))


def touch_command(action: str):
    async def run(ctx, words):
        mode, continuous, rest = _touch_request(action, words)
        ids = _sensor_ids(ctx.link, rest)
        ctx.link.require("touch")
        if continuous:
            return _touch_stream(ctx, mode, ids)
        return await _touch_reading(ctx.link, mode, ids)
    return run


async def _touch_stream(ctx, mode: str, ids: np.ndarray):
    while True:
        yield await _touch_reading(ctx.link, mode, ids)
        await asyncio.sleep(ctx.server.config.stream_period_s)


async def stop_touch(ctx, words):
    ctx.server.stop_streams(ctx.client, "touch")
    return reply("OK")


# -- ZGY: accelerometer and gyro -------------------------------------------------------------------

_IMU = re.compile(r"G([IRO]?)(C?)")


def _imu_request(action: str, words) -> tuple[str, bool]:
    match = _IMU.fullmatch(action)
    mode, continuous = match.group(1), bool(match.group(2))
    if not mode and words:
        extra = _IMU.fullmatch("G" + words[0].upper())
        if extra is not None:
            mode, continuous = extra.group(1), continuous or bool(extra.group(2))
    if not mode:
        raise CommandError("expected G<mode>[C] with mode I (raw accelerometer and gyro), R (rototranslation "
                           "matrix) or O (inclination and heading)")
    return mode, continuous


def _imu_continuous(action: str, words) -> bool:
    try:
        return _imu_request(action, words)[1]
    except CommandError:
        return False


def _imu_reading(link, mode: str) -> bytes:
    if mode == "O":
        link.require("imu")
        return reply("G", *(float(v) for v in link.state().orientation))
    if mode == "I":
        backend = link.require("physics")  # the simulated IMU; no serial backend reports it raw
        accel, gyro = backend.with_sim(lambda sim: sim.imu())
        return reply("G", *(float(v) for v in np.concatenate((accel, gyro))))
    link.require("base_pose")
    base = link.state().base_qpos
    if base is None:
        raise CommandError("the robot's pose is not known yet")
    rotation = np.zeros(9)
    mujoco.mju_quat2Mat(rotation, np.asarray(base[3:7], float))
    matrix = np.column_stack((rotation.reshape(3, 3), base[:3]))
    return reply("G", *(float(v) for v in matrix.ravel()))


def imu_command(action: str):
    async def run(ctx, words):
        mode, continuous = _imu_request(action, words)
        first = _imu_reading(ctx.link, mode)  # an unsupported mode fails now, not in the stream
        return _imu_stream(ctx, mode) if continuous else first
    return run


async def _imu_stream(ctx, mode: str):
    while True:
        yield _imu_reading(ctx.link, mode)
        await asyncio.sleep(ctx.server.config.stream_period_s)


async def stop_imu(ctx, words):
    ctx.server.stop_streams(ctx.client, "imu")
    return reply("OK")


# -- the parsers -----------------------------------------------------------------------------------

def motor_parser() -> CommandParser:
    zmo = CommandParser("MO", "motors")
    zmo.add("P", power, "P <joint> <0|1>: power joint off/on (-1 all)", shortcut=True)
    zmo.add("R", rotate, "R JR <joint> <angle_rad>: rotate a joint (-1 all)", shortcut=True)
    zmo.add("FR", force_rotate, "ZMO FR: the next R JR is sent even to where the joint goes already")
    replies = PositionReplies()
    zmo.add("D", functools.partial(read, replies),
            "D JR <joint> [<times>]: read a position (<times> similar readings; -1 continuous)",
            shortcut=True, stream=_reads_continuously, kind="position", now=functools.partial(read_now, replies))
    zmo.add("TD", stop_positions, "TD: stop continuous position readings", shortcut=True)
    zmo.add("STOP", emergency_stop, "ZMO STOP [<reason>]: emergency stop (hold, commands refused until RESUME)")
    zmo.add("RESUME", resume, "ZMO RESUME: accept commands again after a stop (soft start)")
    return zmo


def raw_parser() -> CommandParser:
    zsm = CommandParser("SM", "raw servo values")
    zsm.add("R", raw_command, "R JI <joint> <value>: rotate to a raw (potentiometer) value", shortcut=False)
    zsm.add("D", raw_command, "D JI <joint> [<times>]: read a raw position")
    zsm.add("TD", stop_raw, "ZSM TD: stop continuous raw readings")
    zsm.add("O", raw_command, "O <joint> <min> <max> <zero>: replace a joint's calibration", shortcut=True)
    zsm.add("PID", raw_command, "ZSM PID <joint> <p> <d> <e> <i>: PID parameters")
    zsm.add("VG", raw_command, "ZSM VG <joint> <addr> <size>: read servo ROM")
    zsm.add("VS", raw_command, "ZSM VS <joint> <addr> <size> <value>: write servo ROM")
    zsm.add("FR", force_rotate, "ZSM FR: force the next R JI")
    return zsm


def touch_parser() -> CommandParser:
    zts = CommandParser("TS", "touch sensors")
    for action in ("U", "UI", "UN", "UP", "UC", "UIC", "UNC", "UPC"):
        zts.add(action, touch_command(action), "U<mode>[C] [<sensor ids>]: touch (N notify, P power off "
                "grabbed limbs, I raw; C continuous)" if action == "U" else "", shortcut=True,
                stream=lambda words, a=action: _touch_continuous(a, words), kind="touch")
    zts.add("TU", stop_touch, "TU: stop continuous touch readings", shortcut=True)
    return zts


def imu_parser() -> CommandParser:
    zgy = CommandParser("GY", "accelerometer and gyro")
    for action in ("G", "GI", "GR", "GO", "GC", "GIC", "GRC", "GOC"):
        zgy.add(action, imu_command(action), "G<mode>[C]: I raw accelerometer and gyro, R rototranslation "
                "matrix (3x4, row-major), O inclination and heading; C continuous" if action == "G" else "",
                shortcut=True, stream=lambda words, a=action: _imu_continuous(a, words), kind="imu")
    zgy.add("TG", stop_imu, "TG: stop continuous accelerometer and gyro readings", shortcut=True)
    return zgy
