"""Motion files read and written for the server's clients, away from its threads.  Qt-free.

Parsing or formatting a large JSON motion holds the interpreter lock for most of its time (in
``json.loads``, one call), so a worker thread would still stall the server's loop and with it the
emergency stop.  The work runs in a child process instead (``python -m app.server.files``,
started on first use: not multiprocessing, which would import the parent's main script again),
one request at a time; what crosses over is an absolute path and the motion, pickled CHUNK
keyframes at a time (one pickle call holds the lock too, the longer the more it pickles), with
pickle's protocol 4: protocol 5 unpickles each numpy array as a view of a memoryview of the pickle,
two more objects the garbage collector tracks per array, and a full collection over a big motion
then holds the lock for tens of milliseconds, on whichever thread it falls.  A file
larger than ``max_bytes`` is refused by its size before anything is read.  MuJoCo keyframe files
(.xml) need the robot model, which does not pickle, and are read and written in this process, on
the caller's worker thread (under the same cap).
"""

from __future__ import annotations

import asyncio
import dataclasses
import os
import pickle
import struct
import subprocess
import sys
import threading
from dataclasses import dataclass
from pathlib import Path

from app.server.parsing import CommandError
from robot.formats.motion_io import load_motion, save_motion
from robot.motion import KeyframeMotion

MAX_OPEN_BYTES = 64 * 1024 * 1024  # about 90k keyframes of a 22-joint robot
CHUNK = 128  # keyframes pickled in one call (about 1 ms, the lock held throughout)
PROTOCOL = 4  # arrays unpickled own their data (protocol 5's are views: three tracked objects more each)
IN_PROCESS_SUFFIXES = (".xml",)  # need the robot model, which does not pickle
ROOT = Path(__file__).resolve().parents[2]
_LENGTH = struct.Struct("!Q")


@dataclass(frozen=True)
class Failure:
    """What went wrong in the child, as text: the project's errors do not all unpickle."""

    message: str


@dataclass(frozen=True)
class Packed:
    """A motion as pickled pieces: ``whole`` (a CPG motion, small), or a keyframe motion's fields
    and its keyframes in chunks of CHUNK."""

    whole: bytes | None = None
    fields: dict | None = None
    chunks: tuple[bytes, ...] = ()


def pack(motion) -> Packed:
    if not isinstance(motion, KeyframeMotion):  # immutable (a CPG): pickled whole
        return Packed(whole=pickle.dumps(motion, protocol=PROTOCOL))
    fields = {f.name: getattr(motion, f.name) for f in dataclasses.fields(motion) if f.name != "keyframes"}
    keyframes = motion.keyframes
    return Packed(fields=fields, chunks=tuple(pickle.dumps(keyframes[k:k + CHUNK], protocol=PROTOCOL)
                                              for k in range(0, len(keyframes), CHUNK)))


def unpack(packed: Packed):
    if packed.whole is not None:
        return pickle.loads(packed.whole)
    keyframes = []
    for chunk in packed.chunks:
        keyframes += pickle.loads(chunk)
    return KeyframeMotion(keyframes=keyframes, **packed.fields)


def _load(path: str, joint_names: list[str]) -> Packed:
    return pack(load_motion(path, joint_names))


def _save(packed: Packed, path: str) -> None:
    save_motion(unpack(packed), path)


JOBS = {"load": _load, "save": _save}


def _write(stream, value) -> None:
    data = pickle.dumps(value, protocol=PROTOCOL)
    stream.write(_LENGTH.pack(len(data)) + data)
    stream.flush()


def _read(stream):
    header = stream.read(_LENGTH.size)
    if len(header) < _LENGTH.size:
        raise EOFError("the file worker closed its pipe")
    (size,) = _LENGTH.unpack(header)
    data = stream.read(size)
    if len(data) < size:
        raise EOFError("the file worker closed its pipe")
    return pickle.loads(data)


def serve_jobs(requests, replies) -> None:
    """The child's loop: (job name, args) in, the result or a Failure out, until its input ends."""
    while True:
        try:
            job, args = _read(requests)
        except EOFError:
            return
        try:
            result = JOBS[job](*args)
        except (ValueError, OSError) as exc:  # a bad file, a folder that cannot be written ...
            result = Failure(str(exc) or type(exc).__name__)
        except Exception as exc:  # anything else is told too, not lost with the child
            result = Failure(f"internal error: {type(exc).__name__}: {exc}")
        _write(replies, result)


class MotionFiles:
    """Loads and saves motion files in a child process (started on first use, ended by ``close``).

    Parameters
    ----------
    max_bytes : the largest motion file ``load`` reads
    """

    def __init__(self, max_bytes: int = MAX_OPEN_BYTES):
        self.max_bytes = max_bytes
        self._child: subprocess.Popen | None = None
        self._lock = threading.Lock()  # one request at a time on the child's pipes

    def check_size(self, path: Path) -> None:
        """CommandError naming the file and the cap when ``path`` is larger than ``max_bytes``
        (a file that cannot be looked at is left to the reader, which says why)."""
        try:
            size = os.stat(path).st_size
        except OSError:
            return
        if size > self.max_bytes:
            raise CommandError(f"{path}: {size} bytes, larger than the {self.max_bytes} bytes a motion file "
                               "may have here: not opened")

    def load_now(self, path: Path, robot):
        """The motion in ``path`` for ``robot`` (its joints, in its order); CommandError naming
        the file when it cannot be read, is not a motion for the robot or is over the cap.  Blocks:
        call it from a worker thread (``load`` does, for an event loop)."""
        self.check_size(path)
        if path.suffix.lower() in IN_PROCESS_SUFFIXES:
            return load_motion(path, robot.joint_names, robot)
        return unpack(self._in_child("load", str(path.absolute()), list(robot.joint_names)))

    def save_now(self, motion, path: Path, robot=None) -> None:
        """Write ``motion`` (a copy nobody edits meanwhile) to ``path`` atomically; MuJoCo
        keyframes (.xml) are written here for ``robot``.  Blocks, as ``load_now`` does."""
        if path.suffix.lower() in IN_PROCESS_SUFFIXES:
            save_motion(motion, path, robot)
        else:
            self._in_child("save", pack(motion), str(path.absolute()))

    async def load(self, path: Path, robot):
        """``load_now`` on a worker thread."""
        return await asyncio.to_thread(self.load_now, path, robot)

    async def save(self, motion, path: Path, robot=None) -> None:
        """``save_now`` on a worker thread."""
        await asyncio.to_thread(self.save_now, motion, path, robot)

    def _in_child(self, job: str, *args):
        with self._lock:
            child = self._started()
            try:
                _write(child.stdin, (job, args))
                result = _read(child.stdout)
            except (OSError, EOFError, pickle.UnpicklingError):  # it died (killed, out of memory)
                self._end()
                raise CommandError("the file worker died; try again") from None
        if isinstance(result, Failure):
            raise CommandError(result.message)
        return result

    def _started(self) -> subprocess.Popen:
        if self._child is None or self._child.poll() is not None:
            environment = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT),
                                                                                    os.environ.get("PYTHONPATH")])))
            self._child = subprocess.Popen([sys.executable, "-m", "app.server.files"], stdin=subprocess.PIPE,
                                           stdout=subprocess.PIPE, cwd=ROOT, env=environment)
        return self._child

    def _end(self) -> None:
        child, self._child = self._child, None
        if child is not None:
            child.kill()
            child.wait()

    def close(self) -> None:
        """End the child (from any thread; a request in progress fails)."""
        child, self._child = self._child, None
        if child is not None:
            child.stdin.close()
            try:
                child.wait(timeout=2.0)
            except subprocess.TimeoutExpired:
                child.kill()
                child.wait()


if __name__ == "__main__":  # the child: the module's own names, so that what it pickles unpickles
    from app.server.files import serve_jobs as _serve

    _serve(sys.stdin.buffer, sys.stdout.buffer)
