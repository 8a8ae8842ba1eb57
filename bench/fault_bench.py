"""Fault benchmarks against a real `trackvib serve` (one function per scenario).

- :func:`large_csv_scenario` (issue 19 item 6): uploads a large recording CSV (default 400,000
  rows, 100 km at 0.25 m, some 6 MB, with the recording body limit raised for it) and,
  while it is uploaded and parsed, times ``GET /health`` every 0.1 s; prints the slowest and
  median /health latency during the upload, the upload's status and time, and the server's
  RSS before and after (from /proc).

Run: ``.venv/bin/python bench/fault_bench.py [--only large_csv] [--rows 400000]``. Each
scenario gives up after ``DEADLINE_S`` (the server is stopped whatever happens, SIGTERM too).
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
from pathlib import Path

import httpx
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from auth_helpers import bearer, make_token  # noqa: E402
from infra import free_port  # noqa: E402

DX = 0.25  # m between samples
DEADLINE_S = 50.0  # a scenario stops probing and stops its server after this (assumed)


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


def _server(directory: Path, **env: str) -> tuple[subprocess.Popen, httpx.Client]:
    url = f"sqlite:///{directory / 'bench.db'}"
    token = make_token(url, "admin", "admin", "bench")
    port = free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "trackvib.service", "serve", "--host", "127.0.0.1",
         "--port", str(port)],
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT / "backend"), "TRACKVIB_DATABASE_URL": url,
             "TRACKVIB_WORKERS": "0", "TRACKVIB_LOG_LEVEL": "warning", **env},
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )  # fmt: skip
    api = httpx.Client(
        base_url=f"http://127.0.0.1:{port}/api/v1", headers=bearer(token), timeout=120
    )
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        try:
            if api.get("/health").status_code == 200:
                return proc, api
        except httpx.HTTPError:
            time.sleep(0.2)
    proc.kill()
    raise SystemExit("the server did not start")


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def large_csv_scenario(rows: int = 400_000) -> None:
    """Upload a CSV of ``rows`` samples; print /health latency during it and the RSS."""
    x = np.arange(rows) * DX
    y = np.round(1.5 * np.sin(2 * np.pi * x / 10.0), 3)
    body = ("chainage_m,longitudinal_level_mm\n" + "\n".join(
        f"{a:.2f},{b:.3f}" for a, b in zip(x, y, strict=True)) + "\n").encode()  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        proc, api = _server(Path(tmp), TRACKVIB_MAX_RECORDING_BODY_BYTES=str(len(body) + 10**6))
        try:
            line = {"id": "BIG", "name": "large csv", "track": "zhai-2004",
                    "sections": [{"id": "A", "start_m": 0, "end_m": float(x[-1])}]}  # fmt: skip
            assert api.post("/lines", json=line).status_code == 201
            before = _rss_mb(proc.pid)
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
                    peak = max(peak, _rss_mb(proc.pid))
                    time.sleep(0.1)
            after = _rss_mb(proc.pid)
        finally:
            api.close()
            _stop(proc)
    status = out.get("status", f"unfinished after {DEADLINE_S:g} s")
    print(f"large CSV: {rows} rows, {len(body) / 1e6:.1f} MB -> {status} "
          f"in {out.get('seconds', DEADLINE_S):.1f} s")  # fmt: skip
    if latencies:
        median, slowest = statistics.median(latencies) * 1e3, max(latencies) * 1e3
        print(f"  /health during the upload: {len(latencies)} probes, median {median:.0f} ms, "
              f"slowest {slowest:.0f} ms")  # fmt: skip
    print(f"  server RSS: before {before:.0f} MB, peak {peak:.0f} MB, after {after:.0f} MB")


SCENARIOS = {"large_csv": large_csv_scenario}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", choices=sorted(SCENARIOS), help="run one scenario")
    parser.add_argument("--rows", type=int, default=400_000, help="large_csv: CSV rows")
    args = parser.parse_args()
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(1))  # the servers are stopped then too
    for name, fn in SCENARIOS.items():
        if args.only in (None, name):
            fn(args.rows) if name == "large_csv" else fn()


if __name__ == "__main__":
    main()
