"""Lyapunov functions of aeroguide.analysis.lyapunov: values, rates, and decrease along runs."""

import numpy as np
import pytest

from aeroguide.analysis.lyapunov import (
    dissipation_matrix,
    lyapunov_rate_closed_form,
    lyapunov_regulation,
    lyapunov_saturated,
    position_potential,
)
from aeroguide.analysis.theory import (
    regulation_equilibrium,
    saturated_guidance,
    saturated_steady_state,
)
from aeroguide.control import guidance
from aeroguide.model import rhs
from aeroguide.params import Scenario
from aeroguide.sim import simulate

BH_FULL = [[30.0, 4.0, 3.0], [4.0, 20.0, 1.0], [3.0, 1.0, 25.0]]
BA_FULL = [[13.0, 2.0, 1.0], [2.0, 10.0, 0.5], [1.0, 0.5, 12.0]]
MA_FULL = [[5.0, 0.5, 0.2], [0.5, 4.0, 0.1], [0.2, 0.1, 6.0]]

PARAM_SETS = {
    "paper": {},
    "full-matrices": {"human.b_h": BH_FULL, "robot.b_a": BA_FULL, "robot.M_a": MA_FULL},
    "disturbed": {
        "human.u_h": [0.5, -0.3, 0.0],
        "robot.delta": [0.2, 0.4, -0.3],
        "robot.b_a": 40.0,
        "human.b_h": 15.0,
    },
}


def random_states(rng, n, *, p_r_on_x_axis=False):
    """States on the ground constraint (p_H,z = v_H,z = 0), slack and taut cables."""
    x = np.zeros((n, 12))
    x[:, 0:2] = rng.uniform(-3.0, 3.0, (n, 2))
    x[:, 3:5] = rng.uniform(-0.5, 0.5, (n, 2))
    d = rng.normal(size=(n, 3))
    d[:, 2] = np.abs(d[:, 2]) + 0.5
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    x[:, 6:9] = x[:, 0:3] + d * rng.uniform(1.0, 1.9, (n, 1))  # l̄_c = 1.5: both sides
    x[:, 9:12] = rng.uniform(-0.5, 0.5, (n, 3))
    if p_r_on_x_axis:  # then a far goal on +x gives exactly γ = [gamma_max, 0, f_z]
        x[:, 1] -= x[:, 7]
        x[:, 7] = 0.0
    return x


def closed_loop_rate(x, s, goal, V, h=1e-6):
    """∇V(x)·f(x, u(x)) by central differences, u from control.guidance and model.rhs."""
    n = x.shape[0]
    out = np.empty(n)
    for i in range(n):
        _, u = guidance(x[i], goal, s)
        f = rhs(0.0, x[i], u, s)
        e = np.eye(12) * h
        grad = (V(x[i] + e, s) - V(x[i] - e, s)) / (2.0 * h)
        out[i] = grad @ f
    return out


@pytest.mark.parametrize("law", ["gamma", "gamma_h"])
@pytest.mark.parametrize("params", list(PARAM_SETS))
def test_regulation_rate_closed_form_equals_gradient_times_dynamics(law, params):
    """eqn:lyapunovFunction:regulation: V̇ = −wᵀ B w (+ v_H·u_H + v_R·δ) for every state,
    saturated or not, slack or taut. Checks the model (rhs), the law and V together."""
    s = Scenario().with_updates(
        {"controller.law": law, "reference.p_h": [2.0, 1.0, 0.0], **PARAM_SETS[params]}
    )
    rng = np.random.default_rng(1)
    x = random_states(rng, 40)
    goal = np.array(s.reference.p_h)
    err = np.linalg.norm(goal[:2] - x[:, 6:8], axis=1)
    assert np.any(err > s.controller.gamma_max / s.controller.k_h)  # some saturated
    assert np.any(err < s.controller.gamma_max / s.controller.k_h)  # and some not
    numeric = closed_loop_rate(x, s, goal, lyapunov_regulation)
    closed = lyapunov_rate_closed_form(x, s, "regulation")
    np.testing.assert_allclose(numeric, closed, rtol=1e-6, atol=1e-5)


@pytest.mark.parametrize("law", ["gamma", "gamma_h"])
@pytest.mark.parametrize("params", list(PARAM_SETS))
def test_saturated_rate_closed_form_equals_gradient_times_dynamics(law, params):
    """eqn:lyapunovFunction:posCtrlSat:error with f*: V̇ = −w̃ᵀ B w̃ under the constant
    saturated input (thm:stability:posCtrlSat, thm:stability:posCtrlSat:Hvel)."""
    s = Scenario().with_updates(
        {"controller.law": law, "reference.p_h": [1e5, 0.0, 0.0], **PARAM_SETS[params]}
    )
    x = random_states(np.random.default_rng(2), 40, p_r_on_x_axis=True)
    goal = np.array(s.reference.p_h)
    gam = np.array([guidance(xi, goal, s)[0] for xi in x])
    np.testing.assert_allclose(gam, np.tile(saturated_guidance(s), (len(x), 1)), atol=1e-12)
    numeric = closed_loop_rate(x, s, goal, lyapunov_saturated)
    closed = lyapunov_rate_closed_form(x, s, "saturated")
    np.testing.assert_allclose(numeric, closed, rtol=1e-6, atol=1e-5)


def test_papers_literal_saturated_function_has_an_extra_term():
    """With the paper's −lᵀ B_H v* in place of −lᵀ f*, V̇ gains f_z v_R,z (diagonal dampings),
    which is not sign-definite: the reason this module uses the full steady force f*."""
    s = Scenario().with_updates({"reference.p_h": [1e5, 0.0, 0.0]})
    ss = saturated_steady_state(s)
    lin = s.human.B_H @ ss.v_star

    def v_literal(x, s):
        lc = x[..., 6:9] - x[..., 0:3]
        return lyapunov_saturated(x, s) + lc @ ss.f_c - lc @ lin

    x = random_states(np.random.default_rng(3), 10, p_r_on_x_axis=True)
    numeric = closed_loop_rate(x, s, np.array(s.reference.p_h), v_literal)
    extra = numeric - lyapunov_rate_closed_form(x, s, "saturated")
    np.testing.assert_allclose(extra, s.controller.f_z * x[:, 11], rtol=1e-6, atol=1e-5)
    assert extra.max() > 0 > extra.min()


def test_values_zero_at_equilibria_and_nonnegative():
    """V(x̄) = 0 (regulation, with V_0 = f_z²/(2k_c) + l̄_c f_z) and V = 0 on the steady
    trajectory (saturated); both ≥ 0 everywhere."""
    rng = np.random.default_rng(4)
    for params in PARAM_SETS.values():
        for law in ("gamma", "gamma_h"):
            s = Scenario().with_updates({"controller.law": law, **params})
            xbar = regulation_equilibrium(s)
            assert lyapunov_regulation(xbar, s) == pytest.approx(0.0, abs=1e-12)
            ss = saturated_steady_state(s)
            assert lyapunov_saturated(ss.state([3.0, -1.0, 0.0]), s) == pytest.approx(
                0.0, abs=1e-12
            )
            x = random_states(rng, 500)
            assert lyapunov_regulation(x, s).min() > 0.0
            assert lyapunov_saturated(x, s).min() > 0.0
    # The paper's V_0 = f_z²/k_c + 2 l̄_c f_z would leave V(x̄) = f_z²/(2k_c) + l̄_c f_z ≠ 0.
    s = Scenario()
    paper_v0 = s.controller.f_z**2 / s.cable.k_c + 2 * s.cable.l_c * s.controller.f_z
    ours = s.controller.f_z**2 / (2 * s.cable.k_c) + s.cable.l_c * s.controller.f_z
    assert lyapunov_regulation(regulation_equilibrium(s), s) - ours + paper_v0 == pytest.approx(
        ours
    )


def test_position_potential_gradient_is_the_saturated_law():
    """∇P(e) = γ_xy of control.guidance; P is the paper's ½ k_H |e|² when unsaturated."""
    s = Scenario()
    k_h, gmax = s.controller.k_h, s.controller.gamma_max
    rng = np.random.default_rng(5)
    e = rng.uniform(-4.0, 4.0, (50, 2))
    h = 1e-6
    grad = np.stack(
        [
            (position_potential(e + h * d, k_h, gmax) - position_potential(e - h * d, k_h, gmax))
            / (2 * h)
            for d in np.eye(2)
        ],
        axis=1,
    )
    for ei, gi in zip(e, grad, strict=True):
        x = s.initial_state()
        x[6:8] = -ei  # goal at the origin: e_R,xy = −p_R,xy
        gamma, _ = guidance(x, [0.0, 0.0, 0.0], s)
        np.testing.assert_allclose(gi, gamma[:2], atol=1e-7)
    small = e[np.linalg.norm(e, axis=1) * k_h <= gmax]
    np.testing.assert_allclose(
        position_potential(small, k_h, gmax), 0.5 * k_h * np.sum(small**2, axis=1)
    )
    r0 = gmax / k_h  # continuous at the saturation radius
    lo, hi = position_potential([[r0 - 1e-9, 0.0], [r0 + 1e-9, 0.0]], k_h, gmax)
    assert hi - lo == pytest.approx(2e-9 * gmax, rel=1e-3)


CONTINUOUS = {"sim.control_mode": "continuous", "sim.dt": 1e-3}


@pytest.mark.parametrize("law,b_a", [("gamma", 13.0), ("gamma_h", 60.0)])
def test_regulation_function_decreases_along_continuous_runs(law, b_a):
    """Along the paper's ODE (law evaluated in every RK4 stage), V never increases (b_A < 4 b_H
    for Γ_H), and V(t) − V(0) equals the integral of the closed-form rate. The run starts with
    a slack cable, moving bodies and a saturated error, and ends unsaturated (k_H = 5 N/m so
    that the position mode, of rate ≈ k_H/(b_H + b_A), settles within the run)."""
    s = Scenario().with_updates(
        {
            "controller.law": law,
            "robot.b_a": b_a,
            "reference.p_h": [2.0, 1.0, 0.0],
            "initial.v_h": [-0.3, 0.2, 0.0],
            "initial.p_r": [0.5, -0.3, 1.2],
            "initial.v_r": [0.2, 0.0, 0.3],
            "controller.k_h": 5.0,
            "sim.duration": 60.0,
            "sim.record_dt": 0.0,  # every step: the rate is integrated by the trapezoid rule
            **CONTINUOUS,
        }
    )
    res = simulate(s)
    V = lyapunov_regulation(res.x, s)
    dV = np.diff(V)
    assert dV.max() <= 1e-9 * V[0], dV.max()
    assert V[-1] < 0.1 * V[0]
    assert np.any(res.tension == 0.0) and np.any(res.tension > 0.0)
    err = np.linalg.norm(np.array(s.reference.p_h)[:2] - res.p_r[:, :2], axis=1)
    gmax_r = s.controller.gamma_max / s.controller.k_h
    assert err[0] > gmax_r > err[-1]
    rate = lyapunov_rate_closed_form(res.x, s, "regulation")
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(res.t))])
    np.testing.assert_allclose(V - V[0], integral, atol=2e-5 * V[0])


@pytest.mark.parametrize("law,b_a", [("gamma", 13.0), ("gamma_h", 60.0)])
def test_saturated_function_decreases_along_continuous_runs(law, b_a):
    """Theorems thm:stability:posCtrlSat and ...:Hvel: with the input saturated all along (far
    goal, straight walk so γ is constant), V of eqn:lyapunovFunction:posCtrlSat:error is
    non-increasing and tends to zero."""
    s = Scenario().with_updates(
        {
            "controller.law": law,
            "robot.b_a": b_a,
            "reference.p_h": [1000.0, 0.0, 0.0],
            "sim.duration": 80.0,
            "sim.record_every": 20,
            **CONTINUOUS,
        }
    )
    res = simulate(s)
    np.testing.assert_allclose(
        res.gamma, np.tile(saturated_guidance(s), (len(res.t), 1)), atol=1e-12
    )
    V = lyapunov_saturated(res.x, s)
    assert np.diff(V).max() <= 1e-9 * V[0]
    assert V[-1] < 1e-3 * V[0]


def test_gamma_h_above_the_limit_has_increasing_states():
    """thm:stability:velFeedback: with b_A > 4 b_H the matrix B is indefinite, so states with
    V̇ > 0 exist; the closed form and ∇V·f agree there."""
    s = Scenario().with_updates(
        {"controller.law": "gamma_h", "human.b_h": 15.0, "robot.b_a": 100.0}
    )
    B = dissipation_matrix(s)
    lam, vec = np.linalg.eigh(B)
    assert lam[0] < 0 < lam[-1]
    w = vec[:, 0]
    assert abs(w[2]) < 1e-12  # the bad direction is planar: reachable on the ground
    x = regulation_equilibrium(s)
    x[3:6], x[9:12] = 0.2 * w[:3], 0.2 * w[3:]
    closed = lyapunov_rate_closed_form(x, s)
    assert closed == pytest.approx(-lam[0] * 0.04, rel=1e-12)
    assert closed > 0
    numeric = closed_loop_rate(x[None], s, np.array(s.reference.p_h), lyapunov_regulation)
    assert numeric[0] == pytest.approx(closed, rel=1e-6)
    # Below the limit B ≻ 0 (Schur complement B_H − B_A/4, eqn:dampingLyapunov:schurComplement).
    ok = s.with_updates({"robot.b_a": 59.0})
    assert np.linalg.eigvalsh(dissipation_matrix(ok)).min() > 0


def test_rate_rejects_unknown_kind_and_bad_shapes():
    s = Scenario()
    with pytest.raises(ValueError, match="kind"):
        lyapunov_rate_closed_form(s.initial_state(), s, "energy")
    with pytest.raises(ValueError, match=r"\(12,\)"):
        lyapunov_regulation(np.zeros(11), s)
