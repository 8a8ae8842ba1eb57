"""Command line: ``trackvib simulate``, ``trackvib presets`` and the service commands."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

# The solver (numpy, scipy, numba, pydantic) is imported inside the commands that need it, so
# that `--help` and the service commands do not pay for it.

EXIT_SOLVER_FAILED = 1
EXIT_INVALID_SCENARIO = 2


def _has_non_finite(obj: object) -> bool:
    """True if a float in the plain-JSON data ``obj`` is NaN or infinite (or may be: a list
    whose float sum overflows counts as one, which only costs the slow encoder)."""
    if isinstance(obj, float):
        return not math.isfinite(obj)
    if isinstance(obj, dict):
        return any(_has_non_finite(v) for v in obj.values())
    if isinstance(obj, list):
        try:  # a list of floats: one C-speed sum, non-finite if any entry is
            return not math.isfinite(sum(obj, 0.0))
        except TypeError:  # None, strings or nested lists in it
            return any(_has_non_finite(v) for v in obj)
    return False


def result_json(data: dict, compact: bool) -> bytes:
    """The result as JSON bytes: with orjson (2.2 MB in about 10 ms instead of 110), indented
    by 2 unless ``compact``. Data holding a non-finite float goes through ``json.dumps``
    instead (indent 1), which writes it as NaN / Infinity as before, where orjson would write
    null: the content read back is the same either way."""
    if _has_non_finite(data):
        return json.dumps(data, indent=None if compact else 1).encode()
    import orjson

    return orjson.dumps(data, option=0 if compact else orjson.OPT_INDENT_2)


def _cmd_simulate(args: argparse.Namespace) -> int:
    from .solver import ScenarioError, SolverError, load_scenario, simulate

    def progress(fraction: float) -> None:
        if args.progress:
            print(f"\r{fraction:6.1%}", end="", file=sys.stderr, flush=True)

    try:
        result = simulate(load_scenario(Path(args.scenario)), progress=progress)
    except ScenarioError as exc:
        print(exc, file=sys.stderr)
        return EXIT_INVALID_SCENARIO
    except SolverError as exc:
        print(f"solver failed: {exc}", file=sys.stderr)
        return EXIT_SOLVER_FAILED
    if args.progress:
        print(file=sys.stderr)
    text = result_json(result.to_dict(), args.compact)
    if args.out:
        Path(args.out).write_bytes(text)
        s = result.summary
        print(
            f"wrote {args.out}: peak wheel-rail force {s['max_wheel_rail_force_kN']} kN, "
            f"max rail deflection {s['max_rail_deflection_mm']} mm",
            file=sys.stderr,
        )
    else:
        sys.stdout.flush()
        sys.stdout.buffer.write(text + b"\n")
    args.exit_now = True  # the result is written: nothing left to tear down (see ``run``)
    return 0


def _cmd_validate(args: argparse.Namespace) -> int:
    from .solver import ScenarioError, estimate_cost, load_scenario
    from .solver.resolve import resolve

    try:
        cost = estimate_cost(resolve(load_scenario(Path(args.scenario))))
    except ScenarioError as exc:
        print(exc, file=sys.stderr)
        return EXIT_INVALID_SCENARIO
    print(json.dumps({"valid": True, "cost": cost.to_dict()}))
    return 0


def _cmd_presets(args: argparse.Namespace) -> int:
    from .solver import list_presets

    print(json.dumps(list_presets(), indent=1))
    return 0


def _cmd_warmup(args: argparse.Namespace) -> int:
    from .solver.warmup import warm_up

    seconds = warm_up()
    print(f"numba kernels compiled or loaded from the on-disk cache in {seconds:.1f} s")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="trackvib", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("simulate", help="run a scenario JSON file")
    p.add_argument("scenario", help="scenario JSON file")
    p.add_argument("--out", help="result JSON file (default: standard output)")
    p.add_argument("--progress", action="store_true", help="show progress on standard error")
    p.add_argument("--compact", action="store_true", help="no indentation in the JSON")
    p.set_defaults(func=_cmd_simulate)
    p = sub.add_parser("validate", help="check a scenario and print its cost estimate")
    p.add_argument("scenario")
    p.set_defaults(func=_cmd_validate)
    p = sub.add_parser("presets", help="list vehicle and track presets with their parameters")
    p.set_defaults(func=_cmd_presets)
    p = sub.add_parser(
        "warmup", help="compile the numba kernels into their on-disk cache (run at install)"
    )
    p.set_defaults(func=_cmd_warmup)
    try:
        from .service.cli import add_service_commands
    except ImportError:  # the service layer is optional for solver-only use
        pass
    else:
        add_service_commands(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.func(args)


def run() -> None:
    """The console script: ``main`` on ``sys.argv``, then exit with its code. After
    ``simulate`` has written its result the process ends with ``os._exit`` once standard
    output and error are flushed: the interpreter's teardown of the solver's modules and
    arrays (0.3-0.85 s, issue 24) is skipped, the exit code kept. Commands that hold open
    resources (the service's) end the ordinary way."""
    args = build_parser().parse_args()
    code = args.func(args)
    if getattr(args, "exit_now", False):
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    sys.exit(code)


if __name__ == "__main__":
    run()
