"""The guidance node's sampled loop (aeroguide.analysis.node_loop): closed-form limits of b_A,
the translation mode, and the spectral radius against the realistic simulator (which runs the
node's own compiled step)."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest
from decay import envelope_rate

from aeroguide.analysis.delay_bounds import min_b_a_pure_delay, rk4_max_b_a
from aeroguide.analysis.linear_loop import operating_points
from aeroguide.analysis.linear_report import b_a_limits
from aeroguide.analysis.linearisation import LoopParams
from aeroguide.analysis.node_loop import node_loop, node_spectrum
from aeroguide.estimation import parse_estimator
from aeroguide.params import Scenario
from aeroguide.realism import PoseSensor, Realism, Sensing, Sensor, Tracking

GRID = {"sim.dt": 0.00125, "sim.control_dt": 0.01}  # the paper's 800 Hz / 100 Hz sensors


def _quiet(force_latency: float = 0.0025, rate: float | None = None) -> Sensing:
    """The default sensors without noise or bias (a forcing, not a stability matter)."""
    r = {} if rate is None else {"rate": rate}
    return Sensing(
        force=Sensor(rate=rate or 800.0, noise_std=0.0, latency=force_latency),
        handle=Sensor(rate=rate or 100.0, noise_std=0.0, latency=0.0 if rate else 0.01),
        robot=PoseSensor(
            **r, position_noise_std=0.0, velocity_noise_std=0.0, position_bias=(0, 0, 0),
            latency=0.0 if rate else 0.01,
        ),
    )  # fmt: skip


@pytest.mark.parametrize("latency", [0.005, 0.01])
def test_lower_limit_is_the_pure_delay_boundary(latency):
    """Vertical cable at Theorem 1's equilibrium, ideal tracking, the force ``latency`` late,
    0.5 ms control: the smallest stable b_A of the lifted loop is the closed-form boundary of
    ``M_A s² + b_A s + k_c e^{−sτ}`` with τ = latency + T/2 (the hold), to 1e-3."""
    dt = 0.0005
    rz = Realism(
        sensing=_quiet(latency, rate=1 / dt),
        tracking=Tracking(mode="ideal"),
        estimator=parse_estimator({"method": "measured"}),
    )
    s = Scenario().with_updates({"sim.dt": dt, "sim.control_dt": dt, "reference.p_h": (0, 0, 0)})
    b_max, b_min = b_a_limits(s, lambda sc: node_spectrum(sc, rz, "regulation"))
    assert b_max is None
    assert b_min == pytest.approx(min_b_a_pure_delay(5.0, 500.0, latency + dt / 2), rel=1e-3)


def test_upper_limit_is_the_node_rk4_step():
    """With the default realism the largest stable b_A is where the node's RK4 reference step
    leaves its stability region, 2.7853 M_A / T."""
    s = Scenario().with_updates(GRID)
    b_max, b_min = b_a_limits(s, lambda sc: node_spectrum(sc, Realism()))
    assert b_max == pytest.approx(rk4_max_b_a(5.0, 0.01), rel=1e-3)
    assert 5.0 < b_min < 13.0  # the paper's 13 kg/s for Γ is just inside


@pytest.mark.parametrize("method", ["savgol", "finite_difference", "kalman", "measured"])
@pytest.mark.parametrize("tracking", ["model", "ideal"])
def test_translation_is_an_exact_eigenvector(method, tracking):
    s = Scenario().with_updates({**GRID, "controller.law": "gamma_h", "robot.b_a": 60.0})
    rz = Realism(estimator=parse_estimator({"method": method}), tracking=Tracking(mode=tracking))
    loop = node_loop([s], rz)
    t = loop.translation[0]
    np.testing.assert_allclose(loop.M[0] @ t, t, atol=1e-9 * np.abs(t).max())
    assert loop.spectrum().eigenvalues.shape[1] == loop.M.shape[1] - 1


def test_a_batch_equals_single_scenarios():
    base = Scenario().with_updates({**GRID, "controller.law": "gamma_h"})
    ss = [base.with_updates({"robot.b_a": b, "human.b_h": h}) for b, h in [(8, 30), (60, 40)]]
    batch = node_spectrum(ss, Realism())
    for i, s in enumerate(ss):
        one = node_spectrum([s], Realism())
        assert batch.radius[i] == pytest.approx(one.radius[0], rel=1e-12)


needs_node_sim = pytest.mark.skipif(
    importlib.util.find_spec("aeroguide.sim.realistic_node") is None,
    reason="needs the realistic simulator that runs the node's step (issue 9, item 1)",
)


def _realistic_rate(s: Scenario, rz: Realism, rate: float, om: float, window=None) -> float:
    """Rate of the felt-force difference between a run off the saturated trajectory by a
    small robot lift and one without (same node start-up, no noise). Growing modes: a 1 µm
    lift, fitted on [3, 20] s, while both runs stay in the linear range."""
    from aeroguide.sim.realistic import simulate_realistic

    x, _ = operating_points(LoopParams.of([s]))
    P = 2 * np.pi / om if om > 1e-6 else 0.25 / abs(rate)
    t1, t2 = window or ((3.0, 20.0) if rate > 0 else (3.0 / abs(rate), 3.0 / abs(rate) + 4 * P))
    runs = []
    for lift in (0.0, 1e-6 if rate > 0 else 0.01):
        x0 = x[0].copy()
        x0[8] += lift
        sc = s.with_updates(
            {
                "sim.duration": t2 + P, "initial.p_h": tuple(x0[0:3]),
                "initial.v_h": tuple(x0[3:6]), "initial.p_r": tuple(x0[6:9]),
                "initial.v_r": tuple(x0[9:12]),
            }
        )  # fmt: skip
        runs.append(simulate_realistic(sc, None, rz, allow_coarse_step=True, allow_unstable=True))
    a, b = runs
    e = np.hypot(b.f_c[:, 0], b.f_c[:, 1]) - np.hypot(a.f_c[:, 0], a.f_c[:, 1])
    return envelope_rate(a.t, e, t1, t2, P)


@needs_node_sim
@pytest.mark.parametrize("law", ["gamma", "gamma_h"])
@pytest.mark.parametrize("b_a", [8.0, 60.0])
def test_spectral_radius_matches_the_realistic_simulator(law, b_a):
    """Default sensors and tracking (noise off), Savitzky–Golay: growth at b_A = 8 kg/s
    (unstable), decay at 60 kg/s, at ``ln ρ / T`` of the slowest mode within 5 %."""
    s = Scenario().with_updates(
        {**GRID, "controller.law": law, "robot.b_a": b_a, "human.b_h": 40.0,
         "reference.p_h": (1e3, 0.0, 0.0)}
    )  # fmt: skip
    rz = Realism(sensing=_quiet())
    sp = node_spectrum([s], rz)
    i = sp.slowest()[0]
    rate, om = sp.rates[0, i], sp.frequency()[0]
    assert (rate > 0) == (b_a == 8.0)
    assert _realistic_rate(s, rz, rate, om) == pytest.approx(rate, rel=0.05)


@needs_node_sim
@pytest.mark.parametrize("law", ["gamma", "gamma_h"])
def test_min_stable_b_a_separates_realistic_runs(law):
    """0.9× the smallest stable b_A grows, 1.1× decays, in the realistic simulator (the
    envelope of a 1 µm perturbation over [3, 20] s)."""
    s = Scenario().with_updates(
        {**GRID, "controller.law": law, "human.b_h": 40.0, "reference.p_h": (1e3, 0.0, 0.0)}
    )
    rz = Realism(sensing=_quiet())
    _, b_min = b_a_limits(s, lambda sc: node_spectrum(sc, rz))
    for f, grows in ((0.9, True), (1.1, False)):
        sc = s.with_updates({"robot.b_a": f * b_min})
        sp = node_spectrum([sc], rz)
        rate = sp.rates[0].max()  # the boundary mode is the fastest-growing one
        om = np.abs(np.angle(sp.eigenvalues[0, np.argmax(sp.rates[0])])) / 0.01
        assert (rate > 0) == grows
        sim = _realistic_rate(sc, rz, 1.0, om, window=(3.0, 20.0))
        assert (sim > 0) == grows
