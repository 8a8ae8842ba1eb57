"""Fault benchmarks on a real `trackvib serve` (issue 19): one function per scenario, each
starting its own server on a temporary SQLite file and printing what it saw.

- ``outage``: a job runs, the database and its WAL are made immutable (``chattr +i``, needs
  root) for ``--outage-s`` seconds, then writable again; prints the jobs lost and failed and
  the job's attempts, and how long after the outage it finished.
- ``login_flood``: GET /jobs median latency before and during a flood of wrong-password logins
  from 16 threads (no workers). The throttle's limits are raised out of reach by default, so
  the run measures the worst case (a flood from many addresses) that only the bounded argon2
  pool (TRACKVIB_LOGIN_HASH_THREADS) protects against; ``--throttled`` keeps the default
  limits (the flood then gets 429 after 20 failures).
- ``large_csv``: uploads a large recording CSV (default 400,000 rows, 100 km at 0.25 m, some
  6 MB, with the recording body limit raised for it) and, while it is uploaded and parsed,
  times ``GET /health`` every 0.1 s; prints the slowest and median /health latency during the
  upload, the upload's status and time, and the server's RSS before, at peak and after.

A benchmark, not a test (the tests are tests/service/test_job_lease_faults.py). Keep each run
under a minute.

    python bench/fault_bench.py [--only outage] [--outage-s 10] [--lease-s 3]
    python bench/fault_bench.py --only login_flood [--seconds 8] [--throttled]
    python bench/fault_bench.py --only large_csv [--rows 400000]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import httpx
import numpy as np

REPO = Path(__file__).resolve().parents[1]
BACKEND = REPO / "backend"
sys.path.insert(0, str(BACKEND))
sys.path.insert(0, str(REPO / "tests"))
from auth_helpers import make_token  # noqa: E402
from helpers import wait_for  # noqa: E402
from infra import free_port  # noqa: E402

# a few seconds of solver time (as tests/service/conftest.py long_scenario(2.0))
JOB = {
    "vehicle": {"type": "moving_load", "loads_kN": [100], "offsets_m": [0]},
    "track": "zhai-2004",
    "track_length_m": 120,
    "speed_kmh": 50,
    "duration_s": 2.0,
    "time_step_s": 1e-4,
}
FINAL = ("succeeded", "failed", "cancelled")
FLOOD_THREADS = 16
DX = 0.25  # m between the large CSV's samples
DEADLINE_S = 50.0  # the large CSV scenario stops probing after this (assumed)


@contextlib.contextmanager
def server(db: Path, workers: int = 1, **env: str) -> Iterator[tuple[httpx.Client, int]]:
    """`trackvib serve` on ``db`` and a free port (its log next to the database's directory);
    yields a client of /api/v1 carrying an admin token and the server's pid. Stopped with
    SIGTERM at the end."""
    url = f"sqlite:///{db}"
    token = make_token(url, "bench", "admin", "fault-bench")
    port = free_port()
    full_env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(BACKEND), os.environ.get("PYTHONPATH", "")]),
        "TRACKVIB_DATABASE_URL": url,
        "TRACKVIB_WORKERS": str(workers),
        "TRACKVIB_LOG_LEVEL": "warning",
        **env,
    }
    cmd = [sys.executable, "-m", "trackvib.service", "serve", "--port", str(port)]
    with open(db.parent.parent / "server.log", "ab") as log:
        proc = subprocess.Popen(
            cmd, cwd=REPO, env=full_env, stdout=log, stderr=subprocess.STDOUT,
            start_new_session=True,
        )  # fmt: skip
    client = httpx.Client(
        base_url=f"http://127.0.0.1:{port}/api/v1",
        headers={"Authorization": f"Bearer {token}"},
        timeout=30,
    )
    try:

        def up() -> bool:
            if proc.poll() is not None:
                raise RuntimeError("the server exited; see server.log")
            with contextlib.suppress(httpx.HTTPError):
                return client.get("/health").json()["workers_alive"] == workers
            return False

        wait_for("the server to start", up, timeout=90)
        yield client, proc.pid
    finally:
        client.close()
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def _chattr(flag: str, *paths: Path) -> None:
    subprocess.run(["chattr", flag, *(str(p) for p in paths if p.exists())], check=False)


def outage_scenario(outage_s: float = 10.0, lease_s: float = 3.0) -> dict[str, Any]:
    """A job runs; the database and its WAL are immutable for ``outage_s`` seconds. Prints and
    returns the jobs lost (not finished a minute after the outage) and failed, the job's
    attempts and the seconds from the end of the outage to its end."""
    if os.geteuid() != 0:
        raise SystemExit("outage: chattr +i needs root")
    with tempfile.TemporaryDirectory(prefix="fault-bench-") as tmp:
        data = Path(tmp) / "data"
        data.mkdir()
        db = data / "trackvib.db"
        files = (db, db.with_name(db.name + "-wal"))
        with server(db, workers=1, TRACKVIB_LEASE_SECONDS=f"{lease_s:g}") as (c, _pid):
            job = c.post("/jobs", json={"scenario": JOB, "label": "outage"}).json()
            wait_for("the job to run", lambda: c.get(f"/jobs/{job['id']}").json()["progress"] > 0)
            _chattr("+i", *files)
            try:
                time.sleep(outage_s)  # the outage itself (a benchmark, not a test)
            finally:
                _chattr("-i", *files)
            back = time.monotonic()
            with contextlib.suppress(AssertionError):  # helpers.wait_for's timeout
                wait_for(
                    "the job to finish",
                    lambda: c.get(f"/jobs/{job['id']}").json()["status"] in FINAL,
                    timeout=60,
                )
            after = time.monotonic() - back
            got = c.get(f"/jobs/{job['id']}").json()
            failed = c.get("/jobs", params={"status": "failed"}).json()["total"]
    out = {
        "outage_s": outage_s,
        "lease_s": lease_s,
        "jobs_lost": int(got["status"] not in FINAL),
        "jobs_failed": failed,
        "status": got["status"],
        "attempts": got["attempts"],
        "finished_s_after_outage": round(after, 1) if got["status"] in FINAL else None,
    }
    print("outage:", ", ".join(f"{k} {v}" for k, v in out.items()))
    return out


def _rss_mb(pid: int) -> float:
    """Resident memory of process ``pid`` and its children (the worker pool), MB."""
    total = 0.0
    pids = [pid]
    with contextlib.suppress(OSError):
        pids += [int(p) for p in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    for p in pids:
        try:
            for line in Path(f"/proc/{p}/status").read_text().splitlines():
                if line.startswith("VmRSS:"):
                    total += int(line.split()[1]) / 1024
        except OSError:
            pass
    return total


def large_csv_scenario(rows: int = 400_000) -> None:
    """Upload a CSV of ``rows`` samples; print /health latency during it and the RSS."""
    x = np.arange(rows) * DX
    y = np.round(1.5 * np.sin(2 * np.pi * x / 10.0), 3)
    body = ("chainage_m,longitudinal_level_mm\n" + "\n".join(
        f"{a:.2f},{b:.3f}" for a, b in zip(x, y, strict=True)) + "\n").encode()  # fmt: skip
    limit = str(len(body) + 10**6)
    with tempfile.TemporaryDirectory(prefix="fault-bench-") as tmp:
        data = Path(tmp) / "data"
        data.mkdir()
        with server(data / "trackvib.db", 0, TRACKVIB_MAX_RECORDING_BODY_BYTES=limit) as (api, pid):
            line = {"id": "BIG", "name": "large csv", "track": "zhai-2004",
                    "sections": [{"id": "A", "start_m": 0, "end_m": float(x[-1])}]}  # fmt: skip
            assert api.post("/lines", json=line).status_code == 201
            before = _rss_mb(pid)
            out: dict[str, object] = {}

            def upload() -> None:
                t0 = time.monotonic()
                files = {"file": ("big.csv", body, "text/csv")}
                r = api.post("/lines/BIG/recordings", files=files, data={"name": "big"})
                out["status"], out["seconds"] = r.status_code, time.monotonic() - t0

            t = threading.Thread(target=upload, daemon=True)
            t.start()
            latencies, peak = [], before
            deadline = time.monotonic() + DEADLINE_S
            with httpx.Client(base_url=str(api.base_url), timeout=120) as probe:
                while t.is_alive() and time.monotonic() < deadline:
                    t0 = time.monotonic()
                    probe.get("/health")
                    latencies.append(time.monotonic() - t0)
                    peak = max(peak, _rss_mb(pid))
                    time.sleep(0.1)
            after = _rss_mb(pid)
    status = out.get("status", f"unfinished after {DEADLINE_S:g} s")
    print(f"large CSV: {rows} rows, {len(body) / 1e6:.1f} MB -> {status} "
          f"in {out.get('seconds', DEADLINE_S):.1f} s")  # fmt: skip
    if latencies:
        median, slowest = statistics.median(latencies) * 1e3, max(latencies) * 1e3
        print(f"  /health during the upload: {len(latencies)} probes, median {median:.0f} ms, "
              f"slowest {slowest:.0f} ms")  # fmt: skip
    print(f"  server RSS: before {before:.0f} MB, peak {peak:.0f} MB, after {after:.0f} MB")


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
    with tempfile.TemporaryDirectory(prefix="fault-bench-") as tmp:
        data = Path(tmp) / "data"
        data.mkdir()
        with server(data / "trackvib.db", workers=0, **env) as (api, _pid):
            mode = "default throttle" if throttled else "throttle out of reach: the pool alone"
            print(f"login flood ({FLOOD_THREADS} threads, {mode}):")
            _flood(api, seconds)


def _flood(api: httpx.Client, seconds: float) -> None:
    """Prints GET /jobs latencies before and during the flood, and the logins' answers."""
    api.post("/users", json={"name": "eve", "role": "viewer", "password": "right-pass"})
    before = _latencies_ms(api, "/jobs", seconds)
    stop = threading.Event()
    codes: Counter[int] = Counter()
    counted = threading.Lock()

    def flood(i: int) -> None:
        with httpx.Client(base_url=api.base_url, timeout=60) as c:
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
    print(f"  GET /jobs median before: {statistics.median(before):8.1f} ms ({len(before)} GETs)")
    print(f"  GET /jobs median during: {statistics.median(during):8.1f} ms ({len(during)} GETs)")
    print(f"  login answers during the flood: {dict(sorted(codes.items()))}")


SCENARIOS: dict[str, Callable[[argparse.Namespace], Any]] = {
    "outage": lambda a: outage_scenario(a.outage_s, a.lease_s),
    "login_flood": lambda a: login_flood_scenario(a.seconds, a.throttled),
    "large_csv": lambda a: large_csv_scenario(a.rows),
}


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--only", choices=sorted(SCENARIOS), action="append", help="scenario(s)")
    p.add_argument("--outage-s", type=float, default=10.0, help="outage length, s")
    p.add_argument("--lease-s", type=float, default=3.0, help="TRACKVIB_LEASE_SECONDS")
    p.add_argument("--seconds", type=float, default=8.0, help="login_flood: each phase, s")
    p.add_argument("--throttled", action="store_true", help="login_flood: default throttle")
    p.add_argument("--rows", type=int, default=400_000, help="large_csv: CSV rows")
    args = p.parse_args(argv)
    for name in args.only or list(SCENARIOS):
        SCENARIOS[name](args)


if __name__ == "__main__":
    main()
