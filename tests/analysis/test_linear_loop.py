"""Exact linear stability of the ideal loop (aeroguide.analysis.linear_loop): the eigenvalues
against independent tools (central differences of the compiled model, scipy.signal's ZOH
discretisation), the closed forms of aeroguide.analysis.settling against the eigenvalues, and
the sampled spectral radius and dominant time constant against simulations."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal
from decay import envelope_rate, shift_rate

from aeroguide.analysis.linear_loop import (
    IDEAL_AXES,
    IDEAL_POSITIONS,
    ideal_loop,
    operating_points,
    spectrum,
    spectrum_of,
    translation,
)
from aeroguide.analysis.linearisation import LoopParams, jacobians
from aeroguide.analysis.settling import settling_estimate
from aeroguide.analysis.theory import regulation_equilibrium, saturated_steady_state
from aeroguide.control.guidance import guidance
from aeroguide.model.system import rhs
from aeroguide.params import Scenario
from aeroguide.sim import simulate

REDUCED = [0, 1, 3, 4, 6, 7, 8, 9, 10, 11]  # [p_H,xy, v_H,xy, p_R, v_R] of the 12-state


def _scenario(law, b_a, b_h=40.0, **extra):
    return Scenario().with_updates(
        {"controller.law": law, "robot.b_a": b_a, "human.b_h": b_h, **extra}
    )


def _fd_closed_loop(s: Scenario, x: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Closed loop by central differences of the compiled rhs and law (no jacobians())."""
    goal = s.reference.goals[0]
    a = np.zeros((12, 12))
    for i in range(12):
        e = np.zeros(12)
        e[i] = h
        up, um = guidance(x + e, goal, s)[1], guidance(x - e, goal, s)[1]
        a[:, i] = (rhs(0, x + e, up, s) - rhs(0, x - e, um, s)) / (2 * h)
    return a[np.ix_(REDUCED, REDUCED)]


@pytest.mark.parametrize("law,b_a", [("gamma", 13.0), ("gamma_h", 60.0), ("gamma_h", 320.0)])
@pytest.mark.parametrize("point", ["saturated", "regulation"])
def test_continuous_eigenvalues_match_an_independent_linearisation(law, b_a, point):
    """scipy.signal's poles of the closed loop by central differences of the compiled model
    equal our spectrum (the translation mode, λ = 0, is the one extra pole on the
    saturated trajectory)."""
    s = _scenario(law, b_a)
    x = (
        saturated_steady_state(s).state()
        if point == "saturated"
        else regulation_equilibrium(s, s.reference.goals[0])
    )
    p = LoopParams.of([s])
    x_ours, _ = operating_points(p, point)
    np.testing.assert_allclose(x_ours[0], x, atol=1e-12)
    a_cl = _fd_closed_loop(s, x)
    _, den = scipy.signal.ss2tf(a_cl, np.ones((10, 1)), np.ones((1, 10)), np.zeros((1, 1)))
    poles = np.roots(den)
    ours = spectrum_of([s], "continuous", point).eigenvalues[0]
    if point == "saturated":
        i0 = np.argmin(np.abs(poles))
        assert abs(poles[i0]) < 1e-6  # the motion along the goal direction
        poles = np.delete(poles, i0)
    assert len(ours) == len(poles)
    for lam in ours:  # each of ours is one of scipy's, to the differencing error
        assert np.min(np.abs(poles - lam)) < 1e-5 * max(1.0, abs(lam))


@pytest.mark.parametrize("law,b_a,T", [("gamma", 13.0, 0.01), ("gamma_h", 180.0, 0.05)])
def test_zoh_lifting_equals_scipy_cont2discrete(law, b_a, T):
    s = _scenario(law, b_a, **{"sim.control_dt": T, "sim.dt": T / 10})
    p = LoopParams.of([s])
    x, _ = operating_points(p)
    A, B, K = jacobians(p, x)
    ad, bd, *_ = scipy.signal.cont2discrete((A[0], B[0], np.eye(10), 0.0), T, method="zoh")
    np.testing.assert_allclose(ideal_loop(p, x, "zoh", T)[0], ad + bd @ K[0], atol=1e-12)


def test_translation_is_an_exact_eigenvector_and_is_removed():
    s = _scenario("gamma_h", 60.0, **{"reference.p_h": (3.0, 4.0, 0.0)})
    p = LoopParams.of([s])
    x, _ = operating_points(p)
    d = np.array([[0.6, 0.8]])
    M = ideal_loop(p, x, "continuous")
    t = translation(IDEAL_POSITIONS, d)
    np.testing.assert_allclose(M[0] @ t[0], 0.0, atol=1e-12)
    sp = spectrum(M, IDEAL_AXES, t, d, False)
    full = np.linalg.eigvals(M[0])
    assert len(sp.eigenvalues[0]) == 9 and np.min(np.abs(full)) < 1e-9
    assert np.all(np.abs(sp.eigenvalues[0]) > 1e-6)
    # the slow heading mode is lateral, the felt-force mode in the plane of the motion
    lat = sp.lateral[0] > 0.5
    assert lat.any() and (~lat).any()


@pytest.mark.parametrize("b_a", [60.0, 180.0, 500.0])
@pytest.mark.parametrize("b_h", [20.0, 40.0, 80.0])
def test_closed_forms_of_the_dominant_time_constant(b_a, b_h):
    """settling's closed forms against the exact in-plane slowest mode: Γ_H's
    τ = b_A L/‖f_c‖ within 2 %, Γ's two-state root (human inertia kept) within 5 % (where
    the robot's M_A/b_A and, under Γ_H, the human's own m_H/b_H are short against τ)."""
    for law, tol in (("gamma_h", 0.02), ("gamma", 0.05)):
        s = _scenario(law, b_a, b_h)
        exact = spectrum_of([s]).time_constant()[0]
        assert settling_estimate(s).tau_quasi_static == pytest.approx(exact, rel=tol)


def _perturbed_rate(s: Scenario, point: str, dx, t1: float, t2: float, P: float, fit=shift_rate):
    p = LoopParams.of([s])
    x, _ = operating_points(p, point)
    s = s.with_updates({"sim.duration": t2 + P})
    a = simulate(s, x[0], allow_coarse_step=True, allow_unstable=True)
    b = simulate(s, x[0] + dx, allow_coarse_step=True, allow_unstable=True)
    e = np.hypot(b.f_c[:, 0], b.f_c[:, 1]) - np.hypot(a.f_c[:, 0], a.f_c[:, 1])
    e = e + (b.f_c[:, 2] - a.f_c[:, 2]) * (point == "regulation")
    return fit(a.t, e, t1, t2, P)


@pytest.mark.parametrize(
    "law,b_a,b_h", [("gamma", 13.0, 40.0), ("gamma", 60.0, 40.0), ("gamma_h", 60.0, 40.0)]
)
def test_sampled_decay_rate_matches_the_zoh_simulation(law, b_a, b_h):
    """A 1 cm lift of the robot off the saturated trajectory decays in the ideal simulator
    (``control_mode="zoh"``, 10 ms) at the rate of the slowest in-plane mode, within 5 %."""
    s = _scenario(
        law, b_a, b_h, **{"sim.control_dt": 0.01, "sim.dt": 1e-3, "reference.p_h": (1e3, 0, 0)}
    )
    sp = spectrum_of([s], "zoh")
    i = sp.slowest()[0]
    rate, om = sp.rates[0, i], sp.frequency()[0]
    P = 2 * np.pi / om if om > 1e-6 else -1.0 / rate
    dx = np.zeros(12)
    dx[8] = 0.01
    sim = _perturbed_rate(s, "saturated", dx, -3.0 / rate, -3.0 / rate + 2 * P, P)
    assert sim == pytest.approx(rate, rel=0.05)


def test_sampled_growth_rate_matches_the_zoh_simulation():
    """Near the goal (Theorem 1's equilibrium, a stiff unsaturated Γ) held over too long a
    control period: the spectral radius exceeds 1 and a 1 µm perturbation grows in the
    simulator at ln ρ / T within 5 %."""
    s = Scenario().with_updates(
        {
            "controller.k_h": 200.0, "controller.gamma_max": 1000.0,
            "reference.p_h": [1.0, 0.0, 0.0], "sim.control_dt": 0.2, "sim.dt": 0.002,
        }
    )  # fmt: skip
    sp = spectrum_of([s], "zoh", "regulation")
    assert not sp.stable[0]
    i = np.argmax(sp.rates[0])
    rate, om = sp.rates[0, i], abs(np.angle(sp.eigenvalues[0, i])) / 0.2
    P = 2 * np.pi / om if om > 1e-6 else 1.0 / rate
    dx = np.zeros(12)
    dx[6] = 1e-6
    t2 = np.log(1e4) / rate  # still tiny (≤ 1 cm) at the end
    sim = _perturbed_rate(s, "regulation", dx, 0.3 * t2, t2, P, envelope_rate)
    assert sim == pytest.approx(rate, rel=0.05)


@pytest.mark.parametrize("law", ["gamma", "gamma_h"])
@pytest.mark.parametrize("b_a,b_h,f_z", [(15.0, 40.0, 5.0), (60.0, 30.0, 10.0), (120.0, 40.0, 5.0)])
def test_dominant_time_constant_predicts_the_felt_force_decay_from_rest(law, b_a, b_h, f_z):
    """Start from rest (the issue's runs): the tail of the felt-force error decays with the
    dominant in-plane time constant of the sampled linear model, within 10 %."""
    from aeroguide.analysis.linear_report import linear_report

    s = _scenario(
        law, b_a, b_h,
        **{"controller.f_z": f_z, "reference.p_h": (1e3, 0, 0), "sim.dt": 2e-3},
    )  # fmt: skip
    rep = linear_report(s)
    tau, om = rep.dominant_time_constant_s, rep.dominant_frequency_rad_s
    P = 2 * np.pi / om if om > 1e-6 else tau
    t1 = max(3 * tau, rep.settling_time_s or 0.0)
    res = simulate(s.with_updates({"sim.duration": t1 + 2 * P}), allow_coarse_step=True)
    assert res.t[-1] >= t1 + 2 * P - 1e-6
    f_star = saturated_steady_state(s).felt_force_planar
    e = np.hypot(res.f_c[:, 0], res.f_c[:, 1]) - f_star
    assert -1.0 / shift_rate(res.t, e, t1, t1 + 2 * P, P) == pytest.approx(tau, rel=0.10)


@pytest.mark.parametrize("goal", [(10.0, 0.0, 0.0), (6.0, -8.0, 0.0)])
def test_split_eigenvalues_equal_those_of_the_whole_quotient(goal):
    # the in-plane/lateral split (module notes, "Computation") against the eigenvectors of
    # the whole quotient, node loops of the default realism; a coupled B_A takes the whole path
    from aeroguide.analysis.linear_loop import _whole
    from aeroguide.analysis.node_loop import node_loop
    from aeroguide.realism import Realism

    base = Scenario().with_updates(
        {"sim.dt": 0.00125, "sim.control_dt": 0.01, "reference.p_h": list(goal)}
    )
    sc = [
        base.with_updates({"controller.law": law, "robot.b_a": b_a, "human.b_h": b_h})
        for law in ("gamma", "gamma_h")
        for b_a in (5.0, 60.0, 1500.0)
        for b_h in (20.0, 45.0)
    ]
    coupled = [[60.0, 15.0, 0.0], [15.0, 60.0, 0.0], [0.0, 0.0, 60.0]]
    sc.append(base.with_updates({"robot.b_a": coupled}))
    loop = node_loop(sc, Realism())
    sp = loop.spectrum()
    xs = np.flatnonzero(loop.axes == 0)
    lam, share = _whole(loop.M, xs, xs + 1, loop.translation, loop.direction, True)
    whole = type(sp)(lam, share, True, sp.period)
    # the modes that matter; near 0 the estimator's shift register is a Jordan block whose
    # computed eigenvalues scatter by rounding (ε^(1/14) ≈ 0.08) in either computation
    for k in range(len(sc)):
        a, b = (np.sort_complex(v[np.abs(v) > 0.3]) for v in (sp.eigenvalues[k], lam[k]))
        assert a.shape == b.shape and np.allclose(a, b, atol=1e-9)
        big = np.abs(lam[k]) > 0.3
        assert np.isclose(sp.lateral[k, np.abs(sp.eigenvalues[k]) > 0.3].sum(), share[k, big].sum())
    assert np.allclose(sp.radius, whole.radius, rtol=1e-12)
    assert np.allclose(sp.time_constant(), whole.time_constant(), rtol=1e-9)
    assert (sp.stable == whole.stable).all() and (~sp.stable).any() and sp.stable.any()
