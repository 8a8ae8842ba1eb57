"""Line study benchmark (issue 11): a 10 km line with a PSD-generated recording (FRA class 5),
one coach at 120 km/h, on a real `trackvib serve` with 2 embedded workers.

Prints the wall time, km per CPU-minute, and the overhead of splitting: the solver time of
the windows against the wall time x workers (dispatch, set-up, storing, stitching), and the
extra rail the margins make the windows model. A benchmark, not a test: run it on an idle
machine (``make bench-study``).

The recording is uploaded as a CSV file (multipart), as an engineer's upload is, at
``--sample-m`` (0.5 m by default; 0.25 m makes 100 km about a 6 MB file). The service runs with
its default limits (queue cap, recording body limit), so a long study shows that its windows
are queued in waves.

``--runs 4`` studies two vehicles (the Manchester coach and the CC 2600 locomotive) at two
speeds (``--speed-kmh`` and ``--second-speed-kmh``, 120 and 80 km/h by default); ``--runs``
takes the first N of those four (coach at the first speed, locomotive at the first, coach at
the second, locomotive at the second). ``--length-km`` is ``--km``.

    python bench/study_bench.py [--length-km 10] [--runs 1] [--workers 2] [--window-m 250]
                                [--sample-m 0.5]
"""

from __future__ import annotations

import argparse
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx
import numpy as np

REPO = Path(__file__).resolve().parents[1]
BACKEND = REPO / "backend"
sys.path.insert(0, str(BACKEND))

from trackvib.solver.irregularity import sample_profile  # noqa: E402

SAMPLE_M = 0.5  # recording-car sample interval (assumed; cars record every 0.25-0.5 m)
VEHICLES = ("manchester-coach", "cc2600")  # the two trains of --runs 2 to 4


def study_runs(n: int, speed_kmh: float, second_speed_kmh: float) -> list[dict]:
    """The first ``n`` (1 to 4) of: each vehicle at the first speed, then at the second."""
    runs = [
        {"vehicle": v, "speed_kmh": s, "label": f"{v} at {s:g} km/h"}
        for s in (speed_kmh, second_speed_kmh)
        for v in VEHICLES
    ]
    return runs[:n]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def cli(env: dict, *args: str) -> str:
    r = subprocess.run(
        [sys.executable, "-m", "trackvib.service", *args],
        cwd=REPO, env=env, capture_output=True, text=True, check=True,
    )
    return r.stdout.strip()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--km", "--length-km", dest="km", type=float, default=10.0,
                    help="length of line studied, km")
    ap.add_argument("--runs", type=int, default=1, choices=(1, 2, 3, 4),
                    help="runs of the study: two vehicles at two speeds (see above)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--window-m", type=float, default=None)
    ap.add_argument("--speed-kmh", type=float, default=120.0)
    ap.add_argument("--second-speed-kmh", type=float, default=80.0)
    ap.add_argument("--sample-m", type=float, default=SAMPLE_M,
                    help="recording sample interval (m)")
    args = ap.parse_args()
    length = args.km * 1000.0
    # a SIGTERM (a timeout) ends through the finally below, which stops the server
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))

    tmp = Path(tempfile.mkdtemp(prefix="trackvib-study-bench-"))
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(BACKEND), os.environ.get("PYTHONPATH", "")]),
        "TRACKVIB_DATABASE_URL": f"sqlite:///{tmp / 'bench.db'}",
        "TRACKVIB_WORKERS": str(args.workers),
        "TRACKVIB_LOG_LEVEL": "warning",
    }
    cli(env, "migrate")
    token = cli(env, "token", "create", "--user", "bench", "--role", "engineer").split()[-1]
    port = free_port()
    log = open(tmp / "server.log", "wb")  # noqa: SIM115
    server = subprocess.Popen(
        [sys.executable, "-m", "trackvib.service", "serve", "--host", "127.0.0.1",
         "--port", str(port)],
        cwd=REPO, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
    )
    c = httpx.Client(base_url=f"http://127.0.0.1:{port}/api/v1", timeout=60,
                     headers={"Authorization": f"Bearer {token}"})
    try:
        for _ in range(300):
            try:
                if c.get("/health").json().get("workers_alive") == args.workers:
                    break
            except httpx.HTTPError:
                pass
            time.sleep(0.2)
        sections = [
            {"id": f"K{k:02d}", "label": f"km {k}", "start_m": k * 1000.0,
             "end_m": min((k + 1) * 1000.0, length)}
            for k in range(int(np.ceil(length / 1000.0)))
        ]
        r = c.post("/lines", json={"id": "BENCH", "name": f"{args.km:g} km bench line",
                                   "track": "zhai-2004", "sections": sections})
        r.raise_for_status()
        # the recording covers the margins too (a recording car records the whole line)
        dx = args.sample_m
        x = np.arange(-400.0, length + 400.0 + dx / 2, dx)
        z_mm = 1e3 * sample_profile("fra-5", 7, 1.524, 70.0, x)
        csv = ("chainage_m,longitudinal_level_mm\n" + "\n".join(
            f"{a:.2f},{b:.3f}" for a, b in zip(x, z_mm, strict=True)) + "\n").encode()
        t_up = time.monotonic()
        r = c.post("/lines/BENCH/recordings",
                   files={"file": ("bench.csv", csv, "text/csv")},
                   data={"name": "FRA class 5 (PSD sample)", "recorded_on": "2026-06-01"})
        r.raise_for_status()
        upload_s = time.monotonic() - t_up
        rec = r.json()
        body = {"line_id": "BENCH", "from_m": 0, "to_m": length, "recording_id": rec["id"],
                "runs": study_runs(args.runs, args.speed_kmh, args.second_speed_kmh)}
        if args.window_m:
            body["window_m"] = args.window_m
        r_est = c.post("/studies/estimate", json=body)  # a refusal is printed, not fatal
        est = r_est.json() if r_est.status_code == 200 else None
        t0 = time.monotonic()
        r = c.post("/studies", json=body)
        r.raise_for_status()
        sid = r.json()["id"]
        refused = []  # polls answered with an error (503: storage busy while settling)
        while True:
            r = c.get(f"/studies/{sid}")
            if r.status_code != 200:
                refused.append(f"{r.status_code} {r.text[:120]}")
                time.sleep(2.0)
                continue
            st = r.json()
            if st["status"] in ("succeeded", "failed", "cancelled"):
                break
            time.sleep(0.5)
        wall = time.monotonic() - t0
        windows = st["windows"]
        window_jobs = [c.get(f"/jobs/{w['job_id']}").json() for w in windows]
        workers_seen = {j["worker_id"] for j in window_jobs}
        solver_s = st["timing"]["solver_s"]
        modelled = sum(w["model_to_m"] - w["model_from_m"] for w in windows)
        cpu_min = wall * args.workers / 60.0
        print(f"line: {args.km:g} km, {len(sections)} sections; recording {rec['samples']} "
              f"samples at {dx:g} m, a {len(csv) / 1e6:.1f} MB CSV uploaded in {upload_s:.1f} s;"
              f" runs: {'; '.join(r['label'] for r in body['runs'])}")
        print(f"study {sid}: {st['status']}, {len(windows)} windows of {st['window_m']:g} m "
              f"(run-in {st['margins']['run_in_m']:.1f} m, run-out "
              f"{st['margins']['run_out_m']:.1f} m), on {len(workers_seen)} workers")
        print(f"estimated before submitting: {est['expected_seconds']:.0f} s wall" if est else
              f"no estimate: {r_est.status_code} {r_est.text[:300]}")
        print(f"wall time: {wall:.1f} s  (targets on 2 cores: 10 km, 1 run in at most 180 s; "
              "100 km, 4 runs in at most 600 s)")
        print(f"km per CPU-minute: {args.km / cpu_min:.2f} "
              f"(km x runs: {args.km * args.runs / cpu_min:.2f}; load {os.getloadavg()[0]:.2f})")
        print(f"solver time of the windows: {solver_s:.1f} s; wall x workers: "
              f"{wall * args.workers:.1f} s; splitting overhead (dispatch, set-up, storing, "
              f"stitching): {100 * (wall * args.workers - solver_s) / max(solver_s, 1e-9):.0f} %"
              f" of the solver time, an overhead share of "
              f"{100 * (1 - solver_s / max(wall * args.workers, 1e-9)):.0f} % of wall x workers")
        print(f"rail modelled: {modelled / 1000:.2f} km for {args.km:g} km studied x "
              f"{args.runs} run(s) (margins: +{100 * (modelled / (length * args.runs) - 1):.0f} %)")
        last = max(j["finished_at"] for j in window_jobs)
        print(f"windows done {last}, study settled {st['timing']['finished_at']}; polls refused: "
              f"{len(refused)}" + (f" (first: {refused[0]})" if refused else ""))
    finally:
        c.close()
        server.send_signal(signal.SIGTERM)
        try:
            server.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(server.pid, signal.SIGKILL)
        log.close()


if __name__ == "__main__":
    main()
