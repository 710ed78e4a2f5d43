"""The editor's commands (parser ZED, no shortcuts): touch, the pedal, remember, joints and postures,
keyframes, undo and redo, open and save, the cursor, play and stop; each calls the editor core's
API (app/core/editor.py) on the editor's thread, so a script makes and teaches a motion without
the window, or through the window's own editor (Robot → Serve).  Qt-free.

What the editor says while a command runs (``Editor.message``) becomes the reply's text.
"""

from __future__ import annotations

import numpy as np

from app.core.backends import BackendError
from app.server.link import reply
from app.server.parsing import CommandError, CommandParser, number, numbers
from robot.errors import InputError


def _run_saying(editor, call):
    """(what ``call()`` returned, the messages the editor emitted meanwhile)."""
    said: list[str] = []
    editor.message.connect(said.append)
    try:
        return call(), said
    finally:
        editor.message.disconnect(said.append)


async def _do(ctx, call):
    try:
        return await ctx.link.call(_run_saying, ctx.link.editor, call)
    except (InputError, BackendError) as exc:
        raise CommandError(str(exc)) from None
    except OSError as exc:
        raise CommandError(f"{exc.filename or ''}: {exc.strerror or exc}".lstrip(": ")) from None


def editor_command(body):
    """A command whose body runs on the editor's thread: ``body(editor, words)`` returns the reply's
    words, or None when the editor did nothing (the reply is ``E`` with what the editor said)."""
    async def run(ctx, words):
        editor = ctx.link.editor
        result, said = await _do(ctx, lambda: body(editor, words))
        if result is None:
            raise CommandError(said[-1] if said else "nothing to do")
        return reply(*result)
    return run


def _touch(editor, words):
    if not words or len(words) % 2:
        raise CommandError("expected ZED TOUCH <sensor> <intensity> [<sensor> <intensity> ...]")
    intensities = {}
    for k in range(0, len(words), 2):
        intensities[words[k]] = number(words, k + 1, f"intensity of {words[k]}")
    delta = editor.touch(intensities)
    return ("DELTA", *(float(v) for v in delta))


def _pedal(editor, words):
    side = words[0].upper() if words else ""
    if side in ("D", "DOWN"):
        return ("OK",) if editor.pedal_down() else None
    if side in ("U", "UP"):
        example = editor.pedal_up()
        return ("OK", "taught") if example is not None else ("OK", "nothing", "taught")
    raise CommandError("expected ZED PEDAL D (down: show what the last touch meant) or ZED PEDAL U (up)")


def _remember(editor, words):
    return ("OK",) if editor.remember() is not None else None


def _set_joint(editor, words):
    if len(words) != 2:
        raise CommandError("expected ZED SET <joint name or index> <angle_rad>")
    joint = words[0] if words[0] in editor.robot.joint_index else int(number(words, 0, "joint"))
    editor.set_joint(joint, number(words, 1, "angle (rad)"))
    return ("OK",)


def _posture(editor, words):
    if words:
        editor.set_posture(np.array(numbers(words, "angle")))
    return ("POSTURE", *(float(a) for a in editor.posture()))


def _cursor(editor, words):
    if words:
        editor.cursor_s = number(words, 0, "cursor time (s)")
    return ("CURSOR", float(editor.cursor_s))


def _undo(editor, words):
    if not editor.undo():
        raise CommandError("nothing to undo")
    return ("OK",)


def _redo(editor, words):
    if not editor.redo():
        raise CommandError("nothing to redo")
    return ("OK",)


def _open(editor, words):
    if len(words) != 1:
        raise CommandError("expected ZED OPEN <motion file> (a path without spaces)")
    editor.open(words[0])
    return ("OK",)


def _save(editor, words):
    if len(words) > 1:
        raise CommandError("expected ZED SAVE [<motion file>] (a path without spaces)")
    try:
        path = editor.save(words[0] if words else None)
    except ValueError as exc:
        raise CommandError(str(exc)) from None
    return ("OK", str(path))


def _call(method: str):
    """A command that only calls ``editor.<method>()`` and answers OK."""
    def body(editor, words):
        getattr(editor, method)()
        return ("OK",)
    return body


def _state(editor, words):
    motion = editor.motion
    return ("STATE", "keyframes", len(motion.keyframes), "duration", float(motion.duration_s),
            "cursor", float(editor.cursor_s), "dirty", int(editor.dirty), "teaching", int(editor.teaching.active),
            "playing", int(editor.playing), "path", str(editor.path) if editor.path else "-")


def _user(editor, words):
    if len(words) != 1:
        raise CommandError("expected ZED USER <name>")
    editor.select_user(words[0])
    return ("OK",)


def _connect(editor, words):
    if len(words) != 1:
        raise CommandError("expected ZED CONNECT <backend> (model, sim[:ENV][,stand], serial:DEVICE[@BAUD], ...)")
    return ("OK", editor.connect(words[0]))


def editor_parser() -> CommandParser:
    zed = CommandParser("ED", "the editor")
    commands = [
        ("TOUCH", _touch, "<sensor> <intensity> ...: a touch, interpreted and applied at the cursor"),
        ("PEDAL", _pedal, "D|U: pedal down (show the meaning of the last touch) or up (teach it)"),
        ("REMEMBER", _remember, ": what is on show is what the last touch should have done"),
        ("SET", _set_joint, "<joint> <angle_rad>: a joint at the cursor"),
        ("POSTURE", _posture, "[<angles>]: the posture at the cursor (set it when given)"),
        ("KEY", _call("add_keyframe"), ": a keyframe at the cursor"),
        ("CURSOR", _cursor, "[<t_s>]: the cursor (move it when given)"),
        ("UNDO", _undo, ": undo one step"),
        ("REDO", _redo, ": redo one step"),
        ("NEW", _call("new"), ": a new motion"),
        ("OPEN", _open, "<file>: open a motion"),
        ("SAVE", _save, "[<file>]: save the motion (to its own file, or this one)"),
        ("PLAY", _call("play"), ": play the motion from the cursor"),
        ("PAUSE", _call("pause"), ": pause"),
        ("STOP", _call("stop"), ": stop and go back to 0 s"),
        ("STATE", _state, ": keyframes, duration, cursor, unsaved, teaching, playing, path"),
        ("USER", _user, "<name>: whose meanings interpret the touches"),
        ("CONNECT", _connect, "<backend>: connect another robot backend"),
    ]
    for action, body, usage in commands:
        zed.add(action, editor_command(body), f"ZED {action} {usage}")
    return zed
