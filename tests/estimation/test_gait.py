"""Gait-aware velocity estimator: EKF on a biased sinusoid (``vyas2021``; #11 item 4)."""

import math

import numpy as np
import pydantic
import pytest
import scipy.signal

from aeroguide.estimation import (
    BAD_TIME,
    NOT_READY,
    OK,
    REJECTED,
    GaitEKF,
    GaitVelocity,
    gait_params,
    gait_steady_state,
    kf_predict,
    kf_update,
    parse_estimator,
)
from aeroguide.realism import Realism
from aeroguide.runtime import NodeConfig

DT = 0.01  # 100 Hz handle pose (sec:experimental_validation)
NOISE = Realism().sensing.handle.noise_std  # the default handle sensor [m]
CONVERGED = 5.0  # convergence time stated by the criterion [s]


def synthetic_gait(v, f, rng, duration=25.0, alpha=0.2, heading=0.3):
    """Handle positions of a walk at mean speed ``v`` [m/s] along ``heading`` [rad] whose speed
    ripples by ``alpha`` at the step frequency ``f`` [Hz] (the gait form of
    :mod:`aeroguide.realism.subject`: ``ṡ = v (1 + α sin(2π f t + φ))``), plus the default
    handle sensor's white noise; ``(t, z, direction)``."""
    t = np.arange(round(duration / DT)) * DT
    w, phi = 2 * np.pi * f, rng.uniform(0, 2 * np.pi)
    s = v * t - alpha * v / w * (np.cos(w * t + phi) - np.cos(phi))
    d = np.array([math.cos(heading), math.sin(heading), 0.0])
    return t, np.outer(s, d) + NOISE * rng.standard_normal((t.size, 3)), d


@pytest.mark.parametrize("v", [0.1, 0.15, 0.2])
@pytest.mark.parametrize("f", [1.5, 1.8, 2.2])
def test_recovers_mean_speed_and_step_frequency_on_a_synthetic_gait(v, f):
    """Issue #11's criterion: within 0.01 m/s and 0.05 Hz after convergence (5 s; measured: 1.9 s
    at most on these walks; errors then ≤ 0.008 m/s, 0.03 Hz), at every sample to 25 s."""
    rng = np.random.default_rng(round(1000 * v + 10 * f))
    t, z, d = synthetic_gait(v, f, rng)
    g = GaitVelocity(r=NOISE**2, dt=DT)
    speed, freq = np.empty(t.size), np.empty(t.size)
    for k in range(t.size):
        assert g.update(z[k], t[k]) == (NOT_READY if k == 0 else OK)
        speed[k], freq[k] = g.v @ d, g.step_frequency
    after = t >= CONVERGED
    assert np.abs(speed[after] - v).max() < 0.01
    assert np.abs(freq[after] - f).max() < 0.05
    # the ripple is really there for a differentiator: the raw difference misses by far more
    raw = np.diff(z, axis=0) @ d / DT
    assert np.abs(raw[after[1:]] - v).max() > 0.05


def test_mean_speed_is_smoother_than_the_kalman_filter_on_the_same_walk():
    """What the gait model buys: the constant-velocity Kalman filter of the same position noise
    passes the step ripple to v_H; the gait EKF removes it."""
    from aeroguide.estimation import KalmanVelocity

    t, z, d = synthetic_gait(0.15, 1.8, np.random.default_rng(3))
    after = t >= CONVERGED
    errs = []
    for est in (GaitVelocity(r=NOISE**2, dt=DT), KalmanVelocity(0.05, NOISE**2, dt=DT)):
        errs.append(np.abs(est.batch_filter(z, t).v @ d - 0.15)[after].max())
    assert errs[0] < 0.01 < 0.03 < errs[1]


def _reference(zs, ts, par):
    """The textbook EKF of the module docstring in NumPy (kf_predict / kf_update), per axis."""
    wmin, wmax, w0, qv, qo, qw, r, v0, o0, cap, w0var = par
    vs = []
    x = [np.array([z, 0, 0, 0, w0]) for z in zs[0]]
    P = [np.diag([r, v0, o0, o0, w0var]) for _ in range(3)]
    vs.append(np.full(3, np.nan))
    for k in range(1, len(ts)):
        h = ts[k] - ts[k - 1]
        for a in range(3):
            p, v, c, s, w = x[a]
            th = w * h
            R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
            c1, s1 = R @ [c, s]
            F = np.eye(5)
            F[0, 1] = h
            F[2:4, 2:4] = R
            F[2:4, 4] = [-h * s1, h * c1]
            Q = np.zeros((5, 5))
            Q[:2, :2] = qv * np.array([[h**3 / 3, h**2 / 2], [h**2 / 2, h]])
            Q[2, 2] = Q[3, 3] = qo * h
            Q[4, 4] = qw * h
            _, Pp = kf_predict(x[a], P[a], F, Q)
            xp = np.array([p + h * v, v, c1, s1, w])
            xa, Pa, _ = kf_update(xp, Pp, [zs[k, a]], [[1, 0, 1, 0, 0]], [[r]])
            xa[4] = min(max(xa[4], wmin), wmax)
            if Pa[4, 4] > cap:
                g = np.diag([1, 1, 1, 1, math.sqrt(cap / Pa[4, 4])])
                Pa = g @ Pa @ g
            x[a], P[a] = xa, Pa
        vs.append(np.array([xi[1] for xi in x]))
    return np.array(vs), x, P


def test_compiled_filter_matches_the_textbook_ekf_on_irregular_stamps():
    rng = np.random.default_rng(7)
    ts = np.cumsum(DT * rng.uniform(0.3, 3.0, 400))
    zs = np.stack([0.2 * ts + 0.004 * np.sin(2 * np.pi * 2.0 * ts), -0.1 * ts, 0 * ts], axis=1)
    zs += 0.001 * rng.standard_normal(zs.shape)
    g = GaitVelocity(r=1e-6, f_min=1.2, f_max=2.4, f_init=1.6)
    trace = g.batch_filter(zs, ts)
    v_ref, x_ref, P_ref = _reference(zs, ts, g.params)
    np.testing.assert_allclose(trace.v, v_ref, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(g.x, np.array(x_ref).T, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(g.P, np.array(P_ref), rtol=1e-7, atol=1e-15)
    # the frequency left its start and stayed in the band; the lateral axes have no ripple
    assert 1.9 < g.x[4, 0] / (2 * np.pi) < 2.1 and g.step_frequency == g.x[4, 0] / (2 * np.pi)


def test_frequency_is_projected_on_the_band():
    """A ripple above the band pins the estimate at its upper bound (projection), never past."""
    t, z, _ = synthetic_gait(0.2, 3.0, np.random.default_rng(1), duration=10.0, alpha=0.4)
    g = GaitVelocity(r=NOISE**2, dt=DT, f_max=2.4)
    freqs = []
    for k in range(t.size):
        g.update(z[k], t[k])
        freqs.append(g.step_frequency)
    assert max(freqs) == pytest.approx(2.4, abs=1e-12) and np.mean(freqs[-500:]) > 2.3
    assert (np.array(g.P)[:, 4, 4] <= (2 * np.pi * 1.1) ** 2 / 12 * (1 + 1e-12)).all()


def test_linearisation_is_the_steady_state_of_the_filter_without_ripple():
    """At a standing handle (no ripple, no noise) the EKF's covariance converges to the DARE
    solution of :func:`gait_steady_state`, and ω stays at f_init: what the loop analysis uses."""
    g = GaitVelocity(r=NOISE**2, dt=DT)
    t = np.arange(3000) * DT
    g.batch_filter(np.tile([1.0, 2.0, 0.5], (t.size, 1)), t)
    ss = g.steady()
    np.testing.assert_allclose(g.P[0, :4, :4], ss.P_post, rtol=1e-6, atol=1e-14)
    assert (g.x[4] == 2 * np.pi * 1.8).all() and (g.v == 0).all()
    fr = g.frequency_response([0.0, 0.3, 5.0])
    b, a = g.transfer_function()
    _, notch = scipy.signal.freqz(b, a, worN=[2 * np.pi * 1.8 * DT])
    # exact on ramps (gain 1 at 0 Hz), a notch at the step frequency, a positive delay
    assert fr.gain[0] == pytest.approx(1.0, abs=1e-9) and abs(notch[0]) < 1e-9
    assert g.delay() == fr.group_delay[0] and 0.05 < g.delay() < 0.2
    assert np.all(np.abs(np.roots(a)) < 1)


def test_bad_samples_leave_the_state_unchanged():
    g = GaitVelocity(dt=DT)
    assert g.update([0.0, 0.0, 0.0], 0.0) == NOT_READY and np.isnan(g.v).all()
    assert g.update([0.001, 0.0, 0.0], 0.01) == OK
    before = g.state.copy()
    assert g.update([np.nan, 0.0, 0.0], 0.02) == REJECTED
    assert g.update([0.0, 0.0, 0.0], 0.01) == BAD_TIME
    np.testing.assert_array_equal(g.state, before)


def test_spec_compiles_and_reports_delay_like_the_others():
    spec = parse_estimator({"method": "gait_ekf", "f_init": 2.0})
    assert isinstance(spec, GaitEKF) and spec.code == 4
    c = spec.compile(DT, r_default=NOISE**2)
    np.testing.assert_array_equal(c.params, gait_params(f_init=2.0, r=NOISE**2, dt=DT))
    assert spec.delay(DT) == GaitVelocity(f_init=2.0, dt=DT).delay()
    assert spec.resolved(1e-6).r == 1e-6 and "1.3–2.4 Hz" in spec.summary()
    assert gait_steady_state(c.params, DT).K.shape == (4, 1)


@pytest.mark.parametrize(
    ("settings", "message"),
    [
        ({"f_min": 2.5}, "f_min = 2.5 must be < f_max = 2.4 [Hz]"),
        ({"f_init": 1.0}, "f_init = 1.0 must lie in the step band [f_min, f_max]"),
        ({"q": -1.0}, "q\n  Input should be greater than 0"),
        ({"q_freq": 0.0}, "q_freq\n  Input should be greater than 0"),
        ({"osc0": 0.1}, "osc0\n  Extra inputs are not permitted"),
    ],
)
def test_bad_settings_are_refused_naming_the_field(settings, message):
    with pytest.raises(pydantic.ValidationError) as err:
        parse_estimator({"method": "gait_ekf", **settings})
    assert message in str(err.value)


def test_node_refuses_a_band_the_handle_rate_cannot_resolve():
    ok = NodeConfig(estimator={"method": "gait_ekf"})
    assert ok.estimator.method == "gait_ekf" and "handle_velocity" not in ok.required_streams
    with pytest.raises(pydantic.ValidationError) as err:
        NodeConfig(estimator={"method": "gait_ekf", "f_min": 1.0, "f_max": 6.0},
                   handle_rate_hz=20.0)  # fmt: skip
    assert "f_max = 6.0 must be < a quarter of the sampling rate, 5 Hz" in str(err.value)


def test_the_node_runs_it_and_reports_the_step_frequency():
    """``NodeConfig.estimator.method = "gait_ekf"``: the node's compiled ingest runs the same
    filter as the thin class (same estimate to the bit, same step-frequency diagnostic)."""
    from aeroguide import Scenario
    from aeroguide.runtime import GuidanceNode

    t, z, _ = synthetic_gait(0.15, 2.0, np.random.default_rng(5), duration=6.0)
    node = GuidanceNode(Scenario(), NodeConfig(estimator={"method": "gait_ekf"}))
    assert math.isnan(node.step_frequency)
    g = GaitVelocity(r=NOISE**2, dt=DT)
    node.start(0.0)
    for k in range(t.size):
        assert node.on_handle_pose(t[k], z[k])
        sp = node.step(t[k])
        g.update(z[k], t[k])
    np.testing.assert_array_equal(sp.v_h_estimate[:2], g.v[:2])  # the law reads the plane
    assert node.step_frequency == g.step_frequency == pytest.approx(2.0, abs=0.05)
    assert math.isnan(GuidanceNode(Scenario()).step_frequency)  # Savitzky–Golay: no gait
