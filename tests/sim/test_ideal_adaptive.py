"""controller.adaptation in the ideal simulator: ``simulate`` runs the one compiled guidance
node on exact, undelayed, noise-free measurements (:mod:`aeroguide.sim.ideal_adaptive`)."""

import numpy as np
import pytest

from aeroguide import Scenario, simulate

STEPS = [[8.0, 15.0], [16.0, 30.0]]  # b_H 40 → 15 → 30 kg/s
WALK = Scenario().with_updates(
    {"controller.law": "gamma_h", "robot.b_a": 60.0, "sim.control_dt": 0.01, "human.b_h": 40.0,
     "human.m_h": 75.0, "sim.duration": 24.0, "human.b_h_steps": STEPS,
     "reference.p_h": (100.0, 0.0, 0.0), "initial.v_h": (0.075, 0.0, 0.0)}
)  # fmt: skip


@pytest.fixture(scope="module", params=["rls", "kalman"])
def adapted(request):
    return simulate(WALK.with_updates({"controller.adaptation": request.param}))


def test_estimate_reconverges_within_10_percent_in_5_s_after_each_step(adapted):
    """Measured: RLS 4.13 s and 2.24 s, Kalman 4.58 s and 1.73 s (docs/adaptation.md)."""
    m = adapted.metrics
    assert m["b_h_reconverge_time_0"] <= 5.0 and m["b_h_reconverge_time_1"] <= 5.0, m
    assert m["b_h_estimate_error_final"] < 0.01
    t, est, true = adapted.t, adapted.estimates["b_h_est"], adapted.states["b_h"]
    assert m["b_h_estimate_final"] == est[-1] and m["b_a_final"] == adapted.estimates["b_a"][-1]
    assert m["b_h_estimate_error_final"] == abs(est[-1] - 30.0) / 30.0
    for (t0, b), dt in zip(STEPS, (m["b_h_reconverge_time_0"], m["b_h_reconverge_time_1"]),
                           strict=True):  # fmt: skip
        after = (t >= t0 + dt) & (true == b)
        assert np.all(np.abs(est[after] - b) <= 0.1 * b) and after.sum() > 100
    assert adapted.realism.sensing.is_ideal and adapted.realism.tracking.is_ideal
    assert adapted.estimates["tank"].min() >= WALK.adaptive.tank_floor
    # b_A is below Theorem 5's bound 4 b_H of the human it guides except while the estimate
    # re-converges after the drop to 15 kg/s (b_A ≈ 102 > 60 kg/s for about 3 s after 8 s)
    lag = (t >= 8.0) & (t < 8.0 + m["b_h_reconverge_time_0"])
    b_a = adapted.estimates["b_a"]
    assert np.all(b_a[~lag] < 4.0 * true[~lag]) and np.any(b_a[lag] >= 4.0 * true[lag])


def test_the_node_with_fixed_b_a_gives_the_ideal_kernel_s_metrics():
    """The loop that runs adaptation, with adaptation off, is the ideal simulator to ~1e-3
    (the node holds the force and u_A over its control period): the one controller."""
    from aeroguide.realism import Realism
    from aeroguide.sim.realistic import simulate_realistic

    s = WALK.with_updates({"human.b_h_steps": []})
    node = simulate_realistic(s, None, Realism.ideal(), record_every=10)
    kernel = simulate(s)
    for k in ("human_speed_mean", "cable_force_planar_mean"):
        assert node.metrics[k] == pytest.approx(kernel.metrics[k], rel=1e-3), k


def test_x0_is_refused_with_adaptation():
    with pytest.raises(ValueError, match=r"x0 is not available with controller\.adaptation"):
        simulate(WALK.with_updates({"controller.adaptation": "rls"}), np.zeros(12))
