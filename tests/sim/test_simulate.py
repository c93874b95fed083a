"""The compiled fixed-step simulator: convergence order, agreement with the reference,
determinism, recording and the paper's steady states."""

import dataclasses

import numpy as np
import pytest
from sim_cases import waypoint_tour

from aeroguide import Scenario, simulate, simulate_batch
from aeroguide.sim import METRIC_NAMES, BatchResult, SimResult, scenario_grid
from aeroguide.sim.reference import simulate_reference

# ---------------------------------------------------------------------------------------------
# Order of convergence (continuous law, taut cable, no saturation kink)

SMOOTH = Scenario().with_updates(
    {
        "sim.duration": 2.0,
        "sim.control_mode": "continuous",
        "controller.gamma_max": 1000.0,
        "reference.p_h": (1.0, 0.5, 0.0),
    }
)


@pytest.fixture(scope="module")
def smooth_reference():
    return {
        law: simulate_reference(
            SMOOTH.with_updates({"controller.law": law}), rtol=1e-13, atol=1e-14
        ).final_state
        for law in ("gamma", "gamma_h")
    }


@pytest.mark.parametrize("law", ["gamma", "gamma_h"])
@pytest.mark.parametrize(
    ("method", "order", "dts"),
    [
        ("euler", 1, (4e-3, 2e-3, 1e-3)),
        ("rk2", 2, (1e-2, 5e-3, 2.5e-3)),
        ("rk4", 4, (2e-2, 1e-2, 5e-3)),
    ],
)
def test_order_of_convergence(smooth_reference, law, method, order, dts):
    errors = []
    for dt in dts:
        s = SMOOTH.with_updates({"sim.method": method, "sim.dt": dt, "controller.law": law})
        res = simulate(s)
        assert res.tension.min() > 0.0  # smooth: the cable never goes slack
        assert np.hypot(*res.gamma[:, :2].T).max() < s.controller.gamma_max  # never saturated
        errors.append(np.abs(res.final_state - smooth_reference[law]).max())
    observed = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    np.testing.assert_allclose(observed, order, atol=0.3)


# ---------------------------------------------------------------------------------------------
# Agreement with the solve_ivp reference (tight tolerances, exact switch events)

SWITCHING = Scenario().with_updates(
    {
        "sim.duration": 4.0,
        "sim.dt": 5e-4,
        "sim.record_dt": 0.0,  # every physics step (the held input is checked per step)
        "initial.p_r": (0.5, 0.0, 1.2),
        "reference.p_h": (3.0, 1.0, 0.0),
    }
)


@pytest.mark.parametrize("law", ["gamma", "gamma_h"])
def test_continuous_mode_agrees_with_the_reference_through_switches(law):
    s = SWITCHING.with_updates({"sim.control_mode": "continuous", "controller.law": law})
    fast = simulate(s)
    ref = simulate_reference(s, rtol=1e-12, atol=1e-13)
    assert np.count_nonzero(np.diff(ref.slack.astype(int))) >= 3
    np.testing.assert_allclose(fast.x, ref.x, rtol=0, atol=2e-7)
    np.testing.assert_allclose(fast.final_state, ref.final_state, rtol=0, atol=1e-8)
    np.testing.assert_allclose(fast.u_a, ref.u_a, rtol=0, atol=1e-6)
    np.testing.assert_allclose(fast.f_c, ref.f_c, rtol=0, atol=1e-4)  # k_c · 2e-7
    for name in METRIC_NAMES:
        assert fast.metrics[name] == pytest.approx(ref.metrics[name], rel=1e-6, abs=1e-6)


@pytest.mark.parametrize("law", ["gamma", "gamma_h"])
def test_zoh_mode_agrees_with_the_reference_through_switches(law):
    s = SWITCHING.with_updates(
        {
            "sim.control_mode": "zoh",
            "sim.control_dt": 0.01,
            "sim.duration": 2.0,
            "controller.law": law,
        }
    )
    fast = simulate(s)
    ref = simulate_reference(s, rtol=1e-12, atol=1e-13)
    assert np.count_nonzero(np.diff(ref.slack.astype(int))) >= 3
    # RK4's error at a kink of the tension is O(dt^2) locally: a few 1e-7 at dt = 0.5 ms
    np.testing.assert_allclose(fast.x, ref.x, rtol=0, atol=5e-7)
    # the held input is sampled at ticks, from states that agree to 2e-7
    np.testing.assert_allclose(fast.u_a, ref.u_a, rtol=0, atol=1e-5)
    held = fast.u_a[: s.sim.n_steps].reshape(-1, s.sim.substeps, 3)
    np.testing.assert_array_equal(held, np.repeat(held[:, :1], s.sim.substeps, axis=1))


@pytest.mark.parametrize(("mode", "control_dt"), [("zoh", 0.01), ("continuous", 0.01)])
def test_waypoint_switching_agrees_with_the_reference(mode, control_dt):
    s = waypoint_tour(mode, control_dt)
    fast = simulate(s)
    ref = simulate_reference(s)
    assert fast.goal_index[-1] == 1
    np.testing.assert_array_equal(fast.goal_index, ref.goal_index)
    np.testing.assert_allclose(fast.x, ref.x, rtol=0, atol=1e-7)


# ---------------------------------------------------------------------------------------------
# Determinism, batches, recording

DEFAULT_SHORT = Scenario().with_updates({"sim.duration": 3.0, "sim.seed": 1234})


def _assert_same(a: SimResult, b: SimResult) -> None:
    for f in ("t", "x", "u_a", "gamma", "f_c", "tension", "goal_index", "final_state"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)
    assert a.metrics == b.metrics
    assert a.seed == b.seed


@pytest.mark.parametrize("mode", ["zoh", "continuous"])
def test_two_runs_are_bitwise_identical(mode):
    s = DEFAULT_SHORT.with_updates({"sim.control_mode": mode})
    _assert_same(simulate(s), simulate(s))
    assert simulate(s).seed == 1234


def test_batch_equals_single_runs():
    base = DEFAULT_SHORT.with_updates({"sim.duration": 2.0})
    grid = scenario_grid(
        base,
        {
            "human.b_h": [15.0, 40.0],
            "controller.law": ["gamma", "gamma_h"],
            "sim.control_mode": ["zoh", "continuous"],
        },
    )
    grid.append(
        base.with_updates(
            {"sim.method": "euler", "sim.dt": 2e-3, "reference.waypoints": [(0.1, 0.0, 0.0)]}
        )
    )
    grid.append(base.with_updates({"sim.method": "rk2", "sim.control_dt": 5e-3}))
    batch = simulate_batch(grid)
    assert isinstance(batch, BatchResult) and len(batch) == len(grid)
    assert batch.final_state.shape == (len(grid), 12)
    assert set(batch.metrics) == set(METRIC_NAMES)
    for j, s in enumerate(grid):
        one = simulate(s)
        np.testing.assert_array_equal(batch.final_state[j], one.final_state)
        for name in METRIC_NAMES:
            assert batch.metrics[name][j] == one.metrics[name], (j, name)
    again = simulate_batch(grid)
    np.testing.assert_array_equal(again.final_state, batch.final_state)


def test_batch_rejects_an_empty_list():
    with pytest.raises(ValueError, match="at least one scenario"):
        simulate_batch([])


@pytest.mark.parametrize("every", [2, 7, 1000, 5000])
def test_record_every_subsamples_and_keeps_the_metrics(every):
    s = DEFAULT_SHORT.with_updates(
        {"sim.control_mode": "continuous", "initial.p_r": (0.5, 0.0, 1.2)}
    )
    full = simulate(s.with_updates({"sim.record_dt": 0.0}))
    sub = simulate(s.with_updates({"sim.record_every": every}))  # the alias of record_dt
    n = s.sim.n_steps
    ks = np.arange(0, n + 1, every)
    if ks[-1] != n:
        ks = np.append(ks, n)  # the final state is always stored
    np.testing.assert_array_equal(sub.t, full.t[ks])
    for f in ("x", "u_a", "gamma", "f_c", "tension", "goal_index"):
        np.testing.assert_array_equal(getattr(sub, f), getattr(full, f)[ks], err_msg=f)
    np.testing.assert_array_equal(sub.final_state, full.final_state)
    assert sub.metrics == full.metrics  # from every physics step, not the stored ones


def test_result_fields_and_shapes():
    s = DEFAULT_SHORT.with_updates(
        {"sim.control_dt": 0.01, "sim.duration": 1.005, "sim.record_dt": 0.0}
    )
    res = simulate(s)
    n = s.sim.n_steps
    assert n == 1010  # whole control periods: ceil(1.005 / 0.01) · 10
    assert isinstance(res, SimResult) and not res.is_realistic
    assert res.labels == {
        "states": ("p_h", "v_h", "p_r", "v_r"),
        "inputs": ("u_a", "gamma"),
        "outputs": ("f_c", "tension", "goal_index"),
    }
    assert res.t.shape == (n + 1,) and res.x.shape == (n + 1, 12)
    np.testing.assert_array_equal(res.t, np.arange(n + 1) * s.sim.dt)
    for f in ("u_a", "gamma", "f_c"):
        assert getattr(res, f).shape == (n + 1, 3)
    assert res.tension.shape == res.goal_index.shape == res.slack.shape == (n + 1,)
    assert res.goal_index.dtype == np.int64
    np.testing.assert_array_equal(res.x[0], s.initial_state())
    np.testing.assert_array_equal(res.final_state, res.x[-1])
    np.testing.assert_array_equal(res.p_h, res.x[:, 0:3])
    np.testing.assert_array_equal(res.v_h, res.x[:, 3:6])
    np.testing.assert_array_equal(res.p_r, res.x[:, 6:9])
    np.testing.assert_array_equal(res.v_r, res.x[:, 9:12])
    assert set(res.metrics) == set(METRIC_NAMES)
    assert res.window == s.sim.window == 0.5 * s.sim.duration
    assert res.scenario is s
    with pytest.raises(ValueError):
        res.x[0, 0] = 1.0  # read-only
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.seed = 3  # type: ignore[misc]


def test_custom_initial_state():
    s = DEFAULT_SHORT.with_updates({"sim.duration": 0.1})
    x0 = s.initial_state()
    x0[9] = 0.3
    res = simulate(s, x0)
    np.testing.assert_array_equal(res.x[0], x0)
    assert res.x[1, 6] > 0.0


# ---------------------------------------------------------------------------------------------
# The paper's steady states, reached by whole simulations

FAR = Scenario().with_updates(
    {
        "sim.duration": 60.0,
        "reference.p_h": (100.0, 0.0, 0.0),
        "human.b_h": [20.0, 40.0, 30.0],
        "sim.record_every": 100,
    }
)


def test_gamma_saturated_steady_state():
    # Theorem thm:stability:posCtrlSat: v_H = v_R = (B_A + B_H)^{-1} γ_sat
    # (eqn:equilibria:positionControllerSat:velocity) and f_c = γ_sat − B_A v
    # (eqn:cableForce_posCtrlSat): the human feels less than the desired force.
    s = FAR
    res = simulate(s)
    gamma_sat = np.array([s.controller.gamma_max, 0.0, 0.0])
    v = np.linalg.solve(s.robot.B_A + s.human.B_H, gamma_sat)
    np.testing.assert_allclose(res.final_state[3:6], v, atol=1e-6)
    np.testing.assert_allclose(res.final_state[9:12], [v[0], v[1], 0.0], atol=1e-6)
    f_c = gamma_sat - s.robot.B_A @ v
    np.testing.assert_allclose(res.f_c[-1, :2], f_c[:2], atol=1e-5)
    assert res.metrics["force_error_mean"] == pytest.approx(s.robot.b_a * v[0], rel=1e-3)
    assert res.metrics["slack_fraction"] == 0.0


def test_gamma_h_saturated_steady_state():
    # Theorem thm:stability:posCtrlSat:Hvel: v = B_H^{-1} γ_sat
    # (eqn:equilibria:positionControllerHvelSat:velocity) and f_c = γ_sat
    # (eqn:cableForce_posCtrlHVelSat): the desired force is rendered.
    s = FAR.with_updates({"controller.law": "gamma_h"})
    res = simulate(s)
    gamma_sat = np.array([s.controller.gamma_max, 0.0, 0.0])
    v = np.linalg.solve(s.human.B_H, gamma_sat)
    np.testing.assert_allclose(res.final_state[3:6], v, atol=1e-6)
    np.testing.assert_allclose(res.f_c[-1, :2], gamma_sat[:2], atol=1e-5)
    assert res.metrics["force_error_mean"] < 1e-3  # vs ≈ b_A v ≈ 1.2 N under Γ
