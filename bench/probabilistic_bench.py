"""Probabilistic line study benchmark (issue 23): a 2 km line with a soft section, one run,
50 Monte Carlo samples of a lognormal subgrade field (and a new realisation of the FRA class 5
spectrum per sample), through the real API.

Prints the wall time on a `trackvib serve` with 2 embedded workers (SQLite), then on the
Celery backend (`trackvib serve` with TRACKVIB_QUEUE=celery and 1, then 2 `trackvib worker`
processes of concurrency 1, on a Redis and a PostgreSQL started for the run: tests/infra.py)
and the speed-up from 1 to 2 Celery workers. Last, the time saved by sharing a window's
prepared track (assembly, factors, compliance columns: solver/share.py) between samples that
differ only in the irregularity: in this process, ``--sharing-samples`` samples of one window's
model (FRA class 5 drawn anew per sample) run with the sharing off, then on; it prints the
per-window set-up (wall and CPU) before and after, and checks the results are the same.

A benchmark, not a test: run the full size on an idle machine. For a quick check of the script
use ``--km 0.2 --samples 2 --moving-load`` (a 100 kN moving load instead of the coach).

    python bench/probabilistic_bench.py [--km 2] [--samples 50] [--window-m 250]
        [--vehicle manchester-coach] [--speed-kmh 120] [--moving-load]
        [--embedded-workers 2] [--celery-workers 1 2] [--no-celery]
        [--sharing-only] [--sharing-samples 6] [--sharing-model-m 434]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import httpx

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from auth_helpers import bearer, make_token  # noqa: E402
from infra import CeleryWorkers, PostgresServer, RedisServer, free_port  # noqa: E402

FINAL = ("succeeded", "failed", "cancelled")
LINE_ID = "PBENCH"
SOFT_SUBGRADE_N_PER_M = 2.6e7  # a third of zhai-2004's 77.5 MN/m (assumed soft section)
VARIABILITY = {
    "support": [{"parameter": "subgrade.stiffness_N_per_m", "distribution": "lognormal",
                 "cov": 0.2, "correlation_length_m": 20}],
    "seed": 23,
}  # fmt: skip


def workload(args: argparse.Namespace) -> tuple[dict[str, Any], dict[str, Any]]:
    """The line (sections of 200 m, the one in the middle soft) and the study body."""
    length = args.km * 1000.0
    n = max(1, int(-(-length // 200)))
    mid = n // 2
    sections = [
        {"id": f"S{i:02d}", "start_m": 200.0 * i, "end_m": min(200.0 * (i + 1), length),
         **({"track": {"subgrade": {"stiffness_N_per_m": SOFT_SUBGRADE_N_PER_M}}}
            if i == mid else {})}
        for i in range(n)
    ]  # fmt: skip
    run = (
        {"vehicle": {"type": "moving_load", "loads_kN": [100]}, "speed_kmh": args.speed_kmh}
        if args.moving_load
        else {"vehicle": args.vehicle, "speed_kmh": args.speed_kmh}
    )
    line = {"id": LINE_ID, "name": f"{args.km:g} km probabilistic bench line",
            "track": "zhai-2004", "sections": sections}  # fmt: skip
    study = {"line_id": LINE_ID, "from_m": 0, "to_m": length, "runs": [run],
             "irregularity": {"spectrum": "fra-5", "seed": 7}, "samples": args.samples,
             "variability": {**VARIABILITY, "irregularity": "resample"},
             "label": f"probabilistic bench, {args.samples} samples"}  # fmt: skip
    if args.window_m:
        study["window_m"] = args.window_m
    return line, study


def _env(database_url: str, workers: int, jobs: int, **extra: str) -> dict[str, str]:
    return {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(ROOT / "backend"), os.environ.get("PYTHONPATH", "")]),
        "TRACKVIB_DATABASE_URL": database_url,
        "TRACKVIB_WORKERS": str(workers),
        "TRACKVIB_LOG_LEVEL": "warning",
        "TRACKVIB_MAX_QUEUED_JOBS": str(max(100, jobs)),
        "TRACKVIB_MAX_QUEUED_JOBS_PER_USER": str(max(20, jobs)),
        **extra,
    }


def timed_study(env: dict[str, str], token: str, workers: int, args, log_path: Path) -> dict:
    """Start `trackvib serve` with ``env``, wait for ``workers`` live workers, post the line and
    the study and wait until it settles: {wall_s, study, estimate}."""
    port = free_port()
    log = open(log_path, "ab")  # noqa: SIM115
    proc = subprocess.Popen(
        [sys.executable, "-m", "trackvib.service", "serve", "--host", "127.0.0.1",
         "--port", str(port)],
        env=env, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
    )  # fmt: skip
    api = httpx.Client(base_url=f"http://127.0.0.1:{port}/api/v1", headers=bearer(token),
                       timeout=60)  # fmt: skip
    try:
        deadline = time.monotonic() + 180
        while True:  # the API answers and every worker beats (warmed up)
            with contextlib.suppress(httpx.HTTPError):
                if api.get("/health").json().get("workers_alive") == workers:
                    break
            if time.monotonic() > deadline:
                raise RuntimeError(f"the service did not come up: see {log_path}")
            time.sleep(0.2)
        line, body = workload(args)
        api.post("/lines", json=line).raise_for_status()
        est = api.post("/studies/estimate", json=body)
        est.raise_for_status()
        t0 = time.perf_counter()
        r = api.post("/studies", json=body)
        r.raise_for_status()
        sid = r.json()["id"]
        while True:
            st = api.get(f"/studies/{sid}").json()
            if st["status"] in FINAL:
                break
            time.sleep(0.5)
        wall = time.perf_counter() - t0
        if st["status"] != "succeeded":
            raise RuntimeError(f"study {sid} {st['status']}: {st.get('error')}")
        return {"wall_s": wall, "study": st, "estimate": est.json()}
    finally:
        api.close()
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
        log.close()


def embedded(args, tmp: Path) -> dict:
    url = f"sqlite:///{tmp / 'embedded.db'}"
    token = make_token(url, "bench", "engineer", "bench")
    env = _env(url, args.embedded_workers, _jobs(args))
    return timed_study(env, token, args.embedded_workers, args, tmp / "embedded.log")


def celery(args, workers: int, redis: RedisServer, pg: PostgresServer, tmp: Path) -> dict:
    url = pg.create_database("pbench")
    token = make_token(url, "bench", "engineer", "bench")
    redis.flush(redis.url)
    env = _env(url, workers, _jobs(args), TRACKVIB_QUEUE="celery", TRACKVIB_BROKER_URL=redis.url)
    group = CeleryWorkers(env, tmp, n=workers).start()
    try:
        return timed_study(env, token, workers, args, tmp / f"celery-{workers}.log")
    finally:
        group.stop()


def _jobs(args) -> int:
    """An upper bound of the study's window jobs (for the queue caps): windows of at least
    20 m over the range, times the sets."""
    return int(args.km * 1000 / 20 + 1) * (args.samples + 1)


def report(what: str, res: dict) -> None:
    st, est = res["study"], res["estimate"]
    print(f"{what}: {res['wall_s']:.1f} s wall for {est['jobs']} window jobs "
          f"({est['windows']} windows x {est['samples']} sets); estimated "
          f"{est['expected_seconds']:.0f} s; solver time {st['timing']['solver_s']:.1f} s; "
          f"load {os.getloadavg()[0]:.2f}", flush=True)  # fmt: skip


def window_scenario(args, seed: int) -> dict[str, Any]:
    """One study window's model (a 250 m window and its margins: 434 m, README "A window that
    moves with the train") as the solver runs it, FRA class 5 drawn with ``seed``."""
    vehicle = ({"type": "moving_load", "loads_kN": [100.0]} if args.moving_load
               else args.vehicle)  # fmt: skip
    return {
        "vehicle": vehicle,
        "track": "zhai-2004",
        "track_length_m": args.sharing_model_m,
        "speed_kmh": args.speed_kmh,
        "initial_state": "static_equilibrium",
        "irregularity": {"spectrum": "fra-5", "seed": seed},
    }


def _solve(scenario: dict[str, Any]) -> tuple[Any, float, float]:
    """The solver's raw run of ``scenario``, its wall and CPU time, s."""
    from trackvib.solver.engine import run
    from trackvib.solver.resolve import resolve
    from trackvib.solver.scenario import parse_scenario
    from trackvib.solver.simulate import build_excitation

    t0, c0 = time.perf_counter(), time.process_time()
    res = resolve(parse_scenario(scenario))
    raw = run(res, build_excitation(res))
    return raw, time.perf_counter() - t0, time.process_time() - c0


def sharing(args) -> None:
    """Run ``--sharing-samples`` irregularity samples of one window with the sharing off, then
    on; print the per-window set-up before and after and the time saved."""
    import numpy as np

    from trackvib.solver import share

    n = args.sharing_samples
    _solve(window_scenario(args, 0))  # load the compiled kernels first
    rows, wheel = {}, {}
    for on in (False, True):
        share.set_sharing(on)
        share.clear_cache()
        runs = [_solve(window_scenario(args, k)) for k in range(1, n + 1)]
        rows[on] = np.array([[r.setup_wall_s, r.setup_cpu_s, r.solve_wall_s, w, c]
                             for r, w, c in runs])  # fmt: skip
        wheel[on] = [r.wheel_force_N for r, _, _ in runs]
    stats = share.cache_stats()
    same = all(np.array_equal(a, b) for a, b in zip(wheel[False], wheel[True], strict=True))
    off, on = rows[False], rows[True]
    print(f"sharing, {n} samples of a {args.sharing_model_m:g} m window model, load "
          f"{os.getloadavg()[0]:.2f}: set-up per window off {off[:, 0].mean():.3f} s wall, "
          f"{off[:, 1].mean():.3f} s CPU; on, first sample {on[0, 0]:.3f} s wall / "
          f"{on[0, 1]:.3f} s CPU, the others {on[1:, 0].mean():.3f} s wall / "
          f"{on[1:, 1].mean():.3f} s CPU; solve {off[:, 2].mean():.2f} s per sample",
          flush=True)  # fmt: skip
    print(f"time saved by sharing the track between samples with the same track: set-up "
          f"{off[:, 1].sum() - on[:, 1].sum():.2f} s CPU of {off[:, 1].sum():.2f} s "
          f"({off[:, 0].sum() - on[:, 0].sum():.2f} s wall of {off[:, 0].sum():.2f} s); whole "
          f"samples {off[:, 4].sum() - on[:, 4].sum():.2f} s CPU of {off[:, 4].sum():.2f} s "
          f"({off[:, 3].sum() - on[:, 3].sum():.2f} s wall of {off[:, 3].sum():.2f} s, the "
          f"solve's wall time varies with the load); wheel forces bit for bit the same: "
          f"{'yes' if same else 'NO'}; store hits {stats['hits']}, "
          f"{stats['bytes'] / 2**20:.1f} MB held", flush=True)  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--km", type=float, default=2.0, help="length of line studied, km")
    ap.add_argument("--samples", type=int, default=50, help="Monte Carlo samples (1..1000)")
    ap.add_argument("--window-m", type=float, default=None, help="default: the planner's")
    ap.add_argument("--vehicle", default="manchester-coach", help="a vehicle preset")
    ap.add_argument("--speed-kmh", type=float, default=120.0)
    ap.add_argument("--moving-load", action="store_true", help="a 100 kN moving load instead")
    ap.add_argument("--embedded-workers", type=int, default=2)
    ap.add_argument("--celery-workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--no-celery", action="store_true", help="the embedded run only")
    ap.add_argument("--sharing-only", action="store_true", help="only the sharing figure")
    ap.add_argument("--sharing-samples", type=int, default=6)
    ap.add_argument("--sharing-model-m", type=float, default=434.0, help="one window's model")
    args = ap.parse_args(argv)
    if args.sharing_only:
        sharing(args)
        return 0
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # a timeout stops the servers
    run = "a 100 kN moving load" if args.moving_load else args.vehicle
    print(f"{args.km:g} km, one run ({run} at {args.speed_kmh:g} km/h), {args.samples} samples "
          f"(subgrade lognormal cov 0.2, 20 m; FRA class 5 resampled); {os.cpu_count()} cores",
          flush=True)  # fmt: skip
    with tempfile.TemporaryDirectory(prefix="trackvib-pbench-") as d:
        tmp = Path(d)
        report(f"embedded, {args.embedded_workers} workers", embedded(args, tmp))
        if not args.no_celery:
            redis = RedisServer(tmp / "redis").start()
            pg = PostgresServer().start()
            times = {}
            try:
                for n in args.celery_workers:
                    res = celery(args, n, redis, pg, tmp)
                    times[n] = res["wall_s"]
                    report(f"celery, {n} worker(s)", res)
            finally:
                redis.stop()
                pg.cleanup()
            base = args.celery_workers[0]
            for n in args.celery_workers[1:]:
                print(f"speed-up {base} -> {n} celery workers: {times[base] / times[n]:.2f}x")
    sharing(args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
