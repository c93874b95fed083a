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
    "import time; t0 = time.perf_counter(); c0 = time.process_time();"
    "from aeroguide.experiments.reproduce import ReproduceConfig, run_reproduction;"
    "run_reproduction(ReproduceConfig());"
    "print(time.perf_counter() - t0, time.process_time() - c0)"
)


def cold_first_call() -> tuple[float, float]:
    """(wall, CPU) seconds of import + first ``run_reproduction`` in a new process with an
    empty numba cache."""
    with tempfile.TemporaryDirectory() as d:
        env = {**os.environ, "NUMBA_CACHE_DIR": d}
        out = subprocess.run([sys.executable, "-c", _COLD], env=env, check=True,
                             capture_output=True, text=True).stdout  # fmt: skip
    wall, cpu = (float(x) for x in out.split()[-2:])
    return wall, cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--json", metavar="PATH", help="also write the numbers as JSON")
    ap.add_argument("--cold", type=int, default=0, metavar="N", help="N cold compilations")
    args = ap.parse_args()
    cold = [cold_first_call() for _ in range(args.cold)]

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
    if cold:
        w = [c[0] for c in cold]
        c = [c[1] for c in cold]
        print(
            f"cold first call (empty NUMBA_CACHE_DIR, {len(cold)}×): wall min "
            f"{min(w):.1f} s median {statistics.median(w):.1f} s, CPU min {min(c):.1f} s "
            f"median {statistics.median(c):.1f} s; target ≤ {COLD_TARGET_S:g} s: "
            f"{'met' if min(w) <= COLD_TARGET_S else 'MISSED'}, ≤ {COLD_GOAL_S:g} s: "
            f"{'met' if min(w) <= COLD_GOAL_S else 'MISSED'} (load {os.getloadavg()[0]:.1f})"
        )
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=2)


if __name__ == "__main__":
    main()
