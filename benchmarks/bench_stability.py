"""Stability maps with realism (``aeroguide stability --realistic``), timed.

Run from the repository root (not a pytest test)::

    python benchmarks/bench_stability.py

Map 1, 100 × 100: b_H (10–60 kg/s) × b_A (2–200 kg/s, log) for Γ under the default realism
(Savitzky–Golay estimator, tracking, 100 Hz control): 10,000 node loops of one delay structure,
one vectorised call. Map 2, 100 × 20: b_A × the force sensor's latency (1.25–120 ms): every
latency is its own delay structure (one call each), the plant is recomputed per call. Each map
simulates its 10 × 10 sub-grid (``sim_points=10``, realistic runs of 20 s). Reports the wall
time of the linear pass, its cost per point against the cost of one realistic run measured in
the same process (the ratio is what the linear model saves), the agreement of the simulated
verdicts with the exact ones, and writes the figures ``benchmarks/stability_map.png`` (map 1),
``benchmarks/stability_map_latency.png`` (map 2) and ``benchmarks/stability_results.md``.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from machine import machine_line

HERE = Path(__file__).parent
FIGS = {
    "b_H × b_A (one delay structure)": "stability_map.png",
    "b_A × force latency (20 delay structures)": "stability_map_latency.png",
}


def main() -> None:
    from aeroguide import Scenario
    from aeroguide.experiments.stability_map import stability_map
    from aeroguide.plots.stability_map import plot_stability_map
    from aeroguide.realism.settings import RealismSettings

    base = Scenario().with_updates(
        {"sim.dt": 0.00125, "sim.control_dt": 0.01, "sim.duration": 20.0}
    )
    warm = {"robot.b_a": [10.0, 20.0], "human.b_h": [30.0]}  # numba compilation, caches
    stability_map(base, warm, RealismSettings(), sim_points=1)
    maps = {
        "b_H × b_A (one delay structure)": {
            "human.b_h": np.linspace(10.0, 60.0, 100).tolist(),
            "robot.b_a": np.geomspace(2.0, 200.0, 100).tolist(),
        },
        "b_A × force latency (20 delay structures)": {
            "robot.b_a": np.geomspace(2.0, 200.0, 100).tolist(),
            "realism.sensing.force.latency": (0.00125 * np.arange(1, 100, 5)).tolist(),
        },
    }
    body = []
    for name, axes in maps.items():
        t0 = time.perf_counter()
        m = stability_map(base, axes, RealismSettings(), sim_points=10)
        wall = time.perf_counter() - t0
        s = m.summary()[m.laws[0]]
        n = s["points"]
        per_lin, per_sim = m.wall_linear_s / n, m.wall_sim_s / m.sim_runs
        body += [
            f"{name}, {n} points:",
            "",
            f"- linear pass (exact verdict, τ, settling, paper's bound): {m.wall_linear_s:.2f} s,"
            f" {per_lin * 1e3:.2f} ms per point",
            f"- simulation of the 10 × 10 sub-grid: {m.sim_runs} realistic runs of "
            f"{base.sim.duration:g} s in {m.wall_sim_s:.1f} s, {per_sim * 1e3:.0f} ms per run",
            f"- one exact point costs 1/{per_sim / per_lin:.0f} of one simulated run",
            f"- total {wall:.1f} s; exactly stable {s['exact_stable']} / {n}; simulated "
            f"{s['simulated']}: {s['sim_oscillating']} oscillate, {s['sim_diverged']} diverge, "
            f"{s['sim_disagrees']} disagree with the exact verdict",
            f"![{name}]({FIGS[name]})",
            "",
        ]
        plot_stability_map(m).savefig(HERE / FIGS[name], dpi=110)
    lines = [
        "# Stability map benchmark (benchmarks/bench_stability.py)",
        "",
        machine_line(),
        "",
        "Default realism, Γ, node model.",
        "",
        *body,
    ]
    (HERE / "stability_results.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
