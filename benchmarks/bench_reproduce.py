"""Wall time of the whole 18-run reproduction (``aeroguide reproduce``), sensors, estimators,
admittance filter, tracking and subjects inside the compiled loop.

Run from the repository root (not a pytest test)::

    python benchmarks/bench_reproduce.py            # best of 5 warm runs, 1 and all threads
    python benchmarks/bench_reproduce.py --json out.json
    python benchmarks/bench_reproduce.py --cold 3    # also 3 cold compilations

``--cold N``: N times, in a fresh process with an empty ``NUMBA_CACHE_DIR`` (the in-tree
cache is left alone), the first call of ``run_reproduction`` (everything it needs compiled),
wall and CPU seconds; min and median reported (targets: no slower than 14 s, the first-run
compilation before the one-controller change (#9), and ≤ 10 s (#12)).
``--cold-cli N``: N times the whole command ``aeroguide reproduce --out TMP`` (imports,
compilation, the 18 runs, the sensitivity variants, the figures and the animation; add
``--no-sensitivity --no-animation`` with ``--cli-args``) in a fresh process with an empty
``NUMBA_CACHE_DIR``, then once more with the cache it filled (warm); wall seconds and the CPU
seconds of the process and every child it waited for (``getrusage``: the compile-ahead
child of :mod:`aeroguide.runtime.compile_ahead` included), with the load average.
``benchmarks/compile_profile.py`` lists the compiled functions and their seconds.

Reported: the first call in the process (numba cache load, or compilation when the cache is
empty), the best of ``--repeat`` warm calls of :func:`aeroguide.experiments.reproduce.
run_reproduction` with all numba threads and with one thread, the default sensitivity variants
(6 × 18 runs) and writing the outputs (figures, GIF, report). Target: the 18 runs in < 10 s on
2 cores once compiled.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time

from machine import best

TARGET_S = 10.0
COLD_TARGET_S = 14.0
COLD_GOAL_S = 10.0  # issue #12

_COLD = (
    "from aeroguide.experiments.reproduce import ReproduceConfig, run_reproduction;"
    "run_reproduction(ReproduceConfig())"
)


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _timed(cmd: list[str], env: dict) -> tuple[float, float]:
    """(wall, CPU) seconds of ``cmd`` and the children it waited for."""
    c0, t0 = _children_cpu(), time.perf_counter()
    subprocess.run(cmd, env=env, check=True, capture_output=True)
    return time.perf_counter() - t0, _children_cpu() - c0


def cold_first_call() -> tuple[float, float]:
    """(wall, CPU) seconds of import + first ``run_reproduction`` in a new process with an
    empty numba cache (CPU: the process and its children)."""
    with tempfile.TemporaryDirectory() as d:
        return _timed([sys.executable, "-c", _COLD], {**os.environ, "NUMBA_CACHE_DIR": d})


def cold_cli(extra: list[str]) -> dict:
    """Wall and CPU seconds of ``aeroguide reproduce`` with an empty numba cache, then warm
    (the cache it filled), each with the 1-minute load average at its end."""
    cli = [sys.executable, "-c", "from aeroguide.cli import app; app()", "reproduce", *extra]
    with tempfile.TemporaryDirectory() as d:
        env = {**os.environ, "NUMBA_CACHE_DIR": os.path.join(d, "cache")}
        out = {}
        for case in ("cold", "warm"):
            wall, cpu = _timed([*cli, "--out", os.path.join(d, case)], env)
            out[case] = {"wall_s": wall, "cpu_s": cpu, "load": os.getloadavg()[0]}
    return out


def _print_cold(cold: list[tuple[float, float]]) -> None:
    w = [c[0] for c in cold]
    c = [c[1] for c in cold]
    print(
        f"cold first call (empty NUMBA_CACHE_DIR, {len(cold)}×): wall min "
        f"{min(w):.1f} s median {statistics.median(w):.1f} s, CPU min {min(c):.1f} s "
        f"median {statistics.median(c):.1f} s; target ≤ {COLD_TARGET_S:g} s: "
        f"{'met' if min(w) <= COLD_TARGET_S else 'MISSED'}, ≤ {COLD_GOAL_S:g} s: "
        f"{'met' if min(w) <= COLD_GOAL_S else 'MISSED'} (load {os.getloadavg()[0]:.1f})"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--json", metavar="PATH", help="also write the numbers as JSON")
    ap.add_argument("--cold", type=int, default=0, metavar="N", help="N cold compilations")
    ap.add_argument(
        "--cold-cli",
        type=int,
        default=0,
        metavar="N",
        help="N cold + warm runs of the whole `aeroguide reproduce` command",
    )
    ap.add_argument("--cli-args", default="", help="extra arguments of --cold-cli's command")
    ap.add_argument("--cold-only", action="store_true", help="skip the warm in-process runs")
    args = ap.parse_args()
    cold = [cold_first_call() for _ in range(args.cold)]
    cli = [cold_cli(args.cli_args.split()) for _ in range(args.cold_cli)]
    for c in cli:
        print(
            f"aeroguide reproduce {args.cli_args}: empty cache {c['cold']['wall_s']:.1f} s wall, "
            f"{c['cold']['cpu_s']:.1f} s CPU (load {c['cold']['load']:.1f}); warm "
            f"{c['warm']['wall_s']:.1f} s wall, {c['warm']['cpu_s']:.1f} s CPU "
            f"(load {c['warm']['load']:.1f})"
        )
    if cold:
        _print_cold(cold)
    if args.cold_only:
        if args.json:
            with open(args.json, "w") as f:
                cold_s = {"cold_wall_s": [c[0] for c in cold], "cold_cpu_s": [c[1] for c in cold]}
                json.dump({**cold_s, "cli": cli}, f, indent=2)
        return

    import numba

    from aeroguide.experiments.report import run_sensitivity, write_outputs
    from aeroguide.experiments.reproduce import ReproduceConfig, build_runs, run_reproduction

    cfg = ReproduceConfig()
    n_runs = len(build_runs(cfg)[1])
    steps = n_runs * round(cfg.duration / cfg.dt)
    t0 = time.perf_counter()
    rep = run_reproduction(cfg)
    first = time.perf_counter() - t0
    threads = numba.get_num_threads()
    warm = best(lambda: run_reproduction(cfg), args.repeat)
    numba.set_num_threads(1)
    warm_1 = best(lambda: run_reproduction(cfg), args.repeat)
    numba.set_num_threads(threads)
    t0 = time.perf_counter()
    sens = run_sensitivity(cfg)
    t_sens = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        write_outputs(rep, os.path.join(d, "out"), sens)
        t_write = time.perf_counter() - t0
    out = {
        "runs": n_runs,
        "physics_steps": steps,
        "first_call_s": first,
        "warm_s": warm,
        "warm_threads": threads,
        "warm_1_thread_s": warm_1,
        "steps_per_s": steps / warm,
        "sensitivity_s": t_sens,
        "write_outputs_s": t_write,
        "target_s": TARGET_S,
        "meets_target": warm < TARGET_S,
        "warm_target_s": 1.0,
        "cold_wall_s": [c[0] for c in cold],
        "cold_cpu_s": [c[1] for c in cold],
        "cli": cli,
        "cold_target_s": COLD_TARGET_S,
        "cold_goal_s": COLD_GOAL_S,
        "load_average_1min": os.getloadavg()[0],
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "numba": numba.__version__,
    }
    print(f"{n_runs} runs × {cfg.duration:g} s at dt = {cfg.dt:g} s ({steps:,} physics steps)")
    print(f"first call (cache load or compile): {first:.2f} s")
    verdict = "met" if warm < TARGET_S else "MISSED"
    print(
        f"warm, {threads} threads: {warm:.3f} s ({steps / warm:,.0f} steps/s); "
        f"1 thread: {warm_1:.3f} s; target < {TARGET_S:g} s: {verdict}"
    )
    print(
        f"sensitivity variants (6 × {n_runs} runs): {t_sens:.2f} s; "
        f"writing outputs: {t_write:.2f} s"
    )
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=2)


if __name__ == "__main__":
    main()
