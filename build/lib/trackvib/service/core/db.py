"""Database engine and sessions. SQLite runs in WAL mode with foreign keys on.

Every SQLite engine carries a :class:`StorageGuard` (``engine.storage_guard``): each statement
first checks that the database path is still the file the engine opened (same device and
inode: a deleted or replaced file is not silently written to), and each write that the file
is writable and its file system has room. A failed check raises
:class:`StorageUnavailableError`, which the API answers with 503 ``storage_unavailable``."""

from __future__ import annotations

import errno
import fcntl
import os
import sqlite3
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path

from sqlalchemy import Engine, create_engine, event, exc
from sqlalchemy.engine import make_url
from sqlalchemy.orm import Session, sessionmaker

WRITE_VERBS = ("INSERT", "UPDATE", "DELETE", "REPLACE", "CREATE", "DROP", "ALTER")


class StorageUnavailableError(Exception):
    """The database cannot be used: gone, replaced, read-only or its disk is full."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


# SQLAlchemy errors that are the program's fault, not the storage's
_NOT_STORAGE = (exc.IntegrityError, exc.ProgrammingError, exc.DataError, exc.NotSupportedError)


def is_storage_error(err: BaseException) -> bool:
    """True for a failure of the database storage (read-only, disk full, file gone, I/O error,
    locked), as opposed to a bug or a constraint violation."""
    if isinstance(err, StorageUnavailableError | sqlite3.OperationalError | OSError):
        return True
    if isinstance(err, exc.DBAPIError) and isinstance(err.orig, StorageUnavailableError):
        return True
    return isinstance(err, exc.DatabaseError) and not isinstance(err, _NOT_STORAGE)


def storage_reason(err: BaseException) -> str:
    """A one-line reason for a storage error."""
    if isinstance(err, StorageUnavailableError):
        return err.reason
    orig = getattr(err, "orig", None)
    if isinstance(orig, StorageUnavailableError):
        return orig.reason
    return str(orig if orig is not None else err).splitlines()[0][:300]


def sqlite_path(url: str) -> Path | None:
    """The file of a SQLite URL (None for another database or :memory:)."""
    u = make_url(url)
    if u.get_backend_name() == "sqlite" and u.database and u.database != ":memory:":
        return Path(u.database).expanduser().absolute()
    return None


class StorageGuard:
    """Checks that a SQLite file is still the one first opened, writable, with free space."""

    def __init__(self, path: Path, min_free_mb: float = 0.0, identity=None) -> None:
        self.path = path
        self.min_free_mb = min_free_mb
        self.identity: tuple[int, int] | None = identity  # (st_dev, st_ino) once opened

    def remember(self) -> None:
        """Record the identity of the file now at the path (after the first connect)."""
        if self.identity is None:
            st = os.stat(self.path)
            self.identity = (st.st_dev, st.st_ino)

    def writable(self) -> bool:
        return os.access(self.path, os.W_OK) and os.access(self.path.parent, os.W_OK)

    def problem(self, write: bool = True) -> str | None:
        """Why the database cannot be used (written, if ``write``) now, or None."""
        if self.identity is None:
            return None
        try:
            st = os.stat(self.path)
        except FileNotFoundError:
            return f"database file {self.path} was deleted while the service was running"
        except OSError as err:
            return f"database file {self.path} cannot be read: {err.strerror}"
        if (st.st_dev, st.st_ino) != self.identity:
            return f"database file {self.path} was replaced while the service was running"
        if not write:
            return None
        if not self.writable():
            return f"database file {self.path} (or its directory) is read-only"
        vfs = os.statvfs(self.path.parent)
        free_mb = vfs.f_bavail * vfs.f_frsize / 1e6
        if free_mb < self.min_free_mb:
            return (
                f"disk full: {free_mb:.1f} MB free for {self.path.parent}, below "
                f"{self.min_free_mb:g} MB (TRACKVIB_MIN_FREE_DISK_MB)"
            )
        return None

    def check(self, write: bool = True) -> None:
        reason = self.problem(write)
        if reason is not None:
            raise StorageUnavailableError(reason)


def ensure_sqlite_dir(url: str) -> None:
    """Create the directory of a SQLite database file if it does not exist."""
    u = make_url(url)
    if u.get_backend_name() == "sqlite" and u.database and u.database != ":memory:":
        Path(u.database).expanduser().parent.mkdir(parents=True, exist_ok=True)


def _sqlite_pragmas(dbapi_connection, _record) -> None:
    cur = dbapi_connection.cursor()
    cur.execute("PRAGMA journal_mode=WAL")
    cur.execute("PRAGMA foreign_keys=ON")
    cur.execute("PRAGMA busy_timeout=30000")
    cur.execute("PRAGMA synchronous=NORMAL")
    cur.close()


def make_engine(url: str, min_free_mb: float = 0.0, identity=None) -> Engine:
    """An engine; for a SQLite file with a :class:`StorageGuard` as ``engine.storage_guard``
    (``identity``: the (st_dev, st_ino) the file must have, e.g. the API's, for a worker)."""
    ensure_sqlite_dir(url)
    kwargs: dict = {"future": True}
    if make_url(url).get_backend_name() == "sqlite":
        kwargs["connect_args"] = {"timeout": 30, "check_same_thread": False}
    else:  # a server database: drop connections it closed (restart, failover) before use
        kwargs["pool_pre_ping"] = True
        if make_url(url).get_backend_name() == "postgresql":  # timestamps read back as UTC
            kwargs["connect_args"] = {"options": "-c timezone=UTC"}
    engine = create_engine(url, **kwargs)
    engine.storage_guard = None
    path = sqlite_path(url)
    if engine.dialect.name == "sqlite":
        event.listen(engine, "connect", _sqlite_pragmas)
    if path is not None:
        guard = StorageGuard(path, min_free_mb, tuple(identity) if identity else None)
        engine.storage_guard = guard

        @event.listens_for(engine, "do_connect")
        def _before_connect(*_args):  # never create a new file where the old one was
            guard.check(write=False)

        @event.listens_for(engine, "connect")
        def _opened(_dbapi_conn, record):
            guard.remember()
            # SQLite falls back to a read-only handle on a read-only file, for good: such a
            # connection is replaced once the file is writable again (see _checkout)
            record.info["read_only"] = not guard.writable()

        @event.listens_for(engine, "checkout")
        def _checkout(_dbapi_conn, record, _proxy):
            if record.info.get("read_only") and guard.writable():
                raise exc.DisconnectionError("database writable again: reconnect")

        @event.listens_for(engine, "handle_error")
        def _stale(ctx):  # a write refused by a read-only handle: drop the pooled handles
            orig = ctx.original_exception
            if isinstance(orig, sqlite3.OperationalError) and "readonly" in str(orig):
                ctx.is_disconnect = True

        @event.listens_for(engine, "before_cursor_execute")
        def _before(_conn, _cursor, statement, *_args):
            guard.check(write=statement.lstrip()[:7].upper().startswith(WRITE_VERBS))

    return engine


def make_sessionmaker(engine: Engine) -> sessionmaker[Session]:
    return sessionmaker(bind=engine, expire_on_commit=False, autoflush=False)


@contextmanager
def session_scope(factory: sessionmaker[Session]) -> Iterator[Session]:
    """One transaction: commit on success, roll back on any error."""
    session = factory()
    try:
        yield session
        session.commit()
    except BaseException:
        session.rollback()
        raise
    finally:
        session.close()


# ---- one instance per database file -------------------------------------------------------


class InstanceLockedError(Exception):
    """Another process holds the database's lock file."""


def unwritable_reason(url: str) -> str | None:
    """Why the SQLite database of ``url`` cannot be written (its directory, where SQLite also
    writes the -wal / -shm files, or the file itself), as one line naming the path; None when
    it can (or for another database). Tries a real write: a read-only mount refuses even root."""
    path = sqlite_path(url)
    if path is None:
        return None
    real = Path(os.path.realpath(path))
    try:
        real.parent.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=real.parent, prefix=".trackvib-write-probe-")
        os.close(fd)
        os.unlink(probe)
        if real.exists() and not os.access(real, os.W_OK):
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(real))
    except OSError as err:
        where = err.filename if isinstance(err.filename, str) else str(real.parent)
        if err.errno in (errno.EROFS, errno.EACCES, errno.EPERM) and where.startswith(
            str(real.parent) + os.sep + ".trackvib-write-probe-"
        ):
            where = str(real.parent)  # the probe's name says nothing to the reader
        return f"cannot write {where}: {(err.strerror or str(err)).lower()}"
    return None


# the key of the one-`serve` advisory lock on PostgreSQL: any fixed number (assumed), here the
# bytes of "trkv"; advisory locks are per database, so other databases on the server are free
PG_INSTANCE_LOCK_KEY = 0x74726B76


class PostgresInstanceLock:
    """A session-level ``pg_try_advisory_lock`` held on its own connection (autocommit, so it
    is never idle in a transaction) until ``release`` or the process exits."""

    def __init__(self, url: str) -> None:
        from sqlalchemy import text
        from sqlalchemy.pool import NullPool

        self.engine = create_engine(
            url,
            poolclass=NullPool,
            connect_args={"application_name": f"trackvib serve pid {os.getpid()}"},
        )
        self.conn = self.engine.connect().execution_options(isolation_level="AUTOCOMMIT")
        key = {"k": PG_INSTANCE_LOCK_KEY}
        if not self.conn.execute(text("SELECT pg_try_advisory_lock(:k)"), key).scalar():
            holder = self.conn.execute(
                text(
                    "SELECT a.application_name, host(a.client_addr) FROM pg_locks l "
                    "JOIN pg_stat_activity a ON a.pid = l.pid WHERE l.locktype = 'advisory' "
                    "AND l.granted AND l.database = (SELECT oid FROM pg_database WHERE "
                    "datname = current_database()) AND l.classid = 0 AND l.objid = :k"
                ),
                key,
            ).first()
            self.release()
            who = ""
            if holder is not None:
                who = f" ({holder[0] or 'unnamed'}{f' at {holder[1]}' if holder[1] else ''})"
            raise InstanceLockedError(
                f"another trackvib instance{who} is already serving the PostgreSQL database "
                f"{make_url(url).render_as_string()} with the embedded queue (advisory lock "
                f"{PG_INSTANCE_LOCK_KEY}); stop it first, or use TRACKVIB_QUEUE=celery to run "
                "several API servers on one database"
            )

    def release(self) -> None:
        self.conn.close()  # the session ends: PostgreSQL drops its advisory locks
        self.engine.dispose()


def lock_database(url: str, queue: str = "embedded"):
    """One ``serve`` per database. PostgreSQL: with the embedded queue (each `serve` runs its
    own worker pool, so two would run twice TRACKVIB_WORKERS) an advisory lock in the database
    itself (a :class:`PostgresInstanceLock`); with ``queue="celery"`` None, as several API
    servers on one database are sound (they run no job; the workers claim under row locks).
    SQLite: see below.

    SQLite: take an exclusive ``fcntl.flock`` on the SQLite database file itself (opened through its
    resolved path, so the lock belongs to the file's device and inode: a symlink or a hard link
    to it reaches the same lock) for this process's lifetime, and write our pid in
    ``<resolved database file>.lock`` for people. Returns the open file (keep it open: closing
    any descriptor of the database in this process would also drop SQLite's own POSIX locks),
    or None for a database that is not a SQLite file. A missing file is created empty (an empty
    SQLite database). Raises InstanceLockedError naming the holder. (flock and SQLite's fcntl
    byte-range locks are independent on Linux's local file systems.)"""
    path = sqlite_path(url)
    if path is None:
        if make_url(url).get_backend_name() == "postgresql" and queue == "embedded":
            return PostgresInstanceLock(url)
        return None
    real = Path(os.path.realpath(path))
    real.parent.mkdir(parents=True, exist_ok=True)
    f = os.fdopen(os.open(real, os.O_RDONLY | os.O_CREAT, 0o644), "rb")
    try:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = _lock_holder(os.fstat(f.fileno()), _pid_file(real))
        f.close()
        who = f" (pid {holder})" if holder else ""
        same = f" = {real}" if real != path else ""
        raise InstanceLockedError(
            f"another trackvib instance{who} is already serving {path}{same} (device "
            f"{os.stat(real).st_dev}, inode {os.stat(real).st_ino}); stop it first, or give "
            "this one another TRACKVIB_DATABASE_URL"
        ) from None
    with suppress(OSError):  # the pid note is for people; the flock is the lock
        _pid_file(real).write_text(f"{os.getpid()}\n")
    return f


def _pid_file(real: Path) -> Path:
    return real.with_name(real.name + ".lock")


def _lock_holder(st: os.stat_result, pid_file: Path) -> int | None:
    """The pid holding a flock on the file ``st`` (from /proc/locks, which names the file by
    device and inode), else the pid written in ``pid_file``, else None."""
    key = f"{os.major(st.st_dev):02x}:{os.minor(st.st_dev):02x}:{st.st_ino}"
    with suppress(OSError):
        for line in Path("/proc/locks").read_text().splitlines():
            fields = line.split()
            if len(fields) > 5 and fields[1:2] + fields[5:6] == ["FLOCK", key]:
                return int(fields[4]) if fields[4].isdigit() else None
    with suppress(OSError, ValueError):
        return int(pid_file.read_text().strip())
    return None


def backup_database(url: str, target: Path) -> int:
    """Copy the SQLite database of ``url`` to ``target`` with SQLite's online backup API (a
    consistent snapshot, safe while the service runs). Returns the copied size in bytes."""
    path = sqlite_path(url)
    if path is None:
        raise ValueError(
            f"backup needs a SQLite database file, not {make_url(url).render_as_string()}: "
            "back a PostgreSQL database up with pg_dump (docs/deploy.md)"
        )
    if not path.is_file():
        raise FileNotFoundError(f"no database at {path}")
    target = Path(target)
    if target.exists():
        raise FileExistsError(f"{target} exists: choose a new file name")
    target.parent.mkdir(parents=True, exist_ok=True)
    src = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=30)
    try:
        dst = sqlite3.connect(target)
        try:
            src.backup(dst)
            dst.execute("PRAGMA journal_mode=DELETE")  # one self-contained file
        finally:
            dst.close()
    finally:
        src.close()
    return target.stat().st_size
