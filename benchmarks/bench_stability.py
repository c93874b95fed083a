"""A 100 × 100 stability map with realism (``aeroguide stability --realistic``), timed.

Run from the repository root (not a pytest test)::

    python benchmarks/bench_stability.py

Map: b_A (2–200 kg/s, log) × the force sensor's latency (1.25–125 ms, 100 values in steps of
one physics step) under the default realism (Savitzky–Golay
estimator, tracking, 100 Hz control) for Γ: 10,000 node loops, one vectorised call per latency
(each latency is its own delay structure). Simulation: the 10 × 10 sub-grid
(``sim_points=10``), 100 realistic runs of 20 s. Reports the wall time of the linear pass, its
cost per point against the cost of one realistic run measured in the same process (the ratio
is what the linear model saves), the agreement of the simulated verdicts with the exact ones,
and writes the figure ``benchmarks/stability_map.png`` and ``benchmarks/stability_results.md``.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from machine import machine_line

HERE = Path(__file__).parent


def main() -> None:
    from aeroguide import Scenario
    from aeroguide.experiments.stability_map import stability_map
    from aeroguide.plots.stability_map import plot_stability_map
    from aeroguide.realism.settings import RealismSettings

    base = Scenario().with_updates(
        {"sim.dt": 0.00125, "sim.control_dt": 0.01, "sim.duration": 20.0}
    )
    axes = {
        "robot.b_a": np.geomspace(2.0, 200.0, 100).tolist(),
        "realism.sensing.force.latency": (0.00125 * np.arange(1, 101)).tolist(),
    }
    warm = {"robot.b_a": [10.0, 20.0], "human.b_h": [30.0]}  # numba compilation, caches
    stability_map(base, warm, RealismSettings(), sim_points=1)
    t0 = time.perf_counter()
    m = stability_map(base, axes, RealismSettings(), sim_points=10)
    wall = time.perf_counter() - t0
    s = m.summary()[m.laws[0]]
    per_lin = m.wall_linear_s / 10_000
    per_sim = m.wall_sim_s / m.sim_runs
    fig = plot_stability_map(m)
    fig.savefig(HERE / "stability_map.png", dpi=110)
    lines = [
        "# Stability map benchmark (benchmarks/bench_stability.py)",
        "",
        machine_line(),
        "",
        "100 b_A × 100 force latencies, default realism, Γ, node model (10,000 points):",
        "",
        f"- linear pass (exact verdict, τ, settling, paper's bound): {m.wall_linear_s:.2f} s, "
        f"{per_lin * 1e3:.2f} ms per point",
        f"- simulation of the 10 × 10 sub-grid: {m.sim_runs} realistic runs of "
        f"{base.sim.duration:g} s in {m.wall_sim_s:.1f} s, {per_sim * 1e3:.0f} ms per run",
        f"- one exact point costs 1/{per_sim / per_lin:.0f} of one simulated run",
        f"- total {wall:.1f} s; exactly stable {s['exact_stable']} / 10,000; simulated "
        f"{s['simulated']}: {s['sim_oscillating']} oscillate, {s['sim_diverged']} diverge, "
        f"{s['sim_disagrees']} disagree with the exact verdict",
        "",
        "![map](stability_map.png)",
    ]
    (HERE / "stability_results.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
