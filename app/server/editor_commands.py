"""The editor's commands (parser ZED, no shortcuts): touch, the pedal, remember, joints and postures,
keyframes, undo and redo, open and save, the cursor, play and stop; each calls the editor core's
API (app/core/editor.py) on the editor's thread, so a script makes and teaches a motion without
the window, or through the window's own editor (Robot → Serve).  Qt-free.

What the editor says while a command runs (``Editor.message``) becomes the reply's text.  What
may take long stays off the editor's thread: motion files are read and written by the server's
MotionFiles (a child process; only the document's swap or its saved mark is done on the editor's
thread), a user's meanings are loaded and a backend is opened on a worker thread.  SET and
POSTURE with angles edit the posture at the cursor of either kind of document (a CPG's offsets
move to it); KEY answers ``E`` on a CPG document, which has no keyframes.
"""

from __future__ import annotations

import asyncio
from pathlib import Path

import numpy as np

from app.core.backends import BackendError
from app.server.link import reply
from app.server.parsing import CommandError, CommandParser, integer, number, numbers
from interpret.taught_example import meanings
from robot.errors import InputError


def run_saying(editor, call):
    """(what ``call()`` returned, the messages the editor emitted meanwhile)."""
    said: list[str] = []
    editor.message.connect(said.append)
    try:
        return call(), said
    finally:
        editor.message.disconnect(said.append)


async def _do(ctx, call):
    try:
        return await ctx.link.call(run_saying, ctx.link.editor, call)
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


def _keyframes_only(editor, action: str) -> None:
    if not editor.document.has_keyframes:
        raise CommandError(f"ZED {action}: the document is a {editor.document.label} motion, which has no "
                           "keyframes (set its oscillators with Y PC, or open a keyframe motion)")


def _set_joint(editor, words):
    if len(words) != 2:
        raise CommandError("expected ZED SET <joint name or index> <angle_rad>")
    joint = words[0] if words[0] in editor.robot.joint_index else integer(words, 0, "joint")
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


async def open_file(ctx, word: str) -> None:
    """Open the motion file ``word`` as the document: read in the server's file worker (size
    capped), swapped in on the editor's thread."""
    path = Path(word)
    motion = await ctx.server.files.load(path, ctx.link.robot)
    await _do(ctx, lambda: ctx.link.editor.open_loaded(path, motion))


async def _open(ctx, words):
    if len(words) != 1:
        raise CommandError("expected ZED OPEN <motion file> (a path without spaces)")
    await open_file(ctx, words[0])
    return reply("OK")


def _save_copy(editor, words):
    """(on the editor's thread) What the save writes, as the window takes it (``Editor.save_copy``)."""
    try:
        return editor.save_copy(words[0] if words else None)
    except ValueError as exc:  # no file yet, and none named
        raise CommandError(str(exc)) from None


async def _save(ctx, words):
    """The copy is taken on the editor's thread, written by the file worker, then marked saved on
    the editor's thread (unless edited meanwhile, or another document was opened)."""
    if len(words) > 1:
        raise CommandError("expected ZED SAVE [<motion file>] (a path without spaces)")
    editor = ctx.link.editor
    copy, _ = await _do(ctx, lambda: _save_copy(editor, words))
    await ctx.server.files.save(copy.motion, copy.target, ctx.link.robot)
    await _do(ctx, lambda: editor.saved(copy.target, copy.revision, copy.document))
    return reply("OK", str(copy.target))


def _add_keyframe(editor, words):
    _keyframes_only(editor, "KEY")
    editor.add_keyframe()
    return ("OK",)


def _call(method: str):
    """A command that only calls ``editor.<method>()`` and answers OK."""
    def body(editor, words):
        getattr(editor, method)()
        return ("OK",)
    return body


def _state(editor, words):
    document = editor.document
    return ("STATE", *document.describe(), "duration", float(document.duration_s),
            "cursor", float(editor.cursor_s), "dirty", int(editor.dirty), "teaching", int(editor.teaching.active),
            "playing", int(editor.playing), "path", str(editor.path) if editor.path else "-")


def _use_user(editor, loaded) -> tuple[str]:
    if editor.teaching.active:
        editor.pedal_up()
    editor.teaching.use_user(loaded)
    editor.message.emit(f"User {loaded.user}: {meanings(editor.teaching.interpreter.n_examples)}")
    return ("OK",)


async def _user(ctx, words):
    """The user's meanings are loaded on a worker thread (100k examples take seconds)."""
    if len(words) != 1:
        raise CommandError("expected ZED USER <name>")
    teaching = ctx.link.editor.teaching
    loaded = await asyncio.to_thread(teaching.load_user, words[0])
    result, _ = await _do(ctx, lambda: _use_user(ctx.link.editor, loaded))
    return reply(*result)


async def _connect(ctx, words):
    """As the window connects (app.gui.robot_connector): the connection is made on the editor's thread
    (``Editor.begin_connect``), the backend opened on a worker thread while the robot connected
    meanwhile stays stoppable, swapped in on the editor's thread (``Editor.finish_connect``), and
    the robot it replaces closed on a worker thread.  A command cancelled meanwhile (the client
    went, or K) cancels the connection, which still ends: what it opened is closed, never used."""
    if len(words) != 1:
        raise CommandError("expected ZED CONNECT <backend> (model, sim[:ENV][,stand], serial:DEVICE[@BAUD], ...)")
    editor = ctx.link.editor
    connecting, _ = await _do(ctx, lambda: editor.begin_connect(words[0]))
    swap = asyncio.create_task(_open_and_swap(ctx, connecting))
    try:
        return await asyncio.shield(swap)
    except asyncio.CancelledError:
        connecting.cancelled.set()
        swap.add_done_callback(lambda task: task.cancelled() or task.exception())  # nobody waits for its reply
        raise


async def _open_and_swap(ctx, connecting) -> bytes:
    editor = ctx.link.editor
    try:
        safety, problem = await asyncio.to_thread(connecting.open), None
    except BackendError as exc:
        safety, problem = None, CommandError(str(exc))
    unused, _ = await _do(ctx, lambda: editor.finish_connect(connecting, safety))
    if unused is not None:
        await asyncio.to_thread(unused.close)
    if problem is not None:
        raise problem
    if safety is None or unused is safety:
        raise CommandError(f"connecting {connecting.spec} was cancelled")
    return reply("OK", safety.backend.name)


def editor_parser() -> CommandParser:
    zed = CommandParser("ED", "the editor")
    commands = [
        ("TOUCH", _touch, "<sensor> <intensity> ...: a touch, interpreted and applied at the cursor"),
        ("PEDAL", _pedal, "D|U: pedal down (show the meaning of the last touch) or up (teach it)"),
        ("REMEMBER", _remember, ": what is on show is what the last touch should have done"),
        ("SET", _set_joint, "<joint> <angle_rad>: a joint at the cursor"),
        ("POSTURE", _posture, "[<angles>]: the posture at the cursor (set it when given)"),
        ("KEY", _add_keyframe, ": a keyframe at the cursor"),
        ("CURSOR", _cursor, "[<t_s>]: the cursor (move it when given)"),
        ("UNDO", _undo, ": undo one step"),
        ("REDO", _redo, ": redo one step"),
        ("NEW", _call("new"), ": a new motion"),
        ("OPEN", None, "<file>: open a motion"),
        ("SAVE", None, "[<file>]: save the motion (to its own file, or this one)"),
        ("PLAY", _call("play"), ": play the motion from the cursor"),
        ("PAUSE", _call("pause"), ": pause"),
        ("STOP", _call("stop"), ": stop and go back to 0 s"),
        ("STATE", _state, ": keyframes, duration, cursor, unsaved, teaching, playing, path"),
        ("USER", None, "<name>: whose meanings interpret the touches"),
        ("CONNECT", None, "<backend>: connect another robot backend"),
    ]
    off_thread = {"OPEN": _open, "SAVE": _save, "USER": _user, "CONNECT": _connect}
    for action, body, usage in commands:
        zed.add(action, off_thread[action] if body is None else editor_command(body), f"ZED {action} {usage}")
    return zed
