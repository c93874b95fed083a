"""Step-size check: the Jacobian against the compiled model, the modes against closed forms,
the stability regions against known values, and the limit against real simulations."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from aeroguide.analysis.linearisation import linearise
from aeroguide.analysis.step_size import (
    SAFETY,
    STABILITY_POLYNOMIALS,
    _Loop,
    coarse_step_reasons,
    coarse_step_reasons_many,
    region_radius,
    step_size_check,
)
from aeroguide.analysis.theory import saturated_steady_state
from aeroguide.control.guidance import guidance
from aeroguide.model.system import rhs
from aeroguide.params import Scenario
from aeroguide.sim import scenario_grid, simulate

REDUCED = [0, 1, 3, 4, 6, 7, 8, 9, 10, 11]  # [p_H,xy, v_H,xy, p_R, v_R] of the 12-state


def numerical_jacobians(s: Scenario, x: np.ndarray, h: float = 1e-6):
    """Central differences of the compiled rhs with the law held (A) and closed (A + BK)."""
    goal = s.reference.goals[0]
    u0 = guidance(x, goal, s)[1]
    a_p, a_cl = np.zeros((12, 12)), np.zeros((12, 12))
    for i in range(12):
        e = np.zeros(12)
        e[i] = h
        a_p[:, i] = (rhs(0, x + e, u0, s) - rhs(0, x - e, u0, s)) / (2 * h)
        up, um = guidance(x + e, goal, s)[1], guidance(x - e, goal, s)[1]
        a_cl[:, i] = (rhs(0, x + e, up, s) - rhs(0, x - e, um, s)) / (2 * h)
    sel = np.ix_(REDUCED, REDUCED)
    return a_p[sel], a_cl[sel]


@pytest.mark.parametrize("law,b_a", [("gamma", 13.0), ("gamma_h", 60.0)])
@pytest.mark.parametrize("point", ["initial", "steady"])
def test_jacobian_matches_the_compiled_rhs_and_law(law, b_a, point):
    s = Scenario().with_updates(
        {"controller.law": law, "robot.b_a": b_a, "human.b_h": [30.0, 25.0, 30.0]}
    )
    x = s.initial_state() if point == "initial" else saturated_steady_state(s).state()
    A, B, K = linearise(s, x)
    num_p, num_cl = numerical_jacobians(s, x)
    scale = np.abs(num_cl).max()
    np.testing.assert_allclose(A, num_p, atol=1e-6 * scale)
    np.testing.assert_allclose(A + B @ K, num_cl, atol=1e-6 * scale)


def test_cable_mode_equals_the_two_mass_closed_form():
    """A horizontal taut cable between the human and the robot with (almost) no damping:
    the axial mode is ω = sqrt(k_c (1/m_H + 1/M_A)) (eqn:cableForce, eqn:humanModel,
    eqn:admittance); numpy's eigenvalues of the Jacobian must give it."""
    s = Scenario().with_updates(
        {
            "human.b_h": 1e-9, "robot.b_a": 1e-9, "controller.k_h": 1e-9,
            "cable.k_c": 800.0, "human.m_h": 60.0, "robot.M_a": 4.0,
            "initial.p_r": [1.6, 0.0, 0.0],
        }
    )  # fmt: skip
    A, _, _ = linearise(s)
    lam = np.linalg.eigvals(A)
    omega = np.sqrt(800.0 * (1 / 60.0 + 1 / 4.0))
    assert np.abs(lam).max() == pytest.approx(omega, rel=1e-6)
    assert step_size_check(s).fastest_mode == pytest.approx(omega, rel=1e-6)


def test_stability_regions_known_values():
    """RK4's real interval [-2.7853, 0] and imaginary reach 2√2; Euler's and RK2's real
    interval [-2, 0]; on every boundary point |R(z)| = 1."""
    assert region_radius("rk4", np.pi) == pytest.approx(2.785293563, abs=1e-6)
    assert region_radius("rk4", np.pi / 2) == pytest.approx(np.sqrt(8.0), abs=1e-6)
    for m in ("euler", "rk2"):
        assert region_radius(m, np.pi) == pytest.approx(2.0, abs=1e-9)
    for m, th in itertools.product(STABILITY_POLYNOMIALS, np.linspace(0.55 * np.pi, np.pi, 7)):
        z = region_radius(m, th) * np.exp(1j * th)
        r = np.polynomial.polynomial.polyval(z, STABILITY_POLYNOMIALS[m])
        assert abs(r) == pytest.approx(1.0, abs=1e-4), (m, th)  # table interpolation


def test_default_passes_and_the_issue_step_is_refused():
    assert step_size_check(Scenario()).ok and coarse_step_reasons(Scenario()) == []
    bad = Scenario().with_updates({"sim.dt": 0.5, "sim.duration": 20.0})
    (reason,) = coarse_step_reasons(bad)
    assert "sim.dt = 0.5 s" in reason and "rk4" in reason and "|R(λ·dt)| ≤ 1" in reason


@pytest.mark.parametrize(
    "updates",
    [{}, {"controller.law": "gamma_h", "robot.b_a": 100.0}, {"sim.control_mode": "continuous"}],
)
def test_limit_is_where_the_simulation_goes_bad(updates):
    """Just below the step at which the fastest mode leaves RK4's region (dt_limit / SAFETY)
    the coarse run still gives the fine run's metrics; just above it, garbage."""
    base = Scenario().with_updates({"sim.duration": 40.0, **updates})
    h_star = step_size_check(base).dt_limit / SAFETY
    fine = simulate(base).metrics

    def run(dt):
        s = base.with_updates({"sim.dt": dt})
        assert coarse_step_reasons(s)  # both are beyond the safety margin
        return simulate(s, allow_coarse_step=True)

    below, above = run(0.95 * h_star), run(1.2 * h_star)
    for k in ("cable_force_planar_mean", "human_speed_mean"):
        assert below.metrics[k] == pytest.approx(fine[k], rel=0.01, abs=1e-3)
    garbage = (
        above.metrics["slack_fraction"] > 0.5
        or abs(above.metrics["cable_force_planar_mean"] - fine["cable_force_planar_mean"]) > 1.0
    )
    assert garbage, above.metrics


def test_control_period_limit_is_where_the_held_law_goes_bad():
    """Rule 2: a stiff, unsaturated Γ (k_H = 200 N/m near the goal) held over a long control
    period. At the limit (half the period at which the zero-order-hold map's spectral radius
    crosses 1) the force error is small, just beyond that crossing the run explodes."""
    base = Scenario().with_updates(
        {
            "controller.k_h": 200.0, "controller.gamma_max": 1000.0, "sim.duration": 20.0,
            "reference.p_h": [1.0, 0.0, 0.0], "sim.control_dt": 0.002,
        }
    )  # fmt: skip
    chk = step_size_check(base)
    assert chk.ok and np.isfinite(chk.control_dt_limit)
    t_star = chk.control_dt_limit / SAFETY

    def force_error(T):
        s = base.with_updates({"sim.control_dt": round(T, 3)})
        return simulate(s, allow_coarse_step=True).metrics["force_error_mean"]

    ok_err = force_error(chk.control_dt_limit)  # = SAFETY * t_star
    assert ok_err < 0.1 and force_error(1.1 * t_star) > 100 * max(ok_err, 0.01)
    over = base.with_updates({"sim.control_dt": round(1.5 * chk.control_dt_limit, 3)})
    assert any("sim.control_dt" in r for r in coarse_step_reasons(over))


def test_vectorised_verdicts_equal_the_exact_check():
    base = Scenario().with_updates({"controller.law": "gamma_h"})
    grid = scenario_grid(
        base,
        {
            "robot.b_a": [5.0, 100.0],
            "sim.dt": [0.001, 0.02, 0.05, 0.1, 0.2],
            "sim.method": ["rk4", "rk2", "euler"],
            "sim.control_mode": ["zoh", "continuous"],
        },
    )
    many = coarse_step_reasons_many(grid)
    exact = [step_size_check(s, limits=False).reasons for s in grid]
    assert [bool(r) for r in many] == [bool(r) for r in exact]
    assert 0 < sum(bool(r) for r in many) < len(grid)
    held = scenario_grid(
        Scenario().with_updates({"controller.gamma_max": 1000.0, "reference.p_h": [1.0, 0, 0]}),
        {
            "controller.k_h": [1.5, 200.0],
            "controller.law": ["gamma", "gamma_h"],
            "sim.control_dt": [0.002, 0.01, 0.05, 0.1, 0.2],
        },
    )
    many = coarse_step_reasons_many(held)
    assert [bool(r) for r in many] == [bool(step_size_check(s).reasons) for s in held]
    assert 0 < sum(bool(r) for r in many) < len(held)
    tracked = coarse_step_reasons_many(grid[:10], tracking=(15.7, 40.2))
    assert tracked == [step_size_check(s, (15.7, 40.2), limits=False).reasons for s in grid[:10]]


def test_one_step_hold_is_covered_by_the_integrator_rule():
    """With control_dt = dt rule 2 is not evaluated: over a grid, the exact
    zero-order-hold map never fails where rule 1 passes (module notes)."""
    for law, b_a, b_h, dt, m_h, M_a in itertools.product(
        ["gamma", "gamma_h"], [5.0, 180.0], [10.0, 40.0], [0.001, 0.05, 0.2], [5.0, 70.0],
        [1.0, 5.0],
    ):  # fmt: skip
        s = Scenario().with_updates(
            {"controller.law": law, "robot.b_a": b_a, "human.b_h": b_h, "sim.dt": dt,
             "human.m_h": m_h, "robot.M_a": M_a}
        )  # fmt: skip
        loop = _Loop([s], None)
        loop.held[:] = True
        if step_size_check(s).ok:
            assert not loop.rule2_fails(np.array([0]), np.array([dt]), screen=False)[0], s
