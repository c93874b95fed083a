"""The realistic loop: reduction to the paper's model, the delay of the velocity estimate in
the loop, determinism, and the subject model."""

import numpy as np
import pytest

from aeroguide import Scenario, simulate
from aeroguide.analysis.theory import saturated_steady_state
from aeroguide.estimation import (
    FiniteDifference,
    FiniteDifferenceVelocity,
    Kalman,
    SavitzkyGolay,
    SavitzkyGolayVelocity,
)
from aeroguide.experiments.reproduce import ReproduceConfig, build_runs
from aeroguide.realism import Realism, Sensing, Sensor, Subject, Tracking
from aeroguide.sim.realistic import simulate_realistic, simulate_realistic_batch
from aeroguide.sim.realistic_result import REALISTIC_METRIC_NAMES, RealisticRun

DT = 0.00125
PAPER_MODEL = {
    "subjects": "passive",
    "realism.sensing.mode": "ideal",
    "realism.estimator.method": "measured",
    "realism.tracking.mode": "ideal",
    "duration": 40.0,
    "window": 10.0,
    "n_subjects": 1,
}


def test_paper_model_steady_states_equal_theorems_2_and_5():
    """Ideal sensing, ideal tracking, passive subject: the experiment's steady states are those
    of Theorems thm:stability:posCtrlSat (eqn:cableForce_posCtrlSat) and
    thm:stability:posCtrlSat:Hvel (eqn:cableForce_posCtrlHVelSat) within 1%."""
    cfg = ReproduceConfig().with_updates(PAPER_MODEL)
    info, runs = build_runs(cfg)
    results = simulate_realistic_batch(runs, record_every=80, allow_unstable=True)  # b_A ≥ 4 b_H
    for d, run, res in zip(info, runs, results, strict=True):
        s = run.scenario.with_updates({"human.b_h": d["b_h_subject"], "human.m_h": 70.0})
        ss = saturated_steady_state(s)
        m = res.metrics
        assert m["human_speed_mean"] == pytest.approx(ss.human_speed, rel=0.01), d
        assert m["cable_force_planar_mean"] == pytest.approx(ss.felt_force_planar, rel=0.01), d
        assert m["force_error_mean"] == pytest.approx(ss.force_error, abs=0.01 * 3.0), d
        assert m["slack_fraction"] == 0.0


def test_ideal_realism_matches_the_ideal_simulator():
    s = Scenario().with_updates(
        {"sim.duration": 20.0, "sim.dt": DT, "controller.law": "gamma_h", "robot.b_a": 60.0,
         "human.b_h": 25.0}
    )  # fmt: skip
    ideal = simulate(s).metrics
    real = simulate_realistic(s, None, Realism.ideal(), record_every=100).metrics
    for k in ideal:
        assert real[k] == pytest.approx(ideal[k], rel=2e-3, abs=1e-4), k


GAIT = Subject(m_h=70.0, b_h=15.0, gait_ratio=0.3, step_frequency=0.5)  # passive walker, ripple
WALK = Scenario().with_updates(
    {"sim.duration": 30.0, "sim.dt": DT, "sim.control_dt": 0.01, "controller.law": "gamma_h",
     "robot.b_a": 40.0, "reference.p_h": (60.0, 0.0, 0.0)}
)  # fmt: skip
CLEAN = Sensing(
    force=Sensor(rate=800.0, noise_std=0.0),
    handle=Sensor(rate=100.0, noise_std=0.0, latency=0.02),
)


def _measured_delay(res, period, latency_steps):
    """Delay [s] of the law's v_H behind the true handle velocity, at the update instants."""
    k = np.arange(latency_steps + 40 * period, res.t.size, period)
    est = res.v_h_est[k, 0]
    t = res.t
    taus = np.arange(0.0, 0.2, DT / 4)
    err = [np.mean((est - np.interp(t[k] - tau, t, res.v_h[:, 0])) ** 2) for tau in taus]
    return taus[int(np.argmin(err))]


@pytest.mark.parametrize(
    ("estimate", "theory"),
    [
        (SavitzkyGolay(window=15, order=1),
         SavitzkyGolayVelocity(15, 1, 0.01).delay()),
        (SavitzkyGolay(window=9, order=1),
         SavitzkyGolayVelocity(9, 1, 0.01).delay()),
        (FiniteDifference(tau=0.0), FiniteDifferenceVelocity(0.0, 0.01).delay()),
    ],
)  # fmt: skip
def test_estimator_in_loop_delay(estimate, theory):
    """In the loop, v_H reaches the law with the estimator's group delay (linear phase for
    SG order 1 and the raw difference) plus the handle latency."""
    res = simulate_realistic(WALK, GAIT, Realism(sensing=CLEAN, estimator=estimate))
    expected = theory + 0.02
    assert res.effective["estimator_delay"] == pytest.approx(theory)
    assert _measured_delay(res, 8, 16) == pytest.approx(expected, abs=DT)


def test_kalman_in_loop_tracks_the_velocity():
    res = simulate_realistic(WALK, GAIT, Realism(estimator=Kalman()))
    # no estimate before the second handle sample reaches the node (one position gives no
    # velocity): sampled at 10 ms, available 10 ms later
    first = res.t >= 0.02
    assert np.isnan(res.v_h_est[~first]).all() and np.all(np.isfinite(res.v_h_est[first]))
    assert res.metrics["velocity_estimate_rmse"] < 0.05


def test_determinism_and_seed():
    runs = [RealisticRun(WALK.with_updates({"sim.duration": 5.0, "sim.seed": s}), GAIT)
            for s in (1, 1, 2)]  # fmt: skip
    a, b, c = simulate_realistic_batch(runs)
    np.testing.assert_array_equal(a.f_meas, b.f_meas)
    np.testing.assert_array_equal(a.p_h, b.p_h)
    assert not np.array_equal(a.f_meas, c.f_meas)
    single = simulate_realistic(runs[0].scenario, GAIT)
    np.testing.assert_array_equal(single.v_h_est, a.v_h_est)
    assert set(a.metrics) == set(REALISTIC_METRIC_NAMES)


def test_slack_cable_makes_a_reactive_subject_stop():
    """Without a perceived cue (cable slack) a reactive subject brakes; a passive one coasts
    with its time constant m_H / b_H."""
    s = WALK.with_updates(
        {"sim.duration": 2.0, "controller.law": "gamma", "controller.gamma_max": 0.01,
         "initial.v_h": (0.3, 0.0, 0.0), "initial.p_r": (-0.3, 0.0, 0.5)}
    )  # fmt: skip
    sub = Subject(m_h=70.0, b_h=15.0, v_target=0.3, tau_stop=0.5, reaction_delay=0.1)
    r = simulate_realistic(s, sub, Realism.ideal())
    p = simulate_realistic(s, Subject.passive(15.0, m_h=70.0), Realism.ideal())
    early = r.t <= 1.0
    assert r.tension[early].max() == 0.0 and p.tension[early].max() == 0.0
    k = np.searchsorted(r.t, 1.0)
    assert r.speed[k] < 0.06  # braked within about 2 tau_stop
    assert p.speed[k] == pytest.approx(0.3 * np.exp(-15.0 / 70.0), rel=1e-3)
    assert r.cue_gate[k] == 0.0


def test_tracking_model_follows_a_constant_velocity_reference():
    """The second-order tracking model has no steady error on a constant-velocity reference."""
    s = WALK.with_updates({"sim.duration": 30.0})
    r = simulate_realistic(s, GAIT.model_copy(update={"gait_ratio": 0.0}),
                           Realism(sensing=Sensing(mode="ideal"), tracking=Tracking()))  # fmt: skip
    tail = r.t > 25.0
    assert np.abs(r.p_v[tail] - r.p_ref[tail]).max() < 1e-3


def test_model_error_delta_shifts_the_steady_force():
    """With a constant model error δ (eqn:closedLoopSystemDynPassivity) Γ_H renders
    f_c = γ + δ (analysis.theory.saturated_steady_state)."""
    s = Scenario().with_updates(
        {"sim.duration": 40.0, "sim.dt": DT, "controller.law": "gamma_h", "robot.b_a": 60.0,
         "human.b_h": 30.0, "robot.delta": (0.4, 0.0, 0.0), "reference.p_h": (100.0, 0, 0),
         "sim.metrics_window": 5.0}
    )  # fmt: skip
    ss = saturated_steady_state(s)
    s = s.with_updates({"initial.p_r": tuple(ss.cable_vector.tolist())})  # start inclined
    m = simulate_realistic(s, None, Realism.ideal(), record_every=400).metrics
    assert ss.felt_force_planar == pytest.approx(3.4)
    assert m["cable_force_planar_mean"] == pytest.approx(ss.felt_force_planar, rel=0.01)
    assert m["human_speed_mean"] == pytest.approx(ss.human_speed, rel=0.01)


def test_metric_definitions_match_the_analysis_functions():
    """The loop's sums use the definitions of aeroguide.analysis.metrics."""
    from aeroguide.analysis.metrics import near_zero_force_fraction, steady_metrics

    s = WALK.with_updates({"sim.duration": 10.0, "sim.metrics_window": 4.0,
                           "controller.law": "gamma", "robot.b_a": 13.0})  # fmt: skip
    sub = Subject(m_h=70.0, b_h=15.0, v_target=0.2, gait_ratio=0.2, step_frequency=0.7)
    r = simulate_realistic(s, sub, f_near=1.0)
    sel = r.t >= r.t[-1] - 4.0 - 1e-9
    ref = steady_metrics(r.t, r.v_h, r.f_c, r.gamma, r.tension, window=4.0)
    for k, v in ref.items():
        assert r.metrics[k] == pytest.approx(v, rel=1e-9, abs=1e-12), k
    f_xy = np.hypot(r.f_c[sel, 0], r.f_c[sel, 1])
    assert r.metrics["near_zero_force_fraction"] == near_zero_force_fraction(f_xy, 1.0)


def _start_at_desired_force(s):
    """The reproduction's start: the taut cable gives the standing human f_c = γ."""
    f = np.array([s.controller.gamma_max, 0.0, s.controller.f_z])
    p_r = f / np.linalg.norm(f) * (s.cable.l_c + np.linalg.norm(f) / s.cable.k_c)
    return s.with_updates({"initial.p_r": tuple(float(v) for v in p_r), "initial.p_h": (0, 0, 0)})


def test_oscillation_detector_starts_at_rest():
    """Before t = 0 the subject stood still feeling the initial force, so a steady 3 N pull at
    t = 0 is no oscillation: no stiffening and no slowing at the start (a detector starting
    from 0 N read the pull as a 0.9 N oscillation at 0.2 s and slowed the subject by 30 %)."""
    s = _start_at_desired_force(WALK.with_updates({"sim.duration": 0.5}))
    sub = Subject(m_h=75.0, b_h=30.0, v_target=0.1, reaction_delay=0.0)
    r = simulate_realistic(s, sub, Realism.ideal())
    k = np.searchsorted(r.t, 0.2)
    assert r.force_rms[k] < 0.1 and r.extra_damping[k] < 0.1 * 30.0
    assert r.target_speed[k] == pytest.approx(0.1, rel=0.03)


def test_oral_feedback_closes_the_pace_error_with_its_time_constant():
    """k_oral = (1 + b_H/k_keep)/τ_oral: under Γ (f_c = γ − b_A v) the speed error decays with
    the slow root of m_H s² + (b_H + b_A + k_keep) s + (b_H + k_keep)/τ_oral (PI speed keeping
    on eqn:humanModel); τ_oral itself for b_A → 0. No gait, reaction or stiffening. Within
    10 %: the admittance and cable (τ ≈ b_A‖l_c‖/‖f_c‖ ≈ 3 s) lag f_c behind γ − b_A v."""
    m, b_h, b_a, tau_keep, tau_oral = 75.0, 30.0, 13.0, 1.5, 10.0
    s = _start_at_desired_force(WALK.with_updates(
        {"sim.duration": 45.0, "controller.law": "gamma", "robot.b_a": b_a}))  # fmt: skip
    sub = Subject(m_h=m, b_h=b_h, v_target=0.1, tau_keep=tau_keep, tau_oral=tau_oral,
                  reaction_delay=0.0, stiffening=0.0, slowing=0.0)  # fmt: skip
    r = simulate_realistic(s, sub, Realism.ideal())
    k = m / tau_keep
    slow = np.roots([m, b_h + b_a + k, (b_h + k) / tau_oral]).real.max()
    sel = (r.t > 15.0) & (r.t < 40.0)
    err = np.abs(r.speed[sel] - 0.1)
    tau_fit = -1.0 / np.polyfit(r.t[sel], np.log(err), 1)[0]
    assert tau_fit == pytest.approx(-1.0 / slow, rel=0.1)
    assert -1.0 / slow < 1.2 * tau_oral  # the old gain 1/τ_oral gave 1.8 τ_oral here


def test_without_a_trajectory_the_window_samples_and_metrics_are_the_trajectorys():
    # two runs with different windows and seeds in one batch: the kept samples are those of
    # the trajectory from the earliest window on (window start not a multiple of the period)
    s = WALK.with_updates({"sim.duration": 6.0, "sim.record_dt": 0.01})
    windows = [{"sim.metrics_window": 2.30375}, {"sim.metrics_window": 1.0, "sim.seed": 4}]
    runs = [RealisticRun(s.with_updates(w), GAIT) for w in windows]
    full = simulate_realistic_batch(runs, record_every=8)
    lean = simulate_realistic_batch(runs, record_every=8, trajectory=False)
    for a, b in zip(full, lean, strict=True):
        assert a.metrics == b.metrics
        assert a.convergence.flags == b.convergence.flags
        assert b.t.size < a.t.size / 2
        keep = a.t >= b.t[0]
        np.testing.assert_array_equal(a.t[keep], b.t)
        np.testing.assert_array_equal(a.v_h[keep], b.v_h)
        np.testing.assert_array_equal(a.final_state, b.final_state)
    assert lean[0].t[0] <= 6.0 - 2.30375 < lean[0].t[0] + 8 * DT  # 2957 steps


@pytest.mark.parametrize("segment", [1, 97, 10**9])
def test_a_run_is_the_same_in_any_segments_of_steps(monkeypatch, segment):
    # the loop runs in segments carrying its state and drawing the sensor noise per segment
    # (aeroguide.sim.realistic_noise): one step, an odd length that cuts sensor periods,
    # latencies and control ticks anywhere, or the whole run give the same bits; a human who
    # changes (b_H steps inside segments) and every kept sample included
    s = WALK.with_updates({"sim.duration": 1.5, "human.b_h_steps": [[0.31, 40.0], [1.0, 20.0]]})
    runs = [RealisticRun(s, GAIT), RealisticRun(s.with_updates({"sim.seed": 3}), GAIT)]
    ref = simulate_realistic_batch(runs, keep_samples=True)
    monkeypatch.setattr("aeroguide.sim.realistic.segment_steps", lambda _: segment)
    got = simulate_realistic_batch(runs, keep_samples=True)
    for a, b in zip(ref, got, strict=True):
        for name in ("p_h", "v_h", "f_c", "f_meas", "v_h_est", "u_a", "gamma", "u_h"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
        np.testing.assert_array_equal(a.final_state, b.final_state)
        np.testing.assert_array_equal(a.samples.force, b.samples.force)
        np.testing.assert_array_equal(a.samples.pose_velocity, b.samples.pose_velocity)
        assert a.metrics == b.metrics and a.node == b.node
    assert not np.array_equal(ref[0].f_meas, ref[1].f_meas)
