"""Stability maps with realism (``aeroguide stability --realistic``), timed.

Run from the repository root (not a pytest test)::

    python benchmarks/bench_stability.py

Map 1, 100 × 100: b_H (10–60 kg/s) × b_A (2–200 kg/s, log) for Γ under the default realism
(Savitzky–Golay estimator, tracking, 100 Hz control): 10,000 node loops of one delay structure,
one vectorised call. Map 2, 100 × 20: b_A × the force sensor's latency (1.25–120 ms): every
latency is its own delay structure (one call each). Each map simulates its 10 × 10 sub-grid
(``sim_points=10``, realistic runs of 20 s, one batch).

**Before/after in the same run.** The linear pass of 1,000 points of map 1 (10 b_H × 100 b_A)
is timed twice: with the current algorithms and with the previous ones switched back in
(:func:`scipy.linalg.expm` matrix by matrix, the eigenvectors of the whole quotient instead of
the in-plane/lateral split, :func:`aeroguide.analysis.stability.is_stable` point by point);
the verdicts of the two must be identical. The ratio of the two per-point costs, and the
previous cost extrapolated to the 10,000 points (it is linear in the points: every part loops
or stacks per point), are reported next to the measured map. Writes the figures
``benchmarks/stability_map.png`` (map 1), ``benchmarks/stability_map_latency.png`` (map 2) and
``benchmarks/stability_results.md``.
"""

from __future__ import annotations

import contextlib
import os
import time
from pathlib import Path

import numpy as np
from machine import machine_line

HERE = Path(__file__).parent
FIGS = {
    "b_H × b_A (one delay structure)": "stability_map.png",
    "b_A × force latency (20 delay structures)": "stability_map_latency.png",
}


@contextlib.contextmanager
def previous_algorithms():
    """The linear pass as it was before the vectorisation (module notes)."""
    import scipy.linalg

    from aeroguide.analysis import linear_loop, node_loop
    from aeroguide.analysis.stability import is_stable
    from aeroguide.experiments import stability_map as sm

    def no_split(M, axes, t, direction):
        m, n = M.shape[0], M.shape[1] - 1
        return np.zeros((m, n), complex), np.zeros((m, n)), np.zeros(m, bool)

    saved = node_loop.expm_stack, linear_loop._split, sm.paper_stable
    node_loop.expm_stack = scipy.linalg.expm
    linear_loop._split = no_split
    sm.paper_stable = lambda sc: np.array([is_stable(s) for s in sc], dtype=bool)
    try:
        yield
    finally:
        node_loop.expm_stack, linear_loop._split, sm.paper_stable = saved


def main() -> None:
    from aeroguide import Scenario
    from aeroguide.experiments.stability_map import stability_map
    from aeroguide.plots.stability_map import plot_stability_map
    from aeroguide.realism.settings import RealismSettings

    base = Scenario().with_updates(
        {"sim.dt": 0.00125, "sim.control_dt": 0.01, "sim.duration": 20.0}
    )
    rs = RealismSettings()
    warm = {"robot.b_a": [10.0, 20.0], "human.b_h": [30.0]}  # numba compilation, caches
    stability_map(base, warm, rs, sim_points=1)
    b_h, b_a = np.linspace(10.0, 60.0, 100).tolist(), np.geomspace(2.0, 200.0, 100).tolist()
    sub = {"human.b_h": b_h[::10], "robot.b_a": b_a}  # 1,000 points: seconds = ms per point
    now = stability_map(base, sub, rs, sim_points=0)
    with previous_algorithms():
        old = stability_map(base, sub, rs, sim_points=0)
    law = now.laws[0]
    same = bool(
        (now.exact_stable[law] == old.exact_stable[law]).all()
        and (now.paper_stable[law] == old.paper_stable[law]).all()
        and np.allclose(now.spectral[law], old.spectral[law], rtol=1e-9)
        and np.allclose(now.time_constant_s[law], old.time_constant_s[law], rtol=1e-6)
    )
    ratio = old.wall_linear_s / now.wall_linear_s
    maps = {
        "b_H × b_A (one delay structure)": {"human.b_h": b_h, "robot.b_a": b_a},
        "b_A × force latency (20 delay structures)": {
            "robot.b_a": b_a,
            "realism.sensing.force.latency": (0.00125 * np.arange(1, 100, 5)).tolist(),
        },
    }
    load = os.getloadavg()[0]
    body = [
        f"Before/after, linear pass of 1,000 points of map 1 (10 b_H × 100 b_A), this run: "
        f"previous algorithms {old.wall_linear_s:.2f} s ({old.wall_linear_s:.3g} ms per "
        f"point), now {now.wall_linear_s:.2f} s ({now.wall_linear_s:.3g} ms per point): "
        f"**{ratio:.0f}× faster**; verdicts, spectral "
        f"radii and time constants {'identical' if same else 'DIFFERENT'}.",
        "",
    ]
    for name, axes in maps.items():
        t0 = time.perf_counter()
        m = stability_map(base, axes, rs, sim_points=10)
        wall = time.perf_counter() - t0
        s = m.summary()[m.laws[0]]
        n = s["points"]
        per_lin, per_sim = m.wall_linear_s / n, m.wall_sim_s / m.sim_runs
        body += [f"{name}, {n} points:", ""]
        if name.startswith("b_H"):
            est = old.wall_linear_s / old.summary()[law]["points"] * n
            body.append(
                f"- **map 1 total {wall:.1f} s** (linear pass and simulation check); the "
                f"previous linear pass alone, extrapolated from the 1,000 points above: "
                f"{est:.0f} s, {est / wall:.0f}× the whole map now"
            )
        body += [
            f"- linear pass (exact verdict, τ, settling, paper's bound): {m.wall_linear_s:.2f} s,"
            f" {per_lin * 1e3:.2f} ms per point",
            f"- simulation of the 10 × 10 sub-grid: {m.sim_runs} realistic runs of "
            f"{base.sim.duration:g} s in {m.wall_sim_s:.1f} s, {per_sim * 1e3:.0f} ms per run",
            f"- one exact point costs 1/{per_sim / per_lin:.0f} of one simulated run",
            f"- total {wall:.1f} s; exactly stable {s['exact_stable']} / {n}; simulated "
            f"{s['simulated']}: {s['sim_oscillating']} oscillate, {s['sim_growing']} grow, "
            f"{s['sim_diverged']} diverge, {s['sim_disagrees']} disagree with the exact verdict",
            f"![{name}]({FIGS[name]})",
            "",
        ]
        plot_stability_map(m).savefig(HERE / FIGS[name], dpi=110)
    lines = [
        "# Stability map benchmark (benchmarks/bench_stability.py)",
        "",
        machine_line(f"load average {load:.1f} at the start of the maps"),
        "",
        "Default realism, Γ, node model.",
        "",
        *body,
    ]
    (HERE / "stability_results.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
