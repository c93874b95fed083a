"""The settle-time estimate of aeroguide.analysis.settling against simulations.

Tolerances: under Γ_H the slow mode is the cable inclination alone (the human cancels from
``ṙ = B_A⁻¹(γ − f_c)``), so the linearised time constant should match the simulated tail to
the ZOH and integration error (< 2 %), and ``t_5%`` to the nonlinearity of the inclination and
the short delay of the fast modes (measured ≤ 2 %; asserted 5 %). Under Γ the felt force rises
mostly on faster, partly oscillatory modes, so the single-exponential estimate is only an upper
bound, asserted within a factor of 2.
"""

from __future__ import annotations

import numpy as np
import pytest

from aeroguide.analysis.settling import settling_estimate
from aeroguide.analysis.theory import saturated_steady_state
from aeroguide.params import Scenario
from aeroguide.sim import simulate


def _run(law: str, b_a: float, b_h: float, duration: float):
    s = Scenario().with_updates(
        {
            "controller.law": law,
            "robot.b_a": b_a,
            "human.b_h": b_h,
            "reference.p_h": [100.0, 0.0, 0.0],  # saturated throughout
            "sim.duration": duration,
            "sim.dt": 2e-3,
            "sim.record_every": 10,
        }
    )
    res = simulate(s)
    felt = np.hypot(res.f_c[:, 0], res.f_c[:, 1])
    f_star = saturated_steady_state(s).felt_force_planar
    outside = np.flatnonzero(np.abs(felt - f_star) > 0.05 * f_star)
    t5 = float(res.t[outside[-1]]) if outside.size else 0.0
    return s, res, felt, f_star, t5


@pytest.mark.parametrize(("b_a", "b_h"), [(15.0, 40.0), (60.0, 40.0), (100.0, 30.0)])
def test_gamma_h_time_constant_and_time_to_5_percent(b_a, b_h):
    s, res, felt, f_star, t5 = _run("gamma_h", b_a, b_h, 4.0 * b_a * 1.51 / 5.83 + 10.0)
    est = settling_estimate(s)
    assert est.tau_quasi_static == pytest.approx(b_a * 1.5117 / 34**0.5, rel=1e-3)
    assert est.time_to_within(0.05) == pytest.approx(t5, rel=0.05)
    # the tail of |f − f*| decays like e^{−t/τ}
    err = np.abs(felt - f_star)
    tail = (res.t > t5) & (err > 1e-3 * f_star)
    slope = np.polyfit(res.t[tail], np.log(err[tail]), 1)[0]
    assert -1.0 / slope == pytest.approx(est.tau, rel=0.02)


@pytest.mark.parametrize(("b_a", "b_h"), [(13.0, 30.0), (50.0, 30.0), (100.0, 15.0)])
def test_gamma_estimate_is_an_upper_bound_within_a_factor_2(b_a, b_h):
    s, _, _, _, t5 = _run("gamma", b_a, b_h, 60.0)
    t_est = settling_estimate(s).time_to_within(0.05)
    assert t5 <= t_est <= 2.0 * t5


def test_already_settled_start_needs_no_time():
    s = Scenario().with_updates({"controller.law": "gamma_h"})
    ss = saturated_steady_state(s)
    s = s.with_updates({"initial.p_r": tuple(ss.cable_vector.tolist())})
    assert settling_estimate(s).time_to_within(0.05) == 0.0
