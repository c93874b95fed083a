"""Cost of the gating rule (:mod:`aeroguide.sim.gating`) in a 10,000-member sweep.

Run from the repository root (not a pytest test)::

    python benchmarks/bench_gating.py

Times, over grids of 100 b_H × 100 b_A (every member distinct), the stability check
(:func:`aeroguide.sim.gating.unstable_reasons_of`, across members since issue #12:
:mod:`aeroguide.analysis.stability_many`) and the vectorised step-size check
(:func:`aeroguide.sim.gating.coarse_reasons_of`) for Γ and Γ_H at the default step, and for
Γ_H with a control period of 10 steps (rule 2 of :mod:`aeroguide.analysis.step_size`
applies). Target: the step-size check adds at most ~0.5 s to a 10,000-member sweep.
"""

from __future__ import annotations

import numpy as np
from machine import best

TARGET_S = 0.5


def main() -> None:
    from aeroguide import Scenario
    from aeroguide.sim import scenario_grid
    from aeroguide.sim.gating import coarse_reasons_of, unstable_reasons_of

    axes = {
        "human.b_h": np.linspace(10, 60, 100).tolist(),
        "robot.b_a": np.linspace(5, 180, 100).tolist(),
    }
    coarse_reasons_of(scenario_grid(Scenario(), {"human.b_h": [30.0]}))  # warm: region tables
    cases = {
        "Γ, dt = 1 ms": {"controller.law": "gamma"},
        "Γ_H, dt = 1 ms": {"controller.law": "gamma_h"},
        "Γ_H, dt = 1 ms, control_dt = 10 ms": {"controller.law": "gamma_h", "sim.control_dt": 0.01},
    }
    print(f"{'case':38s} {'members':>8s} {'stability [s]':>14s} {'step size [s]':>14s}")
    worst = 0.0
    for name, updates in cases.items():
        grid = scenario_grid(Scenario().with_updates(updates), axes)
        t_stab = best(lambda g=grid: unstable_reasons_of(g))
        t_step = best(lambda g=grid: coarse_reasons_of(g))
        worst = max(worst, t_step)
        print(f"{name:38s} {len(grid):8d} {t_stab:14.3f} {t_step:14.3f}")
    verdict = "meets" if worst <= TARGET_S else "misses"
    print(f"step-size check: at most {worst:.3f} s per 10,000 members ({verdict} {TARGET_S} s)")


if __name__ == "__main__":
    main()
