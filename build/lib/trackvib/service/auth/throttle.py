"""Login throttling: failed logins counted per user name and per client address, with an
exponential back-off lockout (429 + Retry-After).

The state is in the memory of the API process (one per database: the instance lock of
service/core/db.py), not in the database: it costs no write per failed login (also none while the
storage is down), and a restart forgets it (an attacker gains at most one more set of
``max_failures`` guesses per restart). Unknown names are counted like real ones, so a lockout
tells nothing about which names exist.

Rules, for each key (a user name, an address) with its own limit ``max_failures``:

- after ``max_failures`` failures in a row, the key is locked for ``lockout_s``; each further
  failure (one attempt is let through when a lockout ends) doubles it, up to ``lockout_max_s``;
- while locked every login of the key is refused without checking the password, the right
  one too; so is a login while another of the key's is in flight and it could be the one
  that reaches the limit (parallel guesses cannot overshoot it);
- a user's failures are forgotten at a successful login, and any key's after
  ``memory_s`` without a failure. An address's failures are not reset by a success (else one
  known account would let an address guess others' passwords without end)."""

from __future__ import annotations

import math
import threading
import time
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass

MAX_KEYS = 100_000  # keys kept at most (assumed): the oldest ones are dropped beyond it
BUSY_RETRY_S = 1.0  # Retry-After of a login refused because another of its key is in flight


@dataclass
class _Key:
    failures: int = 0
    locked_until: float = 0.0
    last_failure: float = 0.0
    in_flight: int = 0


@dataclass(frozen=True)
class Lockout:
    """A lockout that starts now: ``kind`` "user" or "address", for ``seconds``."""

    kind: str
    key: str
    failures: int
    seconds: float


@dataclass(frozen=True)
class Limit:
    kind: str
    max_failures: int


class LoginThrottle:
    """The throttle of one API process (thread-safe). ``clock``: monotonic seconds, injectable
    (tests move it by hand)."""

    def __init__(
        self,
        max_failures_per_user: int,
        max_failures_per_address: int,
        lockout_s: float,
        lockout_max_s: float,
        memory_s: float,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.limits = (
            Limit("user", max_failures_per_user),
            Limit("address", max_failures_per_address),
        )
        self.lockout_s = lockout_s
        self.lockout_max_s = lockout_max_s
        self.memory_s = memory_s
        self.clock = clock
        self._keys: OrderedDict[tuple[str, str], _Key] = OrderedDict()
        self._lock = threading.Lock()

    @classmethod
    def from_settings(cls, settings) -> LoginThrottle:
        return cls(
            settings.login_max_failures,
            settings.login_max_failures_per_address,
            settings.login_lockout_s,
            settings.login_lockout_max_s,
            settings.login_failure_memory_s,
        )

    def _get(self, kind: str, key: str, now: float) -> _Key:
        k = self._keys.get((kind, key))
        if k is None:
            k = self._keys[(kind, key)] = _Key()
            while len(self._keys) > MAX_KEYS:
                self._keys.popitem(last=False)
        else:
            self._keys.move_to_end((kind, key))
        idle = k.in_flight == 0 and now >= k.locked_until
        if idle and k.failures and now - k.last_failure >= self.memory_s:
            k.failures = 0
        return k

    def _wait(self, k: _Key, limit: Limit, now: float) -> float:
        if now < k.locked_until:
            return k.locked_until - now
        if k.in_flight and k.failures + k.in_flight >= limit.max_failures:
            return BUSY_RETRY_S
        return 0.0

    def begin(self, user: str, address: str) -> float:
        """Seconds to wait before this login may be tried (0: go on; the login is then in
        flight until :meth:`end`)."""
        now = self.clock()
        with self._lock:
            keys = [
                (self._get(lim.kind, name, now), lim) for lim, name in self._pairs(user, address)
            ]
            wait = max(self._wait(k, lim, now) for k, lim in keys)
            if wait <= 0:
                for k, _ in keys:
                    k.in_flight += 1
            return wait

    def end(self, user: str, address: str, ok: bool) -> list[Lockout]:
        """The login begun with :meth:`begin` is over (``ok``: right password); returns the
        lockouts it starts."""
        now = self.clock()
        lockouts: list[Lockout] = []
        with self._lock:
            for lim, name in self._pairs(user, address):
                k = self._get(lim.kind, name, now)
                k.in_flight = max(0, k.in_flight - 1)
                if ok:
                    if lim.kind == "user":
                        k.failures = 0
                    continue
                k.failures += 1
                k.last_failure = now
                beyond = k.failures - lim.max_failures
                if beyond >= 0:
                    seconds = min(self.lockout_max_s, self.lockout_s * 2.0**beyond)
                    k.locked_until = now + seconds
                    lockouts.append(Lockout(lim.kind, name, k.failures, seconds))
        return lockouts

    def cancel(self, user: str, address: str) -> None:
        """The login begun with :meth:`begin` ended without an answer on the password (e.g.
        the storage failed): nothing is counted."""
        now = self.clock()
        with self._lock:
            for lim, name in self._pairs(user, address):
                k = self._get(lim.kind, name, now)
                k.in_flight = max(0, k.in_flight - 1)

    def _pairs(self, user: str, address: str) -> list[tuple[Limit, str]]:
        return list(zip(self.limits, (user, address), strict=True))


def retry_after_header(seconds: float) -> str:
    """Whole seconds, at least 1 (RFC 9110 §10.2.3: delay-seconds is an integer)."""
    return str(max(1, math.ceil(seconds - 1e-9)))
