"""Fault benchmarks of the service, one function per scenario, each on its own real `trackvib
serve` (workers 0, a temporary SQLite file) and under a minute.

- :func:`login_flood_scenario` (issue 19 item 3): GET /jobs median latency before and during a
  flood of wrong-password logins from 16 threads. The throttle's limits are raised out of
  reach by default, so the run measures the worst case (a flood from many addresses) that
  only the bounded argon2 pool (TRACKVIB_LOGIN_HASH_THREADS) protects against;
  ``--throttled`` keeps the default limits (the flood then gets 429 after 20 failures).

Run: ``.venv/bin/python bench/fault_bench.py [--only login_flood] [--seconds 8]``.
"""

from __future__ import annotations

import argparse
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path

import httpx

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from auth_helpers import bearer, make_token  # noqa: E402
from infra import free_port  # noqa: E402

FLOOD_THREADS = 16


class Server:
    """`trackvib serve` on a temporary SQLite file, with an admin token (context manager)."""

    def __init__(self, directory: Path, **env: str) -> None:
        self.db = directory / "bench.db"
        self.env = env
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}/api/v1"

    def __enter__(self) -> Server:
        database_url = f"sqlite:///{self.db}"
        self.token = make_token(database_url, "admin", "admin", "bench")
        env = {
            **os.environ,
            "PYTHONPATH": os.pathsep.join(
                [str(ROOT / "backend"), os.environ.get("PYTHONPATH", "")]
            ),
            "TRACKVIB_DATABASE_URL": database_url,
            "TRACKVIB_WORKERS": "0",
            "TRACKVIB_LOG_LEVEL": "warning",
            **self.env,
        }
        self.log = open(self.db.with_suffix(".log"), "wb")
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "trackvib.service", "serve", "--port", str(self.port)],
            cwd=ROOT,
            env=env,
            stdout=self.log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise SystemExit(self.db.with_suffix(".log").read_text()[-2000:])
            try:
                if httpx.get(self.url + "/health", timeout=2).status_code < 500:
                    return self
            except httpx.HTTPError:
                time.sleep(0.2)
        raise SystemExit("the service did not start within 60 s")

    def __exit__(self, *_exc) -> None:
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGTERM)
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()
        self.log.close()


def _latencies_ms(api: httpx.Client, path: str, seconds: float) -> list[float]:
    out: list[float] = []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        t0 = time.perf_counter()
        api.get(path).raise_for_status()
        out.append((time.perf_counter() - t0) * 1e3)
    return out


def login_flood_scenario(seconds: float = 8.0, throttled: bool = False) -> None:
    """GET /jobs median latency (ms) before and during a 16-thread wrong-password flood."""
    env = {"TRACKVIB_LOGIN_HASH_THREADS": "2"}
    if not throttled:
        env |= {
            "TRACKVIB_LOGIN_MAX_FAILURES": "1000000000",
            "TRACKVIB_LOGIN_MAX_FAILURES_PER_ADDRESS": "1000000000",
        }
    with (
        tempfile.TemporaryDirectory() as tmp,
        Server(Path(tmp), **env) as srv,
        httpx.Client(base_url=srv.url, headers=bearer(srv.token), timeout=60) as api,
    ):
        api.post("/users", json={"name": "eve", "role": "viewer", "password": "right-pass"})
        before = _latencies_ms(api, "/jobs", seconds)
        stop = threading.Event()
        codes: Counter[int] = Counter()
        counted = threading.Lock()

        def flood(i: int) -> None:
            with httpx.Client(base_url=srv.url, timeout=60) as c:
                while not stop.is_set():
                    body = {"username": "eve" if i % 2 else f"u{i}", "password": "wrong"}
                    code = c.post("/auth/login", json=body).status_code
                    with counted:
                        codes[code] += 1

        threads = [threading.Thread(target=flood, args=(i,)) for i in range(FLOOD_THREADS)]
        for t in threads:
            t.start()
        try:
            during = _latencies_ms(api, "/jobs", seconds)
        finally:
            stop.set()
            for t in threads:
                t.join(60)
    mode = "default throttle" if throttled else "throttle out of reach: the pool alone"
    print(f"login flood ({FLOOD_THREADS} threads, {mode}):")
    print(f"  GET /jobs median before: {statistics.median(before):8.1f} ms ({len(before)} GETs)")
    print(f"  GET /jobs median during: {statistics.median(during):8.1f} ms ({len(during)} GETs)")
    print(f"  login answers during the flood: {dict(sorted(codes.items()))}")


SCENARIOS: dict[str, Callable[[argparse.Namespace], None]] = {
    "login_flood": lambda a: login_flood_scenario(a.seconds, a.throttled),
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", choices=sorted(SCENARIOS), help="run one scenario")
    parser.add_argument("--seconds", type=float, default=8.0, help="each measuring phase (s)")
    parser.add_argument(
        "--throttled", action="store_true", help="login_flood: keep the default throttle"
    )
    args = parser.parse_args(argv)
    for name, run in SCENARIOS.items():
        if args.only in (None, name):
            run(args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
