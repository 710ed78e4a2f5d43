"""MeaningStore: the per-user meaning database (SQLite, stdlib sqlite3).  Qt-free.

One file (``meanings.sqlite`` in the user data folder) holds every user's taught examples.
WAL journal, ``synchronous=FULL``: each example is committed before ``add_example`` returns, so a
crash or a killed process loses nothing already taught, and copied from the log into the file
(a passive checkpoint), so that it does not hang on the log alone.  The schema version lives in
``PRAGMA user_version``; older files are migrated in one transaction.

An existing file is first opened read-only and checked (``PRAGMA integrity_check``, which also
compares every index with its table, up to ``INTEGRITY_CHECK_MAX_BYTES``, ``quick_check`` beyond;
the keys of users and examples, whose schema text a damaged byte can change; the write-ahead log,
where SQLite would drop every transaction after a damaged frame, ``interpret.store_wal``; the
schema version); only a sound file of a version this program reads is then switched to WAL and
written.  A damaged, newer, locked or read-only file is reported (``MeaningStoreError`` naming the
file) and never modified.  ``open_or_memory`` then recovers a damaged file into a new one and
keeps the damaged one beside (``interpret.store_recovery``); for the others it gives an in-memory
store, so the editor works for the session, and what is taught into it is written to a session
file that the import reads (``interpret.store_session``).

Vectors are float64 BLOBs (little-endian); a touch is stored sparse, its pressed sensors only
(``interpret.store_schema.touch_blob``), since a touch presses a few of many sensors.  A row that
cannot be read, or whose values do not match its CRC-32 (``interpret.store_schema.row_crc``: a
byte changed inside a value, which SQLite's own check cannot see), is skipped and reported
(``last_skipped``), never fatal.  A meaning that cannot be stored (disk full) stays ``pending``
for ``retry_pending`` or ``export_pending``, and is written to the pending journal
(``interpret.store_journal``: beside the file, else in the temporary or home folder), which the
next open adds to the database.  Import and export files: ``interpret.meaning_files``.
"""

from __future__ import annotations

import itertools
import os
import sqlite3
import stat
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager, nullcontext, suppress
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import quote

import numpy as np

from interpret import store_recovery, store_wal
from interpret.meaning_files import read_meanings, write_meanings
from interpret.shared_meanings import PriorChoice
from interpret.store_journal import journal_files, write_journal
from interpret.store_packs import PACK_MIN_ROWS, pack_row, read_pack, write_pack
from interpret.store_schema import (
    CRC_FUNCTION,
    SCHEMA_VERSION,
    SPARSE_MARK,
    SPARSE_PAIR,
    VECTOR_DTYPE,
    add_crc_function,
    migrate,
    row_crc,
    sparse_touch,
    sql_row_crc,
    touch_blob,
    vector_blob,
)
from interpret.store_session import SessionFile
from interpret.taught_example import MAGNITUDE_LIMIT, Example, MeaningStoreError
from robot.formats.regular_files import NOT_REGULAR

SQLITE_HEADER = b"SQLite format 3\x00"
INTEGRITY_CHECK_MAX_BYTES = 2 << 30  # integrity_check (every index against its table) up to this size, else quick_check
LOAD_CHUNK_ROWS = 5000
CRC_MISMATCH = ("its values do not match their checksum: the file is damaged there (a byte changed inside the row, "
                "which SQLite's own check cannot see)")
CHUNK_ROWS = 2000  # rows an import commits, or an export reads, per hold of the store's lock
_imports = itertools.count(1)  # numbers the staging tables of imports running at once


class MeaningStoreDamaged(MeaningStoreError):
    """A meaning database whose pages or indexes are damaged: never written (``open_or_memory``
    recovers what it holds into a new file)."""


class MeaningStoreReadOnly(MeaningStoreError):
    """A sound meaning database that this program may read but not write."""


@dataclass(frozen=True)
class SkippedRow:
    """An example row that could not be read, and why."""

    id: int
    reason: str


@dataclass
class StoredArrays:
    """A user's examples for one robot as arrays (one row per example, oldest first), read-only:
    an interpreter taught them keeps them as they are."""

    touch: np.ndarray  # (E, n_sensors)
    context: np.ndarray  # (E, n_context)
    delta: np.ndarray  # (E, n_joints)
    ids: np.ndarray  # (E,) row ids
    skipped: list[SkippedRow]
    version: int = 0  # examples_version(user, robot) of these rows, read with them


def blob_vector(blob: object, name: str) -> np.ndarray:
    """A stored vector, or ValueError saying what is wrong with it."""
    if not isinstance(blob, bytes):
        raise ValueError(f"{name}: expected a float64 vector, found {type(blob).__name__}")
    sparse = sparse_touch(blob) if name == "touch" else None
    if sparse is not None:
        n, sensors, values = sparse
        vector = np.zeros(n)
        vector[sensors] = values
        return vector
    if len(blob) % VECTOR_DTYPE.itemsize:
        raise ValueError(f"{name}: {len(blob)} bytes is not a whole number of float64 values")
    return np.frombuffer(blob, VECTOR_DTYPE)


def _lenient_text(raw: bytes) -> str:
    """Text columns of a damaged row still read (bad bytes become U+FFFD) instead of raising."""
    return raw.decode("utf-8", "replace")


def describe_sqlite_error(exc: BaseException) -> str:
    """What went wrong, in the user's terms, with SQLite's or the system's own words."""
    name = getattr(exc, "sqlite_errorname", "") or ""
    if name.startswith("SQLITE_FULL") or getattr(exc, "errno", None) == 28:
        return f"the disk is full ({exc})"
    if name.startswith(("SQLITE_BUSY", "SQLITE_LOCKED")):
        return f"locked by another program, perhaps another touchmotion ({exc})"
    if name.startswith("SQLITE_READONLY"):
        return f"the file or its folder is read-only ({exc})"
    if name.startswith(("SQLITE_CORRUPT", "SQLITE_NOTADB")) or isinstance(exc, UnicodeDecodeError):
        return f"the file is damaged ({exc})"
    if name.startswith(("SQLITE_CANTOPEN", "SQLITE_PERM", "SQLITE_AUTH")):
        return f"the file cannot be opened ({exc})"
    return str(exc)


def _is_damage(exc: BaseException) -> bool:
    """Whether SQLite found the file damaged (not locked, read-only or missing)."""
    name = getattr(exc, "sqlite_errorname", "") or ""
    return name.startswith(("SQLITE_CORRUPT", "SQLITE_NOTADB")) or isinstance(exc, UnicodeDecodeError)


class MeaningStore:
    """Users and their examples in one SQLite file (or in memory: ``persistent`` is False).

    Safe to call from a worker thread (``arrays``) while the GUI thread adds examples: every
    statement on the store's connection runs under one lock, and ``arrays`` reads a file through a
    connection of its own (WAL lets it read while the other writes), so teaching never waits for a
    load.
    """

    def __init__(self, path: str | Path, busy_timeout_s: float = 2.0):
        self.path = Path(path)
        self.persistent = True
        self.last_skipped: list[SkippedRow] = []
        self._pending: list[tuple[str, Example]] = []
        self._lock = threading.RLock()
        self._busy_timeout_s = busy_timeout_s
        if self._check_path():
            self._check_existing(busy_timeout_s)
        self._db = self._connect("rwc", busy_timeout_s)
        try:
            self._db.execute("PRAGMA journal_mode = WAL")
            self._db.execute("PRAGMA synchronous = FULL")
            self._migrate(self._db.execute("PRAGMA user_version").fetchone()[0])
        except sqlite3.DatabaseError as exc:
            self._db.close()
            raise MeaningStoreError(self.path, "file", f"cannot be written: {describe_sqlite_error(exc)}") from None
        self._identity = self._file_identity()
        self.kept: Path | None = None  # where the file's content went when it was deleted or replaced while open
        self.session: SessionFile | None = None  # where a store in memory writes what is taught into it
        self._init_journal()
        self._replay_journals()

    @classmethod
    def in_memory(cls, label: str | Path = ":memory:", source: sqlite3.Connection | None = None) -> MeaningStore:
        """A store that lives for this session only; a copy of ``source`` when given."""
        store = cls.__new__(cls)
        store.path = Path(label)
        store.persistent = False
        store._identity = None
        store.kept = None
        store.session = None
        store.last_skipped = []
        store._pending = []
        store._init_journal()
        store._lock = threading.RLock()
        store._db = sqlite3.connect(":memory:", isolation_level=None, check_same_thread=False)
        store._db.text_factory = _lenient_text
        add_crc_function(store._db)
        if source is not None:
            source.backup(store._db)
        store._db.execute("PRAGMA foreign_keys = ON")
        store._migrate(store._db.execute("PRAGMA user_version").fetchone()[0])
        return store

    @classmethod
    def open_or_memory(cls, path: str | Path, busy_timeout_s: float = 2.0
                       ) -> tuple[MeaningStore, MeaningStoreError | None]:
        """The store at ``path``; or, when it cannot be used, (an in-memory store, the reason).

        What is taught into a store in memory is written to a session file as it is taught
        (``interpret.store_session``, in the data folder: ``path``'s), and the reason says where.
        A sound file that is only read-only is copied into the memory store, so its meanings are
        still there.  A damaged file is recovered (``interpret.store_recovery``): what it still
        holds goes into a new file at ``path``, which is opened, and the damaged one is kept beside
        under another name; the problem then says so (the store is persistent).  When that cannot
        be done, the memory store holds what could be read.  The others (locked, newer, not a file)
        start empty.
        """
        try:
            return cls(path, busy_timeout_s), None
        except MeaningStoreDamaged as problem:
            store, told = cls._recovered(Path(path), problem, busy_timeout_s)
        except MeaningStoreError as problem:
            source = None
            if isinstance(problem, MeaningStoreReadOnly):
                with suppress(sqlite3.DatabaseError, MeaningStoreError):
                    source = cls._connect_path(Path(path), "ro", busy_timeout_s)
            try:
                store, told = cls.in_memory(path, source), problem
            except sqlite3.DatabaseError:
                store, told = cls.in_memory(path), problem
            finally:
                if source is not None:
                    source.close()
        if store.persistent:
            return store, told
        store.session = SessionFile(Path(path))
        return store, type(told)(told.path, told.where, f"{told.expected}; {store.session.note()}")

    @classmethod
    def _recovered(cls, path: Path, problem: MeaningStoreDamaged, busy_timeout_s: float
                   ) -> tuple[MeaningStore, MeaningStoreError]:
        """(the store on the recovered copy of the damaged file at ``path``, what was done)."""
        try:
            recovery = store_recovery.recover(path)
            store = cls(path, busy_timeout_s)
        except (OSError, sqlite3.DatabaseError, MeaningStoreError) as exc:
            why = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
            store = cls.in_memory(path)
            with suppress(OSError, sqlite3.DatabaseError):
                cls._read_into(path, store)
            return store, MeaningStoreError(path, "file", f"{problem.expected}. It could not be recovered into a "
                                            f"new file ({why}); the {store.count_all()} meanings it still holds are "
                                            "used for this session only: export them (Users → Export meanings)")
        return store, MeaningStoreError(path, "file", f"{problem.expected}. {recovery.describe()}; new meanings "
                                        "are saved in the new file")

    @staticmethod
    def _read_into(path: Path, store: MeaningStore) -> None:
        """Copy the readable rows of the damaged database at ``path`` into the memory ``store``."""
        with tempfile.TemporaryDirectory() as folder:
            copy = Path(folder) / "recovered.sqlite"
            store_recovery.copy_rows(path, copy)
            source = sqlite3.connect(copy)
            try:
                source.backup(store._db)
            finally:
                source.close()

    def count_all(self) -> int:
        """Every user's examples."""
        with self._sql("counting the examples") as db:
            return db.execute("SELECT count(*) FROM examples").fetchone()[0]

    @classmethod
    def read_copy(cls, path: str | Path, busy_timeout_s: float = 2.0) -> MeaningStore:
        """A session-only copy of the sound database at ``path``, read without writing to it (no
        migration, no WAL switch): for reading only, as the analyses do.  Raises MeaningStoreError
        when it is missing, damaged, newer or not a file."""
        probe = cls.__new__(cls)
        probe.path = Path(path)
        if not probe._check_file():
            raise probe._error("file", "not found; expected a meaning database")
        with suppress(MeaningStoreReadOnly):  # reading is all it does
            probe._check_existing(busy_timeout_s)
        try:
            source = cls._connect_path(probe.path, "ro", busy_timeout_s)
        except sqlite3.DatabaseError as exc:
            raise probe._error("file", f"cannot be opened: {describe_sqlite_error(exc)}") from None
        try:
            return cls.in_memory(path, source)
        except sqlite3.DatabaseError as exc:
            raise probe._error("file", f"cannot be read: {describe_sqlite_error(exc)}") from None
        finally:
            source.close()

    # -- opening -----------------------------------------------------------------------------

    def _error(self, where: str, expected: str) -> MeaningStoreError:
        return MeaningStoreError(self.path, where, expected)

    def _check_file(self) -> bool:
        """Whether there is a file at ``path``; MeaningStoreError when it is a folder, a pipe or a
        device (SQLite would wait on a pipe, or read a device without end), or a path the system
        does not take (a name too long, a folder that cannot be searched)."""
        try:
            kind = os.stat(self.path).st_mode
        except (FileNotFoundError, NotADirectoryError):
            return False
        except OSError as exc:
            raise self._error("file", f"cannot be opened ({exc.strerror or exc}); expected the meaning database "
                                      "file") from None
        if stat.S_ISDIR(kind):
            raise self._error("file", "is a folder; expected the meaning database file (move the folder away)")
        if not stat.S_ISREG(kind):
            raise self._error("file", f"{NOT_REGULAR}; expected the meaning database file")
        return True

    def _check_path(self) -> bool:
        """Whether there is a file at ``path`` (``_check_file``), its folder made when there is none."""
        exists = self._check_file()
        folder = self.path.parent
        try:
            folder.mkdir(parents=True, exist_ok=True)
            is_folder = folder.is_dir()
        except OSError as exc:
            raise self._error("folder", f"cannot create the data folder {folder} ({exc.strerror or exc})") from None
        if not is_folder:
            raise self._error("folder", f"{folder} is not a folder")
        return exists

    def _check_existing(self, busy_timeout_s: float) -> None:
        """Read-only: the header, the write-ahead log, ``integrity_check`` (``quick_check`` beyond
        INTEGRITY_CHECK_MAX_BYTES), the tables' keys and the schema version.  Nothing is written."""
        try:
            with open(self.path, "rb") as f:
                head = f.read(len(SQLITE_HEADER))
        except OSError as exc:
            raise self._error("file", f"cannot be read ({exc.strerror or exc})") from None
        if head and head != SQLITE_HEADER:
            raise self._error("byte 0", "expected an SQLite database (header 'SQLite format 3'); "
                                        "the file was not modified")
        if (log := store_wal.damage(self.path)) is not None:  # SQLite would drop what follows without a word
            raise MeaningStoreDamaged(self.path, log[0], f"{log[1]}; the files were not modified")
        try:
            db = self._connect_path(self.path, "ro", busy_timeout_s)
        except sqlite3.DatabaseError as exc:
            raise self._error("file", f"cannot be opened: {describe_sqlite_error(exc)}") from None
        try:
            check = "integrity_check" if self.path.stat().st_size <= INTEGRITY_CHECK_MAX_BYTES else "quick_check"
            problems = [row[0] for row in db.execute(f"PRAGMA {check}(5)")]
            version = db.execute("PRAGMA user_version").fetchone()[0]
            if problems == ["ok"] and (keys := _row_id_problem(db)):
                problems = [keys]
        except (sqlite3.DatabaseError, UnicodeDecodeError, OSError) as exc:  # the message may quote damaged bytes
            kind = MeaningStoreDamaged if _is_damage(exc) else MeaningStoreError
            raise kind(self.path, "file", f"not usable: {describe_sqlite_error(exc)}; the file was not modified") \
                from None
        finally:
            db.close()
        if problems != ["ok"]:
            raise MeaningStoreDamaged(self.path, "file", f"the file is damaged ({check}: "
                                                         f"{'; '.join(map(str, problems))}); the file was not modified")
        if version < 0:  # PRAGMA user_version is bytes 60-63 of the header, a signed 32-bit number
            raise MeaningStoreDamaged(self.path, "byte 60", f"the schema version is {version}, expected 0 to "
                                                            f"{SCHEMA_VERSION}: the file's header is damaged; the file "
                                                            "was not modified")
        if version > SCHEMA_VERSION:
            raise self._error("schema version", f"version {version} is newer than this program reads "
                                                f"({SCHEMA_VERSION}); update touchmotion (the file was not modified)")
        if not (os.access(self.path, os.W_OK) and os.access(self.path.parent, os.W_OK | os.X_OK)):
            raise MeaningStoreReadOnly(self.path, "file", "the file or its folder is read-only; the meanings can "
                                                          "be read but new ones cannot be saved (it was not modified)")

    @staticmethod
    def _connect_path(path: Path, mode: str, busy_timeout_s: float) -> sqlite3.Connection:
        """``mode`` ro or rwc.  Read-only in a folder we cannot write: immutable, as SQLite could not
        make the WAL index (-shm) there."""
        uri = f"file:{quote(str(path.absolute()))}?mode={mode}"
        if mode == "ro" and not os.access(path.parent, os.W_OK | os.X_OK):
            uri += "&immutable=1"
        db = sqlite3.connect(uri, uri=True, isolation_level=None, timeout=busy_timeout_s, check_same_thread=False)
        db.text_factory = _lenient_text
        add_crc_function(db)
        return db

    def _file_identity(self) -> tuple[int, int] | None:
        """(device, inode) of the file at ``path`` now; None when there is none."""
        try:
            info = os.stat(self.path)
        except OSError:
            return None
        return info.st_dev, info.st_ino

    def _connect(self, mode: str, busy_timeout_s: float) -> sqlite3.Connection:
        try:
            db = self._connect_path(self.path, mode, busy_timeout_s)
            db.execute("PRAGMA foreign_keys = ON")
        except sqlite3.DatabaseError as exc:
            raise self._error("file", f"cannot be opened: {describe_sqlite_error(exc)}") from None
        return db

    def _migrate(self, version: int) -> None:
        migrate(self._db, version)

    def close(self) -> None:
        with self._lock:
            if self.session is not None:
                self.session.flush()
            if self._moved():
                self._let_go()
            self._db.close()

    def _moved(self) -> bool:
        """Whether the file at ``path`` is no longer the one open (deleted, moved or replaced)."""
        return self.persistent and self._identity is not None and self._file_identity() != self._identity

    def _let_go(self) -> None:
        """The open file was deleted or replaced: copy what it holds beside ``path`` (``kept``), close
        it, and remove its write-ahead log and index, which SQLite leaves under ``path``'s names: the
        next program to open a file there would read that file through them."""
        with self._lock:
            if self._identity is None:
                return
            self._identity = None
            kept = self.path.with_name(f"{self.path.name}.kept-{time.strftime('%Y%m%d-%H%M%S')}")
            with suppress(sqlite3.DatabaseError, OSError):
                copy = sqlite3.connect(kept)
                try:
                    self._db.backup(copy)
                finally:
                    copy.close()
                self.kept = kept
            self._db.close()
            for suffix in ("-wal", "-shm"):
                with suppress(OSError):
                    os.unlink(f"{self.path}{suffix}")

    def __enter__(self) -> MeaningStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @contextmanager
    def _sql(self, doing: str, db: sqlite3.Connection | None = None) -> Iterator[sqlite3.Connection]:
        """Run statements on the store's connection under the lock (or on ``db``, a connection of the
        caller's own); an SQLite failure becomes a MeaningStoreError saying what failed."""
        shared = db is None or db is self._db
        with self._lock if shared else nullcontext():
            if self.persistent and (self._identity is None or self._moved()):  # SQLite would write to the
                # old file (lost at exit), or read the new one through the old one's write-ahead log
                self._let_go()
                kept = f"; what it held is copied to {self.kept}" if self.kept else ""
                raise self._error(doing, "the file was deleted, moved or replaced by another program while it "
                                         f"was open{kept}; nothing more is read from it or written to it "
                                         "(export the meanings kept for this session, then restart)")
            try:
                yield self._db if shared else db
            except sqlite3.IntegrityError:  # a rule of ours (a unique name): the caller says what it means
                raise
            except sqlite3.DatabaseError as exc:
                raise self._error(doing, describe_sqlite_error(exc)) from None
            except UnicodeDecodeError as exc:  # a message or name quoting damaged bytes
                raise self._error(doing, f"the file is damaged ({exc})") from None

    @contextmanager
    def _transaction(self, doing: str, db: sqlite3.Connection | None = None) -> Iterator[sqlite3.Connection]:
        with self._sql(doing, db) as db:
            db.execute("BEGIN IMMEDIATE")
            try:
                yield db
                db.execute("COMMIT")
            except BaseException:
                with suppress(sqlite3.DatabaseError):
                    db.execute("ROLLBACK")
                raise

    @staticmethod
    @contextmanager
    def _snapshot(db: sqlite3.Connection) -> Iterator[None]:
        """One read transaction: the statements inside see the same rows, whatever other programs write."""
        db.execute("BEGIN")
        try:
            yield
        finally:
            db.execute("COMMIT")

    @property
    def schema_version(self) -> int:
        with self._sql("reading the schema version") as db:
            return db.execute("PRAGMA user_version").fetchone()[0]

    # -- users -------------------------------------------------------------------------------

    def users(self) -> list[str]:
        with self._sql("reading the users") as db:
            return [row[0] for row in db.execute("SELECT name FROM users ORDER BY id")]

    def create_user(self, name: str) -> None:
        name = name.strip()
        if not name:
            raise ValueError("user name: expected a non-empty name")
        try:
            with self._sql("creating a user") as db:
                db.execute("INSERT INTO users(name, created) VALUES (?, ?)", (name, time.time()))
        except sqlite3.IntegrityError:
            raise ValueError(f"user name: {name!r} exists already") from None

    def ensure_user(self, name: str) -> None:
        if not name.strip():
            raise ValueError("user name: expected a non-empty name")
        with self._sql("creating a user") as db:
            db.execute("INSERT OR IGNORE INTO users(name, created) VALUES (?, ?)", (name, time.time()))

    def rename_user(self, old: str, new: str) -> None:
        new = new.strip()
        if not new:
            raise ValueError("user name: expected a non-empty name")
        try:
            with self._sql("renaming a user") as db:
                changed = db.execute("UPDATE users SET name = ? WHERE name = ?", (new, old)).rowcount
        except sqlite3.IntegrityError:
            raise ValueError(f"user name: {new!r} exists already") from None
        if not changed:
            raise ValueError(f"user: no user named {old!r}")

    def delete_user(self, name: str) -> None:
        with self._sql("deleting a user") as db:
            deleted = db.execute("DELETE FROM users WHERE name = ?", (name,)).rowcount
        if not deleted:
            raise ValueError(f"user: no user named {name!r}")

    def _user_id(self, name: str, db: sqlite3.Connection | None = None) -> int | None:
        row = (db or self._db).execute("SELECT id FROM users WHERE name = ?", (name,)).fetchone()
        return None if row is None else row[0]

    def users_with_counts(self, robot: str) -> list[tuple[str, int]]:
        """Every user (in the order created) and how many examples they have for ``robot``."""
        with self._sql("reading the users") as db:
            return [(name, count) for name, count in db.execute(
                "SELECT u.name, count(e.id) FROM users u LEFT JOIN examples e ON e.user_id = u.id AND e.robot = ? "
                "GROUP BY u.id ORDER BY u.id", (robot,))]

    # -- other users' meanings as a prior (interpret.shared_meanings) --------------------------

    def prior_choice(self, user: str, robot: str) -> PriorChoice | None:
        """Whose meanings ``user`` starts from on ``robot`` (``set_prior_choice``); None: their own only.
        A prior user deleted since takes their rows with them."""
        with self._sql("reading whose meanings the user starts from") as db:
            if db.execute("SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'meaning_priors'"
                          ).fetchone() is None:
                return None
            rows = db.execute("SELECT p.how, o.name, p.error_deg FROM meaning_priors p "
                              "JOIN users u ON u.id = p.user_id JOIN users o ON o.id = p.prior_user_id "
                              "WHERE u.name = ? AND p.robot = ? ORDER BY p.rank", (user, robot)).fetchall()
        if not rows:
            return None
        errors = tuple(float(row[2]) for row in rows if row[2] is not None)
        try:
            return PriorChoice(str(rows[0][0]), tuple(str(row[1]) for row in rows),
                               errors if len(errors) == len(rows) else ())
        except ValueError:  # rows another program wrote wrongly: as if none were chosen
            return None

    def set_prior_choice(self, user: str, robot: str, choice: PriorChoice | None) -> None:
        """Remember whose meanings ``user`` starts from on ``robot`` (None: their own only).  The
        table is made the first time (older programs leave it alone)."""
        if choice is not None:
            if user in choice.users:
                raise ValueError(f"users: {user} cannot start from their own meanings")
            known = set(self.users())
            missing = [name for name in choice.users if name not in known]
            if missing:
                raise ValueError(f"users: no user named {', '.join(map(repr, missing))}")
        with self._transaction("saving whose meanings the user starts from") as db:
            db.execute("CREATE TABLE IF NOT EXISTS meaning_priors ("
                       "user_id INTEGER NOT NULL REFERENCES users(id) ON DELETE CASCADE, robot TEXT NOT NULL, "
                       "rank INTEGER NOT NULL, how TEXT NOT NULL, "
                       "prior_user_id INTEGER NOT NULL REFERENCES users(id) ON DELETE CASCADE, "
                       "error_deg REAL, chosen REAL NOT NULL, PRIMARY KEY (user_id, robot, rank))")
            db.execute("INSERT OR IGNORE INTO users(name, created) VALUES (?, ?)", (user, time.time()))
            user_id = self._user_id(user, db)
            db.execute("DELETE FROM meaning_priors WHERE user_id = ? AND robot = ?", (user_id, robot))
            if choice is None:
                return
            errors = choice.errors_deg or (None,) * len(choice.users)
            db.executemany("INSERT INTO meaning_priors VALUES (?, ?, ?, ?, ?, ?, ?)",
                           [(user_id, robot, rank, choice.how, self._user_id(name, db), error, time.time())
                            for rank, (name, error) in enumerate(zip(choice.users, errors, strict=True))])

    # -- robots ------------------------------------------------------------------------------

    def register_robot(self, name: str, joints: list[str], sensors: list[str]) -> None:
        """Remember the joint and sensor names that this robot's example vectors are in."""
        import json

        with self._sql("registering the robot") as db:
            db.execute("INSERT OR REPLACE INTO robots(name, joints, sensors) VALUES (?, ?, ?)",
                       (name, json.dumps(list(joints)), json.dumps(list(sensors))))

    def robot_names(self, name: str) -> tuple[list[str], list[str]] | None:
        import json

        with self._sql("reading the robot's names") as db:
            row = db.execute("SELECT joints, sensors FROM robots WHERE name = ?", (name,)).fetchone()
        if row is None:
            return None
        try:
            joints, sensors = json.loads(row[0]), json.loads(row[1])
        except (ValueError, RecursionError):
            return None
        if not (isinstance(joints, list) and isinstance(sensors, list)):
            return None
        return joints, sensors

    # -- examples ----------------------------------------------------------------------------

    def add_example(self, user: str, example: Example) -> int:
        """Store ``example`` for ``user`` (created if new); committed before this returns.

        When it cannot be stored (disk full, file gone read-only), raises MeaningStoreError and keeps
        the example in ``pending``; the store stays usable.
        """
        try:
            row_id = self._insert(user, example)
        except MeaningStoreError:
            self._pending.append((user, example))
            self._save_journal()
            raise
        self._checkpoint()
        if self.session is not None:
            self.session.add(user, example, self.robot_names(example.robot))
        return row_id

    def _insert(self, user: str, example: Example) -> int:
        touch, context, delta = touch_blob(example.touch), vector_blob(example.context), vector_blob(example.delta)
        with self._transaction("saving a meaning") as db:
            db.execute("INSERT OR IGNORE INTO users(name, created) VALUES (?, ?)", (user, time.time()))
            user_id = self._user_id(user)
            # the id SQLite would give (the largest plus one), given here: the row's crc covers it
            row_id = db.execute("SELECT coalesce(max(id), 0) + 1 FROM examples").fetchone()[0]
            if not isinstance(row_id, int) or row_id > 2**63 - 1:  # ids at the end of the integers: SQLite's pick
                row_id = None
            crc = None if row_id is None else row_crc(
                row_id, user_id, example.robot, example.motion, example.keyframe_time_s, float(example.created),
                touch, context + delta, len(context))
            cursor = db.execute(
                "INSERT INTO examples(id, user_id, robot, motion, keyframe_time_s, touch, context, delta, created, "
                "crc) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (row_id, user_id, example.robot, example.motion, example.keyframe_time_s, touch, context, delta,
                 example.created, crc))
            return int(cursor.lastrowid)

    def _checkpoint(self) -> None:
        """Copy what the write-ahead log holds into the database file now (a passive checkpoint: it
        waits for no reader), so that a meaning taught does not live in the log alone, where a byte
        damaged or a log cut short would drop it (SQLite reads a log only up to its first bad frame).
        A checkpoint that cannot be done (a full disk) changes nothing: the log still holds it."""
        if self.persistent:
            with suppress(MeaningStoreError), self._sql("copying the log into the file") as db:
                db.execute("PRAGMA wal_checkpoint(PASSIVE)").fetchall()

    @property
    def pending(self) -> list[tuple[str, Example]]:
        """(user, example) pairs that could not be stored yet, oldest first."""
        return list(self._pending)

    def retry_pending(self) -> int:
        """Store the pending examples in order; returns how many were stored.  On the first one that
        still fails, raises MeaningStoreError and keeps it and the rest pending."""
        stored = 0
        try:
            while self._pending:
                user, example = self._pending[0]
                self._insert(user, example)
                self._pending.pop(0)
                stored += 1
        finally:
            if stored:
                self._save_journal()
        return stored

    # -- the pending journal (interpret/store_journal.py) ------------------------------------

    def _init_journal(self) -> None:
        self.journal: list[Path] = []  # the files holding the pending meanings now
        self.journal_problem: str | None = None  # why they are in no file, when they are not
        self.replayed: list[tuple[Path, str, int]] = []  # journals added at open: (file, user, count)
        self.unreplayed: list[str] = []  # journals found at open that could not be added, and why

    def _save_journal(self) -> None:
        """Write the pending meanings to the journal (or remove it when none is left)."""
        if not self.persistent:
            return

        try:
            self.journal = write_journal(self.path, self._pending, self.journal,
                                         lambda path, user, examples: write_meanings(path, user, examples, {}))
            self.journal_problem = None
        except OSError as exc:
            self.journal_problem = str(exc)

    def _replay_journals(self) -> None:
        """Add the meanings of the journals a session that could not store them left."""
        for path in journal_files(self.path):
            try:
                user, count = self.import_user(path)
            except MeaningStoreError as exc:
                self.unreplayed.append(str(exc))
                continue
            with suppress(OSError):
                path.unlink()
            self.replayed.append((path, user, count))

    def pending_note(self) -> str:
        """Where the pending meanings are kept, in a few words for a message."""
        if not self._pending:
            return ""
        if self.journal:
            return (f"kept in {', '.join(map(str, self.journal))} and added to the database when it is next "
                    "opened")
        if self.journal_problem:
            return f"kept in memory only ({self.journal_problem}): export them before closing"
        return "kept in memory for this session"

    def export_pending(self, path: str | Path) -> int:
        """Write the pending examples to a meanings file (JSON or CSV by suffix) that ``import_user``
        reads back; they stay pending.  Returns the count."""
        user = self._pending[0][0] if self._pending else ""
        return write_meanings(path, user, [e for _, e in self._pending], {})

    def examples(self, user: str, robot: str | None = None) -> list[Example]:
        """``user``'s examples (for ``robot``, or all), oldest first; unreadable rows are left out and
        listed in ``last_skipped``."""
        query = ("SELECT e.id, e.robot, e.motion, e.keyframe_time_s, e.touch, e.context, e.delta, e.created, "
                 "e.user_id, e.crc FROM examples e JOIN users u ON u.id = e.user_id WHERE u.name = ?")
        params: tuple = (user,)
        if robot is not None:
            query += " AND e.robot = ?"
            params += (robot,)
        out, skipped = [], []
        after = -1
        while True:  # in chunks, the lock let go between them: teaching on another thread goes on
            with self._sql("reading the examples") as db:
                rows = db.execute(query + " AND e.id > ? ORDER BY e.id LIMIT ?",
                                  (*params, after, CHUNK_ROWS)).fetchall()
            if not rows:
                break
            after = rows[-1][0]
            for row_id, robot_name, motion, key_t, touch, context, delta, created, user_id, crc in rows:
                try:
                    if key_t is not None and not isinstance(key_t, (int, float)):
                        raise ValueError(f"keyframe_time_s: expected a number, found {key_t!r}")
                    if crc is not None and crc != sql_row_crc(row_id, user_id, robot_name, motion, key_t, created,
                                                              touch, context, delta):
                        raise ValueError(CRC_MISMATCH)
                    out.append(Example(blob_vector(touch, "touch"), blob_vector(context, "context"),
                                       blob_vector(delta, "delta"), str(robot_name), str(motion), key_t,
                                       float(created), row_id))
                except (ValueError, TypeError) as exc:
                    skipped.append(SkippedRow(row_id, str(exc)))
        self.last_skipped = skipped
        return out

    def count(self, user: str, robot: str | None = None) -> int:
        query = "SELECT count(*) FROM examples e JOIN users u ON u.id = e.user_id WHERE u.name = ?"
        params: tuple = (user,)
        if robot is not None:
            query += " AND e.robot = ?"
            params += (robot,)
        with self._sql("counting the examples") as db:
            return db.execute(query, params).fetchone()[0]

    def examples_version(self, user: str, robot: str) -> int:
        """The stamp of the last change to ``user``'s examples for ``robot`` (kept by the file's
        triggers, whichever program or connection wrote; interpret.store_schema): equal to the
        ``StoredArrays.version`` of an earlier ``arrays`` exactly when the rows are still the rows
        it read.  0 when they never had any."""
        with self._sql("reading the examples' version") as db:
            row = db.execute("SELECT c.stamp FROM example_changes c JOIN users u ON u.id = c.user_id "
                             "WHERE u.name = ? AND c.robot = ?", (user, robot)).fetchone()
        return 0 if row is None else int(row[0])

    def arrays(self, user: str, robot: str, sizes: tuple[int, int, int] | None = None,
               progress: Callable[[int, int], None] | None = None) -> StoredArrays:
        """``user``'s examples for ``robot`` as arrays: the fast loader (call it on a worker thread).

        Parameters
        ----------
        sizes : (n_sensors, n_context, n_joints) the rows must have; default the most common sizes.
            Rows of other sizes or with unreadable or non-finite vectors are skipped and reported.
        progress : called as ``progress(done, total)`` after each chunk of rows

        touch, context and delta are separate C-contiguous arrays.
        """
        reader = None
        if self.persistent:  # a connection of its own: teaching goes on meanwhile
            with suppress(MeaningStoreError):
                reader = self._connect("rw", self._busy_timeout_s)
        if reader is None:
            with self._lock:  # the pack written below holds what was read: no write of ours in between
                return self._arrays(self._db, user, robot, sizes, progress)
        try:
            return self._arrays(reader, user, robot, sizes, progress)
        finally:
            reader.close()
            self._checkpoint()  # what was taught meanwhile: its checkpoint waited for this read

    def _arrays(self, db: sqlite3.Connection, user: str, robot: str, sizes: tuple[int, int, int] | None,
                progress: Callable[[int, int], None] | None) -> StoredArrays:
        """``arrays`` read through ``db``: the store's connection (its lock held) or the loader's own."""
        with self._sql("reading the examples", db), self._snapshot(db):
            user_id = self._user_id(user, db)
            if sizes is None:
                sizes = self._common_sizes(db, user_id, robot)
            pack = read_pack(db, user_id, robot, sizes) if user_id is not None else None
            after = -1 if pack is None else pack.last_id
            ids, touch, vectors, skipped = self._read_rows(db, user_id, robot, sizes, after, progress)
            read = len(ids) + len(skipped)  # rows read one by one
            last_id = db.execute("SELECT max(id) FROM examples WHERE user_id = ? AND robot = ?",
                                 (user_id, robot)).fetchone()[0]
            version = db.execute("PRAGMA data_version").fetchone()[0]
            changes = db.execute("SELECT stamp FROM example_changes WHERE user_id = ? AND robot = ?",
                                 (user_id, robot)).fetchone()
        if pack is not None:
            skipped = [SkippedRow(i, reason) for i, reason in pack.skipped] + skipped
            if len(ids):
                ids, touch, vectors = (np.concatenate(pair) for pair in
                                       ((pack.ids, ids), (pack.touch, touch), (pack.vectors, vectors)))
            else:
                ids, touch, vectors = pack.ids, pack.touch, pack.vectors
        if self.persistent and user_id is not None and read >= PACK_MIN_ROWS:
            self._write_pack(db, user_id, robot, sizes, last_id, version, ids, touch, vectors, skipped)
        context = np.ascontiguousarray(vectors[:, :sizes[1]])
        delta = np.ascontiguousarray(vectors[:, sizes[1]:])
        for read_only in (touch, context, delta):  # the reading as it is: an interpreter keeps it without a copy
            read_only.flags.writeable = False
        self.last_skipped = skipped
        return StoredArrays(touch, context, delta, ids, skipped, 0 if changes is None else int(changes[0]))

    def _write_pack(self, db: sqlite3.Connection, user_id: int, robot: str, sizes: tuple[int, int, int],
                    last_id: int, version: int, ids: np.ndarray, touch: np.ndarray, vectors: np.ndarray,
                    skipped: list[SkippedRow]) -> None:
        """Pack what was just read through ``db``, unless another connection (another program, or
        this store teaching meanwhile) has written since: its change may not be in it.  A pack is
        only a cache, so a failure to write it (a full disk) changes nothing.  It is encoded before
        the write lock is taken: teaching waits for the write alone."""
        packed = pack_row(user_id, robot, sizes, last_id, ids, touch, vectors, [(s.id, s.reason) for s in skipped])
        with suppress(MeaningStoreError), self._transaction("packing the examples", db) as db:
            if db.execute("PRAGMA data_version").fetchone()[0] == version:
                write_pack(db, packed)

    def _read_rows(self, db: sqlite3.Connection, user_id: int | None, robot: str, sizes: tuple[int, int, int],
                   after: int, progress: Callable[[int, int], None] | None
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[SkippedRow]]:
        """(ids, touch, context and delta side by side, skipped rows) of the rows with id > ``after``."""
        total = db.execute("SELECT count(*) FROM examples WHERE user_id = ? AND robot = ? AND id > ?",
                           (user_id, robot, after)).fetchone()[0]
        n = sizes[0]
        widths = tuple(k * VECTOR_DTYPE.itemsize for k in sizes)
        header = SPARSE_MARK + int(min(n, 0xFFFF)).to_bytes(2, "little")
        fits = ("typeof(touch) = 'blob' AND typeof(context) = 'blob' AND typeof(delta) = 'blob' "
                "AND (length(touch) = ? OR (substr(touch, 1, 3) = ? AND (length(touch) - 3) % 10 = 0)) "
                "AND length(context) = ? AND length(delta) = ?")
        where = "WHERE user_id = ? AND robot = ? AND id > ? AND "
        params = (user_id, robot, after, widths[0], header, widths[1], widths[2])
        # one bytes object for the joined context and delta of a row, copied once into one array
        cursor = db.execute(f"SELECT id, touch, CAST(context || delta AS BLOB), motion, keyframe_time_s, created, crc "
                            f"FROM examples {where} {fits} ORDER BY id", params)
        rest = sizes[1] + sizes[2]
        touch = np.zeros((total, n), VECTOR_DTYPE)  # separate, contiguous arrays: the interpreters'
        vectors = np.empty((total, rest), VECTOR_DTYPE)  # passes over them run several times faster
        ids = np.empty(total, np.int64)
        damaged = np.zeros(total, bool)
        mismatched = np.zeros(total, bool)  # values that do not match the row's crc
        rows = 0
        while chunk := cursor.fetchmany(LOAD_CHUNK_ROWS):
            k = len(chunk)
            ids[rows:rows + k] = [row[0] for row in chunk]
            mismatched[rows:rows + k] = [
                crc is not None and crc != row_crc(row_id, user_id, robot, motion, key_t, created, row_touch, joined,
                                                   widths[1])
                for row_id, row_touch, joined, motion, key_t, created, crc in chunk]
            joined = b"".join([row[2] for row in chunk])
            vectors[rows:rows + k] = np.frombuffer(joined, VECTOR_DTYPE).reshape(k, rest)
            damaged[rows:rows + k] = _fill_touches(touch[rows:rows + k], [row[1] for row in chunk])
            rows += k
            if progress is not None:
                progress(rows, total)
        skipped = [] if rows == total else [  # rows of other sizes or types: rare, so read them apart
            SkippedRow(row_id, _size_problem(blobs, sizes)) for row_id, *blobs in db.execute(
                f"SELECT id, touch, context, delta FROM examples {where} NOT ({fits}) ORDER BY id", params)]
        if progress is not None and (rows < total or not total):
            progress(total, total)
        touch, vectors, ids, damaged = touch[:rows], vectors[:rows], ids[:rows], damaged[:rows]
        mismatched = mismatched[:rows]
        if mismatched.any():
            skipped += [SkippedRow(int(i), CRC_MISMATCH) for i in ids[mismatched]]
            damaged &= ~mismatched
            kept = ~mismatched
            touch, vectors, ids, damaged = touch[kept], vectors[kept], ids[kept], damaged[kept]
        if damaged.any():
            skipped += [SkippedRow(int(i), "touch: sparse sensor numbers must rise and stay below the sensor count")
                        for i in ids[damaged]]
            touch, vectors, ids = touch[~damaged], vectors[~damaged], ids[~damaged]
        # context and delta within +-MAGNITUDE_LIMIT (a NaN fails both comparisons); the touch's own
        # range is checked below, which a NaN fails too
        plausible = (vectors.max(axis=1, initial=0.0) <= MAGNITUDE_LIMIT) & (vectors.min(axis=1, initial=0.0)
                                                                         >= -MAGNITUDE_LIMIT)
        strongest = touch.max(axis=1, initial=0.0)
        touch_ok = (touch.min(axis=1, initial=0.0) >= 0) & (strongest > 0) & (strongest <= 1)
        if not (plausible & touch_ok).all():
            skipped += [SkippedRow(int(i), "a vector holds NaN, infinite or implausible values (context and delta "
                                   f"are angles in radians within ±{MAGNITUDE_LIMIT:g})") for i in ids[~plausible]]
            skipped += [SkippedRow(int(i), "touch: expected intensities in [0, 1], at least one above 0")
                        for i in ids[plausible & ~touch_ok]]
            keep = plausible & touch_ok
            touch, vectors, ids = touch[keep], vectors[keep], ids[keep]
        skipped.sort(key=lambda row: row.id)
        return ids, touch, vectors, skipped

    @staticmethod
    def _common_sizes(db: sqlite3.Connection, user_id: int, robot: str) -> tuple[int, int, int]:
        """The (n_sensors, n_context, n_joints) most of ``user``'s rows for ``robot`` have."""
        row = db.execute(
            "SELECT CASE WHEN length(touch) % 8 = 0 THEN length(touch) ELSE hex(substr(touch, 1, 3)) END, "
            "length(context), length(delta) FROM examples WHERE user_id = ? AND robot = ? "
            "AND typeof(touch) = 'blob' AND typeof(context) = 'blob' AND typeof(delta) = 'blob' "
            "GROUP BY 1, 2, 3 ORDER BY count(*) DESC LIMIT 1", (user_id, robot)).fetchone()
        if row is None:
            return 0, 0, 0
        touch, context, delta = row
        if isinstance(touch, int):
            n = touch // VECTOR_DTYPE.itemsize
        else:
            head = bytes.fromhex(touch)
            n = int.from_bytes(head[1:3], "little") if head[:1] == SPARSE_MARK and len(head) == 3 else 0
        return n, context // VECTOR_DTYPE.itemsize, delta // VECTOR_DTYPE.itemsize

    def delete_example(self, example_id: int) -> None:
        with self._sql("deleting an example") as db:
            db.execute("DELETE FROM examples WHERE id = ?", (example_id,))

    # -- export and import -------------------------------------------------------------------

    def import_user(self, path: str | Path, user: str | None = None) -> tuple[str, int]:
        """Add the examples of an exported file to ``user`` (default: the file's user, or the file
        name for CSV); returns (user, count).  Every bad file raises MeaningStoreError naming the
        file, the line or element, and what was expected.

        All or nothing, and safe on a worker thread while another teaches: the whole file is read
        and checked into a staging table first (each batch holds the lock only to insert it); the
        examples then go in by transactions of ``CHUNK_ROWS``, so a taught example waits at most one
        of them and is still committed as it is taught (one transaction of 100k rows would hold it,
        and with it the editor's thread, for seconds); when one fails, those added are removed."""
        path = Path(path)
        staging = f"temp.import_rows_{next(_imports)}"
        with self._sql("importing meanings") as db:
            db.execute(f"CREATE TABLE {staging} (robot TEXT, motion TEXT, keyframe_time_s REAL, touch BLOB, "
                       "context BLOB, delta BLOB, created REAL)")
        try:
            def add(batch: list[Example]) -> None:
                rows = [(e.robot, e.motion, e.keyframe_time_s, touch_blob(e.touch), vector_blob(e.context),
                         vector_blob(e.delta), e.created) for e in batch]  # encoded before the lock is taken
                with self._sql("importing meanings") as db:
                    db.executemany(f"INSERT INTO {staging} VALUES (?, ?, ?, ?, ?, ?, ?)", rows)

            file_user, robots, count = read_meanings(path, add)
            user = (user or file_user or path.stem).strip()
            if not user:
                raise MeaningStoreError(path, "user", "expected a user name")
            self._commit_staged(staging, user, robots, count)
            self._checkpoint()
        finally:
            with suppress(MeaningStoreError), self._sql("importing meanings") as db:
                db.execute(f"DROP TABLE IF EXISTS {staging}")
        return user, count

    def _commit_staged(self, staging: str, user: str, robots: dict[str, tuple[list[str], list[str]]],
                       count: int) -> None:
        """Move the ``count`` rows of ``staging`` (rowids 1 to count) into ``user``'s examples,
        ``CHUNK_ROWS`` per transaction; on a failure remove the ones added and raise."""
        added: list[tuple[int, int]] = []  # the id ranges committed
        try:
            for first in range(0, max(count, 1), CHUNK_ROWS):  # an empty file still makes the user
                with self._transaction("importing meanings") as db:
                    if not added:
                        db.execute("INSERT OR IGNORE INTO users(name, created) VALUES (?, ?)", (user, time.time()))
                        for name, (joints, sensors) in robots.items():
                            self.register_robot(name, joints, sensors)
                    top = db.execute("SELECT coalesce(max(id), 0) FROM examples").fetchone()[0]
                    user_id = self._user_id(user)
                    # the ids SQLite would give (each the largest plus one), given here: each row's crc covers its id
                    k = db.execute("INSERT INTO examples(id, user_id, robot, motion, keyframe_time_s, touch, context, "
                                   "delta, created, crc) SELECT ? + rowid - ?, ?, robot, motion, keyframe_time_s, "
                                   f"touch, context, delta, created, {CRC_FUNCTION}(? + rowid - ?, ?, "
                                   "CAST(robot AS BLOB), CAST(motion AS BLOB), keyframe_time_s, created, touch, "
                                   f"context, delta) FROM {staging} WHERE rowid > ? AND rowid <= ? ORDER BY rowid",
                                   (top, first, user_id, top, first, user_id, first, first + CHUNK_ROWS)).rowcount
                added.append((top + 1, top + k))  # the writer's lock is held: the ids follow the largest
        except (MeaningStoreError, sqlite3.IntegrityError) as exc:
            if not added:
                raise
            try:
                with self._transaction("removing a failed import") as db:
                    db.executemany("DELETE FROM examples WHERE id BETWEEN ? AND ?", added)
            except MeaningStoreError as undo:
                kept = sum(b - a + 1 for a, b in added)
                why = exc.expected if isinstance(exc, MeaningStoreError) else str(exc)
                raise self._error("importing meanings", f"{why}; {kept} of the {count} examples were "
                                                        f"added before and could not be removed ({undo.expected})"
                                  ) from None
            raise

    def export_user(self, user: str, path: str | Path) -> int:
        """Write ``user``'s examples to JSON (``.json``) or CSV (``.csv``); returns the count.  Read
        in chunks (``examples``), so it may run on a worker thread while another teaches."""
        examples = self.examples(user)
        robots = {e.robot: self.robot_names(e.robot) for e in examples}
        return write_meanings(path, user, examples, {name: names for name, names in robots.items() if names})


def _row_id_problem(db: sqlite3.Connection) -> str | None:
    """What is wrong when the id of users or of examples is no longer their row id, or None.  The
    schema is text in the file: a byte changed in ``id INTEGER PRIMARY KEY`` still parses and still
    checks, but every id then reads NULL, and every example has lost its user."""
    for table in ("users", "examples"):
        columns = list(db.execute(f"PRAGMA table_info({table})"))
        if not columns:
            continue  # not made yet: an empty file
        keys = [(row[1], str(row[2]).upper()) for row in columns if row[5]]
        if keys != [("id", "INTEGER")]:
            found = ", ".join(f"{name} {kind}" for name, kind in keys) or "none"
            return f"the schema of {table} is damaged: its key is {found}, expected id INTEGER PRIMARY KEY"
    return None


def _fill_touches(out: np.ndarray, blobs: list[bytes]) -> np.ndarray:
    """Write the touches ``blobs`` (each dense float64 of the right size, or sparse with the right
    sensor count: the loader's query has checked both) into the zeroed rows ``out``; returns the
    rows whose sparse sensor numbers do not rise or overflow (damaged)."""
    rows, n = out.shape
    lengths = np.fromiter(map(len, blobs), np.int64, rows)
    damaged = np.zeros(rows, bool)
    dense = lengths == n * VECTOR_DTYPE.itemsize
    if dense.any():
        out[dense] = np.frombuffer(b"".join([b for b, d in zip(blobs, dense, strict=True) if d]),
                                   VECTOR_DTYPE).reshape(-1, n)
    if dense.all():
        return damaged
    sparse = np.flatnonzero(~dense)
    pairs = np.frombuffer(b"".join([blobs[i][3:] for i in sparse]), SPARSE_PAIR)
    owner = np.repeat(sparse, (lengths[sparse] - 3) // SPARSE_PAIR.itemsize)
    sensor = pairs["sensor"].astype(np.int64)
    bad = sensor >= n
    bad[1:] |= (owner[1:] == owner[:-1]) & (sensor[1:] <= sensor[:-1])
    damaged[owner[bad]] = True
    ok = ~bad
    out[owner[ok], sensor[ok]] = pairs["value"][ok]
    return damaged


def _size_problem(vectors: tuple, sizes: tuple[int, int, int]) -> str:
    for name, blob, n in zip(("touch", "context", "delta"), vectors, sizes, strict=True):
        try:
            found = len(blob_vector(blob, name))
        except ValueError as exc:
            return str(exc)
        if found != n:
            return f"{name}: expected {n} values, found {found}"
    return "unreadable"

