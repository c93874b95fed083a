"""Wall time of a population study (``aeroguide reproduce --subjects N``): every arm of the
reproduction (2 laws × 3 speeds, 160 s runs at dt = 1.25 ms, realistic sensing, estimation,
tracking and reactive subjects in the compiled loop) for N subjects.

Run from the repository root (not a pytest test)::

    python benchmarks/bench_population.py                  # N = 1000 (target: < 60 s)
    python benchmarks/bench_population.py --subjects 100   # a quicker measurement
    python benchmarks/bench_population.py --json out.json

Reported: the warm wall time and CPU time (all threads of the process: the measure that
holds on a shared machine) of :func:`aeroguide.experiments.population.run_population` (the
compile cache is loaded by a 1-subject warm-up first), the time per subject-run (one law at
one speed for one subject) and per subject, the part spent in the compiled loop (the rest is
per-run Python: packing, noise, the convergence test), the cost of a run of the paper's
18-run reproduction in the same sitting (the reference for scaling to other machines and
loads: ``bench_reproduce.py``), the peak memory, the load average, and whether the
target of 1,000 subjects in under a minute is met (extrapolated linearly from N when N <
1000, and said so).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import time

from machine import machine_line

TARGET_S = 60.0
TARGET_SUBJECTS = 1000


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--subjects", type=int, default=TARGET_SUBJECTS)
    ap.add_argument("--json", metavar="PATH", help="also write the numbers as JSON")
    args = ap.parse_args()

    import numba

    from aeroguide.experiments.population import run_population
    from aeroguide.experiments.reproduce import ReproduceConfig, run_reproduction
    from aeroguide.sim import realistic_kernel as RK

    cfg = ReproduceConfig()
    t0 = time.perf_counter()
    run_population(cfg.with_updates({"duration": 2.0, "window": 1.0}), 1)
    warmup = time.perf_counter() - t0
    compiled, spent, spent_cpu = RK.run_realistic, [0.0], [0.0]

    def timed(*a):  # the compiled loop's share of the wall time (sim.realistic calls RK.…)
        t, c = time.perf_counter(), time.process_time()
        compiled(*a)
        spent[0] += time.perf_counter() - t
        spent_cpu[0] += time.process_time() - c

    RK.run_realistic = timed
    load0 = os.getloadavg()[0]
    t0, c0 = time.perf_counter(), time.process_time()
    pop = run_population(cfg, args.subjects)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    RK.run_realistic = compiled
    kernel = spent[0]
    t0 = time.perf_counter()
    ref = run_reproduction(cfg)  # the paper's 18 runs, same sitting: the cost of a run
    ref_per_run = (time.perf_counter() - t0) / len(ref.runs)
    n_runs = len(pop.runs)
    per_run = wall / n_runs
    at_target = wall * TARGET_SUBJECTS / args.subjects
    measured = args.subjects >= TARGET_SUBJECTS
    out = {
        "subjects": args.subjects,
        "runs": n_runs,
        "run_duration_s": cfg.duration,
        "dt_s": cfg.dt,
        "wall_s": wall,
        "per_subject_run_ms": 1e3 * per_run,
        "per_subject_s": wall / args.subjects,
        "reproduction_per_run_ms": 1e3 * ref_per_run,
        "compiled_loop_s": kernel,
        "python_s": wall - kernel,
        "cpu_s": cpu,
        "cpu_per_subject_run_ms": 1e3 * cpu / n_runs,
        "compiled_loop_cpu_s": spent_cpu[0],
        "threads": numba.get_num_threads(),
        "chunk_subjects": pop.chunk,
        "warmup_s": warmup,
        "wall_for_1000_s": at_target,
        "wall_for_1000_extrapolated": not measured,
        "target_s": TARGET_S,
        "meets_target": at_target < TARGET_S,
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "load_average_1min": [load0, os.getloadavg()[0]],
        "machine": machine_line(f"numba {numba.__version__}"),
    }
    print(out["machine"])
    print(
        f"{args.subjects} subjects × {n_runs // args.subjects} arms = {n_runs} runs of "
        f"{cfg.duration:g} s at dt = {cfg.dt:g} s, {out['threads']} threads: {wall:.1f} s "
        f"({1e3 * per_run:.1f} ms per subject-run; compiled loop {kernel:.1f} s, Python "
        f"{wall - kernel:.1f} s); CPU {cpu:.1f} s ({1e3 * cpu / n_runs:.1f} ms per subject-run, "
        f"compiled loop {spent_cpu[0]:.1f} s); peak RSS {out['peak_rss_mb']:.0f} MB; "
        f"load {load0:.1f} → {os.getloadavg()[0]:.1f}"
    )
    print(
        f"the paper's reproduction in the same sitting: {1e3 * ref_per_run:.1f} ms per run "
        f"(population / reproduction: {per_run / ref_per_run:.2f})"
    )
    how = "measured" if measured else "extrapolated linearly"
    verdict = "met" if at_target < TARGET_S else "MISSED"
    print(
        f"{TARGET_SUBJECTS} subjects: {at_target:.0f} s ({how}); target < {TARGET_S:g} s: {verdict}"
    )
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=2)


if __name__ == "__main__":
    main()
