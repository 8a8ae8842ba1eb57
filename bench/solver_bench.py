"""Solver benchmark: the reference case and its cost against track length.

Reference: manchester-coach on zhai-2004, 200 sleepers (120 m), 120 km/h, 1.6 s,
time step 2.5e-4 s (6,400 steps), static-equilibrium start. Prints steps per wall second,
solve_wall_s and peak memory; then 240 m and 480 m, a random irregularity's cost, and the
overhead of one call into the compiled kernel.
Run: ``make bench`` or ``.venv/bin/python bench/solver_bench.py [--memory]``.
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import subprocess
import sys
import time

REFERENCE = {
    "vehicle": "manchester-coach",
    "track": "zhai-2004",
    "track_length_m": 120.0,
    "speed_kmh": 120.0,
    "duration_s": 1.6,
    "time_step_s": 2.5e-4,
    "initial_state": "static_equilibrium",
}


def case(length_m: float, **extra) -> dict:
    return {**REFERENCE, "track_length_m": length_m, **extra}


def run_one(scenario: dict, repeats: int = 3) -> dict:
    from trackvib import simulate

    best = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = simulate(scenario)
        wall = time.perf_counter() - t0
        r = result.run
        if best is None or r["solve_wall_s"] < best["solve_wall_s"]:
            best = {**r, "total_wall_s": wall}
    return best


def kernel_call_overhead_us(calls: int = 2000) -> float:
    """Wall time of one zero-step kernel call on the 120 m reference model, us (best of 5):
    what crossing from Python into the compiled loop costs per chunk."""
    from trackvib.solver.integration import envelopes, kernel_inputs, outputs
    from trackvib.solver.kernel import integrate_steps
    from trackvib.solver.model import build_model
    from trackvib.solver.resolve import resolve
    from trackvib.solver.scenario import load_scenario
    from trackvib.solver.simulate import build_excitation
    from trackvib.solver.start import initial_state

    res = resolve(load_scenario(case(120.0)))
    model = build_model(res, build_excitation(res))
    ki = kernel_inputs(model)
    groups = (ki.nm, ki.newton, ki.track, ki.compliance, ki.vehicle, ki.contacts, ki.voids)
    args = (*groups, ki.support, initial_state(model), outputs(model), envelopes(model))
    args = (*args, ki.active)
    best = float("inf")
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(calls):
            integrate_steps(0, 0, *args)
        best = min(best, (time.perf_counter() - t0) / calls)
    return best * 1e6


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def memory_case() -> None:
    """10 s on 600 m of track (run in a child process so its peak memory is its own)."""
    from trackvib import simulate

    scenario = case(600.0, duration_s=10.0, speed_kmh=120.0)
    t0 = time.perf_counter()
    result = simulate(scenario)
    print(
        f"  600 m, 10 s ({result.run['steps']} steps): solve {result.run['solve_wall_s']:.2f} s, "
        f"total {time.perf_counter() - t0:.2f} s, peak memory {peak_rss_mb():.0f} MB"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--memory-child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.memory_child:
        memory_case()
        return
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    )
    from trackvib import simulate

    simulate(case(30.0, duration_s=0.01))  # compile / load the numba cache
    print("reference case (manchester-coach, zhai-2004, 120 km/h, 1.6 s, dt 2.5e-4 s):")
    base = None
    for length in (120.0, 240.0, 480.0):
        r = run_one(case(length))
        base = base or r
        print(
            f"  {length:5.0f} m: {r['dofs']:6d} DOFs, {r['steps']} steps, "
            f"solve {r['solve_wall_s']:.3f} s "
            f"= {r['steps_per_second']:,.0f} steps/s (setup {r['setup_wall_s']:.3f} s, "
            f"total {r['total_wall_s']:.3f} s), Newton iterations max "
            f"{r['newton_iterations_max']}, mean {r['newton_iterations_mean']:.2f}"
        )
    r = run_one(case(120.0, irregularity={"spectrum": "german-low", "seed": 1}))
    print(
        f"  120 m with german-low irregularity: solve {r['solve_wall_s']:.3f} s "
        f"({r['solve_wall_s'] / base['solve_wall_s'] - 1:+.0%} against smooth), "
        f"Newton mean {r['newton_iterations_mean']:.2f} "
        f"(smooth {base['newton_iterations_mean']:.2f})"
    )
    print(f"  kernel call overhead (zero steps): {kernel_call_overhead_us():.1f} us")
    print(f"  peak memory of this process: {peak_rss_mb():.0f} MB")
    subprocess.run([sys.executable, __file__, "--memory-child"], check=True)


if __name__ == "__main__":
    main()
