"""Password and token hashing.

- Passwords: argon2id through ``argon2-cffi`` (its ``PasswordHasher`` defaults, RFC 9106's
  low-memory profile). Passwords are chosen by people and may be weak: a slow, salted,
  memory-hard hash makes guessing from a stolen database expensive.
- API tokens: ``tv_`` + 32 random bytes (``secrets.token_urlsafe(32)``, 256 bits), stored as
  their SHA-256 hex digest. A 256-bit random value cannot be guessed, so a slow hash would add
  no protection, only cost on every request; a plain digest also lets the token be looked up by
  an index on the hash (no per-row salt to try).
- A login's argon2 verification runs in a :class:`PasswordPool` (a few threads of its own), not
  on the threads every other route shares: a flood of logins waits for that pool and cannot
  starve the API. An unknown or token-only user is verified against :func:`dummy_hash`, so
  it costs the same as a wrong password (the answer time does not tell which names exist)."""

from __future__ import annotations

import asyncio
import hashlib
import secrets
import threading
from concurrent.futures import ThreadPoolExecutor

from argon2 import PasswordHasher
from argon2.exceptions import InvalidHashError, VerificationError

TOKEN_PREFIX = "tv_"
_HASHER = PasswordHasher()
POOL_THREAD_PREFIX = "trackvib-argon2"


def hash_password(password: str) -> str:
    return _HASHER.hash(password)


def verify_password(password_hash: str | None, password: str) -> bool:
    if not password_hash:
        return False
    try:
        return _HASHER.verify(password_hash, password)
    except (VerificationError, InvalidHashError):
        return False


_DUMMY: list[str] = []
_DUMMY_LOCK = threading.Lock()


def dummy_hash() -> str:
    """A hash of a random password nobody knows (made once per process, same parameters as
    real ones): what an unknown or token-only user's login is verified against."""
    with _DUMMY_LOCK:
        if not _DUMMY:
            _DUMMY.append(hash_password(new_password()))
        return _DUMMY[0]


def verify_login(password_hash: str | None, password: str) -> bool:
    """One argon2 verification whatever the user: ``password_hash`` None (no such user, or a
    token-only one) is verified against :func:`dummy_hash` and is always False."""
    ok = verify_password(password_hash or dummy_hash(), password)
    return ok and password_hash is not None


class PasswordPool:
    """A bounded thread pool for the logins' argon2 verifications (``threads`` at most at
    once; more logins wait in its queue, without holding any other thread). Its threads start
    with the first login after a start or a :meth:`shutdown`, so an app whose lifespan runs
    again (a test client entered twice) gets a working pool."""

    def __init__(self, threads: int) -> None:
        self.threads = threads
        self._executor: ThreadPoolExecutor | None = None
        self._lock = threading.Lock()

    def _pool(self) -> ThreadPoolExecutor:
        with self._lock:
            if self._executor is None:
                self._executor = ThreadPoolExecutor(
                    self.threads, thread_name_prefix=POOL_THREAD_PREFIX
                )
            return self._executor

    async def verify_login(self, password_hash: str | None, password: str) -> bool:
        """:func:`verify_login` on the pool, awaited without blocking the event loop."""
        future = self._pool().submit(verify_login, password_hash, password)
        return await asyncio.wrap_future(future)

    def shutdown(self) -> None:
        with self._lock:
            executor, self._executor = self._executor, None
        if executor is not None:
            executor.shutdown(wait=False, cancel_futures=True)


def new_token() -> str:
    return TOKEN_PREFIX + secrets.token_urlsafe(32)


def token_hash(token: str) -> str:
    return hashlib.sha256(token.encode("utf-8", "surrogatepass")).hexdigest()


def new_password() -> str:
    return secrets.token_urlsafe(18)
