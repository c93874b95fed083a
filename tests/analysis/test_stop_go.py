"""The reactive subject in the exact node loop (aeroguide.analysis.subject_loop, stop_go)
against the realistic simulator with that subject (issue 10, item 6)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize
import scipy.signal
from decay import envelope_rate

from aeroguide.analysis.linearisation import LoopParams
from aeroguide.analysis.node_loop import node_spectrum
from aeroguide.analysis.stop_go import classify, least_damped, subject_modes
from aeroguide.analysis.subject_loop import reaction_steps, reactive_subjects, walk_points
from aeroguide.experiments.reproduce import ReproduceConfig
from aeroguide.realism import PoseSensor, Realism, Sensing, Sensor, Subject
from aeroguide.realism.subject_model import subject_reaction_steps
from aeroguide.sim.realistic import simulate_realistic

CFG = ReproduceConfig()
BASE = CFG.base_scenario().with_updates({"controller.law": "gamma", "sim.metrics_window": 20.0})
QUIET = Realism(
    sensing=Sensing(
        force=Sensor(rate=800.0, noise_std=0.0, bias=(0, 0, 0), latency=0.0025),
        handle=Sensor(rate=100.0, noise_std=0.0, bias=(0, 0, 0), latency=0.01),
        robot=PoseSensor(position_noise_std=0.0, velocity_noise_std=0.0, position_bias=(0, 0, 0)),
    )
)  # the reproduction's sensors without noise or bias: a clean perturbation


def linear_subject(v: float, **kw) -> Subject:
    """The nominal subject with only what the linear model has (no oscillation detector, no
    gait ripple)."""
    kw = {"reaction_delay": 0.2, **kw}
    return Subject(m_h=75.0, b_h=CFG.gamma_xy / v, v_target=v, stiffening=0.0, slowing=0.0,
                   gait_ratio=0.0, **kw)  # fmt: skip


def test_reaction_steps_round_as_the_simulator_does():
    for d in (0.0, 0.2, 0.20063, 0.2038, 0.5):
        sub = linear_subject(0.1, reaction_delay=d)
        assert reaction_steps(sub, BASE.sim.dt) == subject_reaction_steps(sub, BASE.sim.dt)


def test_walk_point_is_the_closed_form_of_the_saturated_walk():
    # eqn:cableForce_posCtrlSat: under Γ the felt force is γ − b_A v̄ and, with
    # b_H = ‖γ‖/v̄, the subject pushes b_A v̄ (K*); under Γ_H it pushes nothing
    subs = [linear_subject(0.1), linear_subject(0.2), linear_subject(0.2)]
    sc = [BASE.with_updates({"robot.b_a": 13.0})] * 2
    sc.append(BASE.with_updates({"controller.law": "gamma_h", "robot.b_a": 60.0}))
    sc, rs = reactive_subjects(sc, subs, BASE.sim.dt)
    x, ok, push, felt, why = walk_points(
        LoopParams.of(sc), rs.v_bar, rs.k_keep, rs.oral, rs.f_perceive
    )
    assert ok.all() and why == ["", "", ""]
    np.testing.assert_allclose(felt, [3.0 - 1.3, 3.0 - 2.6, 3.0], rtol=1e-12)
    np.testing.assert_allclose(push, [1.3, 2.6, 0.0], atol=1e-12)
    np.testing.assert_allclose(x[:, 3], [0.1, 0.2, 0.2])  # the walk is at v̄ (oral feedback)


def _multipliers(scenario, subject) -> np.ndarray:
    lam = node_spectrum([scenario], QUIET, vectors=False, subjects=[subject]).eigenvalues[0]
    return np.sort_complex(lam[np.abs(lam) > 1e-3])  # the shift registers' zeros left out


def test_delay_line_drops_out_when_the_push_vanishes():
    # under Γ_H the nominal subject pushes nothing (K* = 0): the delayed felt force has no
    # linear effect, so the eigenvalues cannot depend on the reaction delay
    s = BASE.with_updates({"controller.law": "gamma_h", "robot.b_a": 60.0})
    a, b = (_multipliers(s, linear_subject(0.1, reaction_delay=d)) for d in (0.0125, 0.05))
    assert len(a) == len(b) > 40
    np.testing.assert_allclose(a, b, atol=1e-6)  # eig's error on the shift registers' cluster
    # under Γ (K* = b_A v̄ ≠ 0) it does
    g = BASE.with_updates({"robot.b_a": 13.0})
    a, b = (_multipliers(g, linear_subject(0.2, reaction_delay=d)) for d in (0.0125, 0.05))
    assert len(a) != len(b) or np.abs(a - b).max() > 1e-3


@pytest.mark.parametrize(("b_a", "window"), [(9.0, (8.0, 28.0)), (13.0, (3.0, 15.0))])
def test_cable_bounce_rate_matches_simulation_with_a_reactive_subject(b_a, window):
    # the least damped mode under Γ at and near Table I's b_A: the robot bouncing on the cable
    # (≈ 10.6 rad/s); growing at 9 kg/s, decaying at 13 kg/s
    s = BASE.with_updates({"robot.b_a": b_a, "sim.duration": 30.0})
    sub = linear_subject(0.1)
    sp = node_spectrum([s], QUIET, subjects=[sub])
    _, zeta, omega, rate = least_damped(sp.eigenvalues, sp.period)
    assert zeta[0] < 0.1 and 10.0 < omega[0] < 11.0
    r = simulate_realistic(s, sub, QUIET, record_every=8, allow_unstable=True)
    t, ten = r.t, r.signal("tension")
    f = omega[0] / (2 * np.pi)
    b, a = scipy.signal.butter(2, [0.6 * f, 1.5 * f], btype="band", fs=1.0 / (t[1] - t[0]))
    band = scipy.signal.filtfilt(b, a, ten - ten.mean())
    sim = envelope_rate(t, band, *window, 2 * np.pi / omega[0])
    assert sim == pytest.approx(rate[0], rel=0.05)


def test_subjects_delayed_lateral_mode_matches_simulation():
    # the mode the reaction delay acts on: the subject's push turned by the delayed felt
    # force (gain K*/‖f*‖ = b_A v̄/(γ − b_A v̄) = 6.5 here). Without oral feedback the walk
    # settles within seconds, so a lateral offset of the robot at t = 0 excites it at the walk
    s = BASE.with_updates(
        {"robot.b_a": 13.0, "sim.duration": 50.0,
         "initial.p_r": tuple(BASE.initial_state()[6:9] + np.array([0.0, 0.3, 0.0]))}
    )  # fmt: skip
    sub = linear_subject(0.2, tau_oral=None)
    sp = node_spectrum([s], QUIET, subjects=[sub])
    _, zeta, omega, rate = least_damped(sp.eigenvalues, sp.period, sp.lateral > 0.5)
    assert 0.2 < zeta[0] < 0.8  # well damped
    r = simulate_realistic(s, sub, QUIET, record_every=8, allow_unstable=True)
    t, fy = r.t, r.signal("f_c")[:, 1]
    k = (t > 8.0) & (t < 45.0)

    def mode(t, amp, sig, om, ph, c0, c1):  # the mode plus the slow heading drift
        return amp * np.exp(sig * (t - 8.0)) * np.cos(om * t + ph) + c0 + c1 * t

    fits = []
    for ph in (0.0, 1.5, 3.0, 4.5):
        p0 = [0.1, rate[0], omega[0], ph, 0.0, 0.0]
        p, _ = scipy.optimize.curve_fit(mode, t[k], fy[k], p0=p0, maxfev=20000)
        fits.append((np.sum((mode(t[k], *p) - fy[k]) ** 2), p[1]))
    assert min(fits)[1] == pytest.approx(rate[0], rel=0.05)
    assert r.signal("cue_gate")[k].min() == 1.0  # walking throughout: the linear regime


def test_stop_and_go_region_is_the_force_level_not_a_linear_mode():
    # the region claim of docs/stability.md, with the reproduction's full reactive subject
    # (gait ripple, oscillation detector): at Table I's b_A = 13 kg/s the loop has a lightly
    # damped mode (the bounce) but the subject walks on; where the steady felt force
    # γ − b_A v̄ is below the stop threshold there is no steady walk and it stops and goes
    pts = [(0.1, 13.0), (0.1, 27.5)]
    up = {"sim.duration": 160.0, "sim.metrics_window": 80.0}  # the reproduction's window
    sc = [BASE.with_updates({"robot.b_a": b, **up}) for _, b in pts]
    full = [linear_subject(v).model_copy(update={"stiffening": 1.0, "slowing": 0.3,
                                                 "gait_ratio": 0.2}) for v, _ in pts]  # fmt: skip
    modes = subject_modes(sc, CFG.realism, [linear_subject(v) for v, _ in pts])
    assert classify(modes) == ["light", "no walk"]
    assert "stop threshold" in modes["why"][1]
    cycles = [
        simulate_realistic(s, u, CFG.realism, record_every=8).metrics["stop_and_go_cycles"]
        for s, u in zip(sc, full, strict=True)
    ]
    assert cycles[0] == 0 and cycles[1] >= 2
