"""`serve`, `worker`, `migrate`, `users` and `token` sub-commands. The main CLI calls
``add_service_commands(subparsers)``; each sub-command sets ``func`` (called with the parsed
args, returns an exit code)."""

from __future__ import annotations

import argparse
import ipaddress
import os
import sys
from pathlib import Path

INITIAL_PASSWORD_FILE = "initial-admin-password"
EXIT_REFUSED = 2


def _settings(args: argparse.Namespace):
    from trackvib.service.core.settings import Settings

    overrides = {
        k: v
        for k, v in {
            "host": getattr(args, "host", None),
            "port": getattr(args, "port", None),
            "workers": getattr(args, "workers", None),
            "database_url": getattr(args, "database_url", None),
        }.items()
        if v is not None
    }
    from pydantic import ValidationError

    try:
        return Settings(**overrides)
    except ValidationError as err:  # a clear start-up error, not a traceback
        lines = [
            f"  TRACKVIB_{'_'.join(str(p) for p in e['loc']).upper()}: {e['msg']}"
            for e in err.errors()
        ]
        raise SystemExit("invalid settings:\n" + "\n".join(lines)) from None


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def data_dir(database_url: str) -> Path:
    """The folder of the SQLite file (``./data`` for other databases)."""
    from sqlalchemy.engine import make_url

    u = make_url(database_url)
    if u.get_backend_name() == "sqlite" and u.database and u.database != ":memory:":
        return Path(u.database).expanduser().resolve().parent
    return Path("data").resolve()


def _session_factory(settings):
    """A session factory on the settings' database, migrated first when auto_migrate is on."""
    from trackvib.service.core.db import make_engine, make_sessionmaker

    if settings.auto_migrate:
        from trackvib.service.core.migrate import upgrade

        upgrade(settings.database_url)
    engine = make_engine(settings.database_url)
    return engine, make_sessionmaker(engine)


def initial_password_path(database_url: str) -> Path:
    """Where the first start writes the initial admin password: named after the database
    (``<database file>.initial-admin-password`` beside a SQLite file, like its ``.lock``;
    ``./data/<database name>.initial-admin-password`` for another database), so two databases
    in one folder keep their own."""
    from sqlalchemy.engine import make_url

    u = make_url(database_url)
    name = Path(u.database).name if u.database else u.get_backend_name()
    return data_dir(database_url) / f"{name}.{INITIAL_PASSWORD_FILE}"


def first_start(settings) -> None:
    """With no user in the database: create ``admin`` with a random password, print it once
    and write it to :func:`initial_password_path` (mode 600; an existing file is never
    overwritten: the password is then only printed)."""
    from trackvib.service.auth.store import FIRST_ADMIN, ensure_first_admin
    from trackvib.service.core.db import session_scope

    engine, factory = _session_factory(settings)
    try:
        with session_scope(factory) as s:
            password = ensure_first_admin(s)
    finally:
        engine.dispose()
    if password is None:
        return
    path = initial_password_path(settings.database_url)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        where = f"NOT written: {path} exists and was not overwritten"
    else:
        with os.fdopen(fd, "w") as f:
            f.write(password + "\n")
        os.chmod(path, 0o600)  # whatever the umask
        where = f"also written to {path}, mode 600"
    host = settings.host if ":" not in settings.host else f"[{settings.host}]"
    print(
        "\n".join(
            [
                "=" * 72,
                f"First start: created user {FIRST_ADMIN!r} (role admin) with the password",
                f"    {password}",
                f"({where}; shown only this once).",
                f"Log in at http://{host}:{settings.port}/ with user {FIRST_ADMIN!r}, or get an "
                "API token for curl:",
                f"    trackvib token create --user {FIRST_ADMIN} --role admin --name curl",
                "=" * 72,
            ]
        ),
        flush=True,
    )


def cmd_serve(args: argparse.Namespace) -> int:
    import sys

    import uvicorn

    from trackvib.service.core.db import InstanceLockedError, lock_database, unwritable_reason
    from trackvib.service.main import AUTH_OFF_WARNING, create_app

    settings = _settings(args)
    if not settings.auth and not is_loopback(settings.host):
        print(
            f"refusing to serve on {settings.host}: TRACKVIB_AUTH=off is allowed only on a "
            "loopback address (127.0.0.1, ::1, localhost). Turn auth on or bind to loopback.",
            file=sys.stderr,
        )
        return EXIT_REFUSED
    reason = unwritable_reason(settings.database_url)
    try:  # one instance per database file, held until this process exits
        lock = None if reason else lock_database(settings.database_url, settings.queue)
    except InstanceLockedError as err:
        print(f"trackvib serve: {err}", file=sys.stderr)
        return 1
    except OSError as err:
        reason = f"cannot open the database: {err}"
    if reason:
        print(
            f"trackvib serve: {reason}. The database file and its directory must be writable "
            "(SQLite writes its -wal and -shm files beside it): make them writable (e.g. mount "
            "the volume read-write) or set TRACKVIB_DATABASE_URL to a writable place",
            file=sys.stderr,
        )
        return EXIT_REFUSED
    args._instance_lock = lock  # keep the lock file open
    if not settings.auth:
        print(f"WARNING: {AUTH_OFF_WARNING}", file=sys.stderr, flush=True)
    else:
        first_start(settings)
    app = create_app(settings)
    uvicorn.run(
        app,
        host=settings.host,
        port=settings.port,
        log_level=settings.log_level,
        timeout_keep_alive=settings.keep_alive_s,
    )
    return 0


def cmd_worker(args: argparse.Namespace) -> int:
    """A Celery worker (TRACKVIB_QUEUE=celery) on the service settings: ``--concurrency``
    pool processes (default TRACKVIB_WORKER_CONCURRENCY), one job each at a time."""
    from trackvib.service.core.queue.celery_app import pin_blas_threads

    pin_blas_threads()  # before anything imports numpy
    settings = _settings(args)
    if settings.queue != "celery":
        print(
            "trackvib worker: TRACKVIB_QUEUE is not 'celery' (the embedded queue runs its "
            "workers inside `trackvib serve`); set TRACKVIB_QUEUE=celery and TRACKVIB_BROKER_URL",
            file=sys.stderr,
        )
        return EXIT_REFUSED
    from trackvib.service.core.queue.celery_app import QUEUE_NAME, make_app

    concurrency = args.concurrency or settings.worker_concurrency
    app = make_app(settings)
    app.worker_main(
        [
            "worker",
            f"--concurrency={concurrency}",
            "--pool=prefork",
            f"--queues={QUEUE_NAME}",
            f"--loglevel={settings.log_level.upper()}",
            f"--hostname=trackvib-{os.getpid()}@%h",
            "--without-gossip",
            "--without-mingle",
        ]
    )
    return 0


def cmd_migrate(args: argparse.Namespace) -> int:
    from trackvib.service.core.db import make_engine, make_sessionmaker, session_scope
    from trackvib.service.core.migrate import downgrade, upgrade

    settings = _settings(args)
    if args.downgrade is not None:
        downgrade(settings.database_url, args.downgrade)
        print(f"downgraded {settings.database_url} to {args.downgrade}")
        return 0
    upgrade(settings.database_url, args.revision)
    if args.revision == "head":
        from trackvib.service.limits.defaults import (
            ensure_default_limit_set,
            ensure_shipped_limit_sets,
        )

        engine = make_engine(settings.database_url)
        with session_scope(make_sessionmaker(engine)) as s:
            ensure_default_limit_set(s, settings.default_limit_set)
            ensure_shipped_limit_sets(s)
        engine.dispose()
    print(f"database {settings.database_url} at revision {args.revision}")
    return 0


def cmd_backup(args: argparse.Namespace) -> int:
    import sys
    from pathlib import Path

    from trackvib.service.core.db import backup_database

    settings = _settings(args)
    try:
        size = backup_database(settings.database_url, Path(args.path))
    except (OSError, ValueError) as err:
        print(f"trackvib backup: {err}", file=sys.stderr)
        return 1
    print(f"backed up {settings.database_url} to {args.path} ({size} bytes)")
    return 0


def _password_from_stdin() -> str:
    line = sys.stdin.readline().rstrip("\r\n")
    if len(line) < 8:
        raise SystemExit("a password has at least 8 characters")
    return line


def cmd_users(args: argparse.Namespace) -> int:
    from trackvib.service.auth import store
    from trackvib.service.core.db import session_scope

    settings = _settings(args)
    engine, factory = _session_factory(settings)
    try:
        with session_scope(factory) as s:
            if args.users_command == "add":
                password = _password_from_stdin() if args.password_stdin else None
                store.create_user(s, args.user, args.role, password, by="cli")
                how = "can log in" if password else "token only: no password"
                print(f"added user {args.user} ({args.role}, {how})")
            elif args.users_command == "disable":
                store.disable_user(s, args.user, by="cli")
                print(f"disabled user {args.user}: their tokens no longer work")
            else:
                rows, _ = store.list_users(s, limit=10_000)
                print(f"{'id':>4}  {'name':<24} {'role':<9} {'state':<9} created")
                for r in rows:
                    state = "disabled" if r.disabled else "active"
                    print(
                        f"{r.id:>4}  {r.name:<24} {r.role:<9} {state:<9} "
                        f"{r.created_at:%Y-%m-%d %H:%M}"
                    )
    except store.AuthError as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    finally:
        engine.dispose()
    return 0


def cmd_token(args: argparse.Namespace) -> int:
    from trackvib.service.auth import store
    from trackvib.service.core.db import session_scope

    settings = _settings(args)
    engine, factory = _session_factory(settings)
    try:
        with session_scope(factory) as s:
            if args.token_command == "revoke":
                row = store.revoke_token(s, args.id, by="cli")
                print(f"revoked token {row.id} ({row.name!r} of {row.user.name})")
                return 0
            user = store.get_user(s, args.user)
            if user is None:
                user = store.create_user(s, args.user, args.role, by="cli")
                print(f"added user {args.user} ({args.role}, token only)")
            row, secret = store.create_token(s, user, args.role, args.name, by="cli")
            print(
                f"token {row.id} {row.name!r} for {user.name} ({row.role}); "
                "shown only once, stored hashed:"
            )
            token_line = secret
        print(token_line, flush=True)  # the last line of stdout, after the commit
    except store.AuthError as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    finally:
        engine.dispose()
    return 0


def add_service_commands(subparsers) -> None:
    """The service's subcommands: serve, worker, migrate, backup, users and token."""
    _add_serve(subparsers)
    _add_worker(subparsers)
    _add_migrate(subparsers)
    _add_backup(subparsers)
    _add_users(subparsers)
    _add_token(subparsers)


def _add_serve(subparsers) -> None:
    """`serve`: the API with its embedded worker pool."""
    serve = subparsers.add_parser(
        "serve",
        help="run the REST API with its embedded worker pool",
        description="Serve the API (and the dashboard in frontend/) with N worker processes. "
        "Defaults come from TRACKVIB_* environment variables.",
    )
    serve.add_argument("--host", help="bind address (TRACKVIB_HOST, default 127.0.0.1)")
    serve.add_argument("--port", type=int, help="port (TRACKVIB_PORT, default 8000)")
    serve.add_argument("--workers", type=int, help="worker processes (TRACKVIB_WORKERS, default 2)")
    serve.add_argument("--database-url", help="SQLAlchemy URL (TRACKVIB_DATABASE_URL)")
    serve.set_defaults(func=cmd_serve)


def _add_worker(subparsers) -> None:
    """`worker`: a Celery worker for TRACKVIB_QUEUE=celery."""
    worker = subparsers.add_parser(
        "worker",
        help="run a Celery worker for TRACKVIB_QUEUE=celery (jobs from TRACKVIB_BROKER_URL)",
        description="Start a Celery worker on the service settings (TRACKVIB_DATABASE_URL, "
        "TRACKVIB_BROKER_URL, limits): it runs the jobs that `trackvib serve` queues. Run as "
        "many as there are cores to use, on any machine that reaches the broker and the "
        "database (docs/deploy.md).",
    )
    worker.add_argument(
        "--concurrency",
        type=int,
        help="pool processes, one job each (TRACKVIB_WORKER_CONCURRENCY, default 1)",
    )
    worker.add_argument("--database-url", help="SQLAlchemy URL (TRACKVIB_DATABASE_URL)")
    worker.set_defaults(func=cmd_worker)


def _add_migrate(subparsers) -> None:
    """`migrate`: upgrade (or downgrade) the database schema."""
    migrate = subparsers.add_parser(
        "migrate",
        help="upgrade the database schema (alembic upgrade head)",
        description="Apply the Alembic migrations in migrations/ and install the default "
        "limit set.",
    )
    migrate.add_argument("--database-url", help="SQLAlchemy URL (TRACKVIB_DATABASE_URL)")
    migrate.add_argument("--revision", default="head", help="target revision (default head)")
    migrate.add_argument("--downgrade", metavar="REV", help="downgrade to REV instead (e.g. base)")
    migrate.set_defaults(func=cmd_migrate)


def _add_backup(subparsers) -> None:
    """`backup`: a consistent copy of the SQLite database."""
    backup = subparsers.add_parser(
        "backup",
        help="copy the SQLite database consistently (online backup API), also while serving",
        description="Write a consistent copy of the SQLite database to PATH with SQLite's online "
        "backup API; safe while `serve` runs. Restore: stop the service, copy the file back to "
        "the database path (removing any -wal / -shm files next to it), start it again.",
    )
    backup.add_argument("path", help="new file to write (must not exist)")
    backup.add_argument("--database-url", help="SQLAlchemy URL (TRACKVIB_DATABASE_URL)")
    backup.set_defaults(func=cmd_backup)


def _add_users(subparsers) -> None:
    """`users add|list|disable`."""
    from trackvib.service.auth.roles import ROLES  # a constant module: no heavy imports

    users = subparsers.add_parser(
        "users", help="add, list or disable users", description="Users of the service and API."
    )
    users_sub = users.add_subparsers(dest="users_command", required=True)
    add = users_sub.add_parser("add", help="add a user")
    add.add_argument("--user", required=True, help="user name")
    add.add_argument("--role", required=True, choices=ROLES)
    add.add_argument(
        "--password-stdin",
        action="store_true",
        help="read the password from the first line of standard input (else: token only)",
    )
    users_sub.add_parser("list", help="list users")
    disable = users_sub.add_parser("disable", help="disable a user (their tokens stop working)")
    disable.add_argument("--user", required=True)
    for p in users_sub.choices.values():
        p.add_argument("--database-url", help="SQLAlchemy URL (TRACKVIB_DATABASE_URL)")
    users.set_defaults(func=cmd_users)


def _add_token(subparsers) -> None:
    """`token create|revoke`."""
    from trackvib.service.auth.roles import ROLES  # a constant module: no heavy imports

    token = subparsers.add_parser(
        "token",
        help="create or revoke API tokens",
        description="API tokens for `Authorization: Bearer TOKEN`.",
    )
    token_sub = token.add_subparsers(dest="token_command", required=True)
    create = token_sub.add_parser(
        "create",
        help="create a token (and the user, if missing); the token is the last line of output",
    )
    create.add_argument("--user", required=True, help="user name (created if missing)")
    create.add_argument("--role", required=True, choices=ROLES, help="at most the user's role")
    create.add_argument("--name", default="api", help="what the token is for (default api)")
    revoke = token_sub.add_parser("revoke", help="revoke a token by id")
    revoke.add_argument("--id", type=int, required=True, help="token id")
    for p in (create, revoke):
        p.add_argument("--database-url", help="SQLAlchemy URL (TRACKVIB_DATABASE_URL)")
    token.set_defaults(func=cmd_token)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m trackvib.service")
    sub = parser.add_subparsers(dest="command", required=True)
    add_service_commands(sub)
    args = parser.parse_args(argv)
    return int(args.func(args) or 0)
