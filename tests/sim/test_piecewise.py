"""``human.b_h_steps`` in the ideal simulator: the compiled loop runs each stretch of constant
b_H and the joins are exact (:mod:`aeroguide.sim.piecewise`)."""

from types import SimpleNamespace

import numpy as np
import pytest

from aeroguide import Scenario, simulate
from aeroguide.sim import piecewise

BASE = Scenario().with_updates(
    {"sim.duration": 12.0, "sim.control_dt": 0.01, "human.b_h": 30.0, "controller.law": "gamma_h",
     "robot.b_a": 60.0}
)  # fmt: skip
KEEP = [[2.0, 30.0], [7.0, 30.0], [9.37, 30.0]]  # b_H unchanged: two joins in the window


def assert_same_run(a, b):
    """Every sample, the goal index, the final state and every metric, bit for bit."""
    for name in ("t", "p_h", "v_h", "p_r", "v_r", "u_a", "gamma", "f_c", "tension", "goal_index"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    np.testing.assert_array_equal(a.final_state, b.final_state)
    assert a.metrics == b.metrics
    assert a.convergence.converged == b.convergence.converged


@pytest.mark.parametrize(
    "updates",
    [
        {},
        {"sim.method": "euler", "sim.record_dt": 0.0, "sim.metrics_window": 11.0},
        {"sim.control_mode": "continuous", "sim.control_dt": None, "controller.law": "gamma",
         "robot.b_a": 13.0},
        {"human.b_h": [30.0, 30.0, 10.0]},
    ],
    ids=["rk4-zoh", "euler-every-step", "continuous-gamma", "diagonal-b_h"],
)  # fmt: skip
@pytest.mark.parametrize("trajectory", [True, False])
def test_steps_that_keep_b_h_equal_the_run_without_steps_bit_for_bit(updates, trajectory):
    s = BASE.with_updates(updates)
    steps = [[t, float(s.human.B_H[0, 0])] for t, _ in KEEP]  # the planar b_H it has
    one = simulate(s, trajectory=trajectory)
    joined = simulate(s.with_updates({"human.b_h_steps": steps}), trajectory=trajectory)
    assert_same_run(one, joined)
    assert set(joined.states["b_h"]) == {s.human.B_H[0, 0]} and "b_h" not in one.states


def test_a_join_at_every_control_tick_with_goals_passed_is_exact(monkeypatch):
    """The window in stretches of one control period (CHUNK = 1): the human passes waypoints
    at joins, once inside two goals' radius at one tick (goal 1 lies behind goal 0), where
    the stretch's first period runs on the current goal alone: the goal sequence is one
    run's, exactly (without that rule it is not)."""
    monkeypatch.setattr(piecewise, "CHUNK", 1)
    doubles = []
    check = piecewise.advance_goal.py_func

    def counted(*args):
        doubles.append(check(*args) != args[4])
        return doubles[-1] + args[4]

    monkeypatch.setattr(piecewise, "advance_goal", SimpleNamespace(py_func=counted))
    s = BASE.with_updates(
        {"reference.waypoints": [[0.4, 0.0, 0.0], [0.3, 0.0, 0.0], [0.5, 0.0, 0.0]],
         "reference.p_h": [3.0, 0.0, 0.0], "reference.arrival_radius": 0.12,
         "sim.duration": 40.0, "sim.metrics_window": 40.0}
    )  # fmt: skip
    one = simulate(s)
    joined = simulate(s.with_updates({"human.b_h_steps": [[0.01, 30.0]]}))
    assert one.goal_index[-1] == 2 and sum(doubles) == 1
    np.testing.assert_array_equal(one.goal_index, joined.goal_index)
    # A join re-samples the law exactly; one run's branch-free hold u + 1·(u_A − u) rounds
    # where u_A jumps by more than a factor 2 (here γ at the goal switch): 1 ulp at most.
    for name in ("p_h", "v_h", "p_r", "v_r", "u_a", "gamma", "f_c", "tension"):
        np.testing.assert_allclose(getattr(one, name), getattr(joined, name), rtol=1e-15,
                                   atol=1e-15, err_msg=name)  # fmt: skip
    for k, v in one.metrics.items():
        assert joined.metrics[k] == pytest.approx(v, rel=1e-14, abs=1e-15), k


def test_a_step_changes_the_plant_from_its_time_on():
    """Before t_0 = 4 s the run is the unchanged human's; after it the human, less damped,
    settles at the new steady state of Γ_H, B_H v* = γ_xy
    (eqn:equilibria:positionControllerHvelSat:velocity): twice the speed at half the b_H."""
    s = BASE.with_updates(
        {"sim.duration": 90.0, "sim.metrics_window": 10.0, "human.b_h_steps": [[4.0, 15.0]],
         "robot.b_a": 40.0, "reference.p_h": [100.0, 0.0, 0.0], "initial.v_h": [0.1, 0.0, 0.0]}
    )  # fmt: skip
    res = simulate(s)
    same = simulate(s.with_updates({"human.b_h_steps": []}))
    before = res.t < 4.0
    np.testing.assert_array_equal(res.v_h[before], same.v_h[before])
    assert res.states["b_h"][before].tolist() == [30.0] * int(before.sum())
    assert set(res.states["b_h"][~before]) == {15.0}
    v, v0 = res.metrics["human_speed_mean"], same.metrics["human_speed_mean"]
    gamma = s.controller.gamma_max
    assert v == pytest.approx(gamma / 15.0, rel=2e-3)
    assert v0 == pytest.approx(gamma / 30.0, rel=2e-3)


def test_step_off_the_control_grid_is_refused_naming_the_entry():
    s = BASE.with_updates({"human.b_h_steps": [[2.0, 20.0], [3.005, 25.0]]})
    with pytest.raises(ValueError, match=r"human\.b_h_steps\[1\]\[0\] = 3\.005 s must be a whole"):
        simulate(s)


def test_gating_checks_every_b_h_of_the_steps():
    """b_A = 100 kg/s is within Theorem 5 (b_A < 4 b_H) at 30 but not at 20 kg/s: refused."""
    s = BASE.with_updates({"robot.b_a": 100.0, "human.b_h_steps": [[2.0, 20.0]]})
    simulate(s.with_updates({"human.b_h_steps": [[2.0, 40.0]]}))
    with pytest.raises(ValueError, match="stability"):
        simulate(s)
