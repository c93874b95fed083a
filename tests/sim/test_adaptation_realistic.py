"""A human who changes (``human.b_h_steps``) in the realistic simulator, and the node's
online estimate of b_H and adaptation of b_A (:mod:`aeroguide.runtime.adaptation`) on
realistic sensing (the paper's sensor rates, noise and latencies, Savitzky–Golay v_H)."""

import numpy as np
import pytest

from aeroguide import Scenario, simulate, simulate_batch
from aeroguide.realism import Realism, Subject
from aeroguide.sim.realistic import simulate_realistic, simulate_realistic_batch
from aeroguide.sim.realistic_result import RealisticRun

STEPS = [[8.0, 15.0], [16.0, 30.0]]  # b_H 40 → 15 → 30 kg/s
WALK = Scenario().with_updates(
    {"controller.law": "gamma_h", "robot.b_a": 60.0, "sim.dt": 0.00125, "sim.control_dt": 0.01,
     "human.b_h": 40.0, "human.m_h": 75.0, "sim.duration": 24.0, "human.b_h_steps": STEPS,
     "reference.p_h": (100.0, 0.0, 0.0), "initial.v_h": (0.075, 0.0, 0.0)}
)  # fmt: skip


@pytest.fixture(scope="module")
def adapted():
    runs = [
        RealisticRun(WALK.with_updates({"controller.adaptation": m}), None, Realism())
        for m in ("rls", "kalman")
    ]
    return simulate_realistic_batch(runs, record_every=8)


@pytest.mark.parametrize("j", [0, 1], ids=["rls", "kalman"])
def test_estimate_reconverges_within_10_percent_in_5_s_after_each_step(adapted, j):
    res = adapted[j]
    m = res.metrics
    assert m["b_h_reconverge_time_0"] <= 5.0 and m["b_h_reconverge_time_1"] <= 5.0, m
    assert m["b_h_estimate_error_final"] < 0.05
    assert m["b_h_estimate_final"] == res.estimates["b_h_est"][-1]
    assert m["b_a_final"] == res.estimates["b_a"][-1]
    t, b_h = res.t, res.states["b_h"]
    assert set(np.unique(b_h)) == {15.0, 30.0, 40.0}
    assert b_h[np.searchsorted(t, 8.0)] == 15.0 and b_h[np.searchsorted(t, 8.0) - 1] == 40.0
    # the b_A of the end: the schedule's 0.8 · 4 · (b̂_H − 2 sd) at b_H = 30 kg/s
    b_lo = m["b_h_estimate_final"] - 2.0 * res.estimates["b_h_sd"][-1]
    assert m["b_a_final"] == pytest.approx(3.2 * b_lo, rel=0.05)
    tank = res.estimates["tank"]
    assert tank.min() >= WALK.adaptive.tank_floor
    assert res.node == dict.fromkeys(res.node, 0)


def test_b_h_steps_change_the_plant_and_none_keeps_the_fixed_gain():
    """Without adaptation the human changes at the step and only there: the run equals the
    unchanged human's bit for bit before t_0 = 4 s; after it the human, less damped, speeds
    up (m_H v̇_H = f_c − b_H v_H, eqn:humanModel) and no adaptation output appears."""
    s = WALK.with_updates({"sim.duration": 8.0, "human.b_h_steps": [[4.0, 15.0]],
                           "robot.b_a": 40.0})  # fmt: skip
    res, same = (
        simulate_realistic(x, None, Realism(), record_every=8)
        for x in (s, s.with_updates({"human.b_h_steps": []}))
    )
    assert "b_h" in res.states and "b_a" not in res.estimates and "b_h" not in same.states
    assert not any(k.startswith("b_h_") for k in res.metrics)
    before = res.t < 4.0
    np.testing.assert_array_equal(res.states["v_h"][before], same.states["v_h"][before])
    v, v0 = (np.hypot(*r.states["v_h"][:, :2].T) for r in (res, same))
    assert v[-1] > 1.5 * v0[-1]


def test_ideal_batch_refuses_b_h_steps_and_adaptation():
    with pytest.raises(ValueError, match=r"human\.b_h_steps .* not available in the ideal batch"):
        simulate_batch([WALK])
    with pytest.raises(ValueError, match=r"controller\.adaptation = 'rls' is not available in"):
        simulate_batch([WALK.with_updates({"controller.adaptation": "rls", "human.b_h_steps": []})])


def test_gating_checks_every_b_h_of_the_steps():
    """A fixed b_A = 80 kg/s is within Theorem 5 at b_H = 40 but not at 15 kg/s: refused."""
    s = WALK.with_updates({"robot.b_a": 80.0, "sim.duration": 17.0})  # refused: not run
    with pytest.raises(ValueError, match="stability"):
        simulate_realistic(s, None, Realism.ideal())
    walker = Subject(b_h=40.0, v_target=0.1)
    with pytest.raises(ValueError, match="stability"):
        simulate(s, subject=walker)
