"""The Dask engine on this machine: speed-up of 2 workers over 1, and the overhead per chunk.

Run from the repository root (not a test)::

    python benchmarks/bench_dask.py [--subjects 8] [--members 20000]

1. A population study (``reproduce --subjects N`` of :mod:`aeroguide.experiments.population`,
   160 s runs) on a LocalCluster of 1 and of 2 worker processes, one subject per chunk, after
   the workers' warm-up (the cluster start and the warm-up are timed apart).
2. A sweep of ``--members`` scenarios (10 s each) locally (one batch on the numba threads) and
   on 1 and 2 workers in chunks of 1,000.
3. The overhead per chunk: ``map_chunks`` of a function that does nothing, 200 chunks.

Every Dask result is checked equal to the local one. Prints a Markdown table
(``docs/scaling.md`` quotes it).
"""

from __future__ import annotations

import argparse
import time


def _noop(items):
    return list(items)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--subjects", type=int, default=8)
    ap.add_argument("--members", type=int, default=20_000)
    args = ap.parse_args()

    import numpy as np
    from distributed import Client, LocalCluster

    from aeroguide import Scenario
    from aeroguide.experiments.engine import Engine, map_chunks
    from aeroguide.experiments.population import _warm, run_population
    from aeroguide.experiments.population_report import results_csv
    from aeroguide.experiments.reproduce import ReproduceConfig
    from aeroguide.experiments.sweep import run_sweep

    cfg = ReproduceConfig()
    n = args.subjects
    side = int(np.sqrt(args.members / 2))
    axes = {
        "human.b_h": np.linspace(10.0, 60.0, side).tolist(),
        "robot.b_a": np.linspace(2.0, 30.0, args.members // (2 * side)).tolist(),
        "controller.law": ["gamma", "gamma_h"],
    }
    base = Scenario().with_updates({"sim.duration": 10.0})
    _warm()
    run_sweep(base, {"human.b_h": [20.0]})
    t0 = time.perf_counter()
    local_pop = run_population(cfg, n)
    t_local_pop = time.perf_counter() - t0
    t0 = time.perf_counter()
    local_sw = run_sweep(base, axes, allow_unstable=True)
    t_local_sw = time.perf_counter() - t0
    rows = [("local (this process, numba threads)", t_local_pop, t_local_sw, "–", "–")]
    overhead = {}
    for w in (1, 2):
        t0 = time.perf_counter()
        with LocalCluster(
            n_workers=w, threads_per_worker=1, processes=True, dashboard_address=None,
            host="127.0.0.1",
        ) as cluster, Client(cluster) as client:  # fmt: skip
            start = time.perf_counter() - t0
            eng = Engine(name="dask", scheduler=cluster.scheduler_address, chunk=1)
            t0 = time.perf_counter()
            client.run(_warm)
            warm = time.perf_counter() - t0
            t0 = time.perf_counter()
            pop = run_population(cfg, n, engine=eng)
            t_pop = time.perf_counter() - t0
            assert results_csv(pop.runs) == results_csv(local_pop.runs)
            t0 = time.perf_counter()
            sw = run_sweep(base, axes, allow_unstable=True, engine=eng.model_copy(
                update={"chunk": 1000}))  # fmt: skip
            t_sw = time.perf_counter() - t0
            assert sw.to_csv() == local_sw.to_csv()
            t0 = time.perf_counter()
            map_chunks(_noop, range(200), eng)
            overhead[w] = (time.perf_counter() - t0) / 200
        rows.append((f"dask, {w} worker(s)", t_pop, t_sw, f"{start:.1f}", f"{warm:.1f}"))
    runs = n * len(cfg.speeds) * 2
    print(f"population: {n} subjects ({runs} runs of {cfg.duration:g} s), one per chunk; "
          f"sweep: {len(local_sw)} members of 10 s, chunks of 1,000\n")  # fmt: skip
    print("| engine | population [s] | sweep [s] | cluster start [s] | warm-up [s] |")
    print("|---|---:|---:|---:|---:|")
    for name, a, b, c, d in rows:
        print(f"| {name} | {a:.2f} | {b:.2f} | {c} | {d} |")
    print(f"\nspeed-up of 2 workers over 1: population {rows[1][1] / rows[2][1]:.2f}×, "
          f"sweep {rows[1][2] / rows[2][2]:.2f}×")  # fmt: skip
    print(", ".join(f"overhead per chunk ({w} worker(s)): {1e3 * o:.1f} ms"
                    for w, o in overhead.items()))  # fmt: skip
    print("every Dask result equal to the local one: yes")


if __name__ == "__main__":
    main()
