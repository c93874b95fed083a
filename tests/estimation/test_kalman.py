"""Constant-velocity / constant-acceleration Kalman filter for the human velocity."""

import numpy as np
import pytest
import scipy.linalg

from aeroguide.estimation import (
    BAD_TIME,
    NOT_READY,
    OK,
    REJECTED,
    KalmanVelocity,
    kalman_init,
    kalman_params,
    kalman_run,
    kalman_steady_state,
    kf_predict,
    kf_transition,
    kf_update,
)

DT = 0.01  # 100 Hz motion capture (sec:experimental_validation)
R_MOCAP = (1e-3) ** 2  # 1 mm position noise [m²]


def _van_loan(n, dt, q):
    """F and Q of the n-th order kinematic chain driven by white noise, by Van Loan's method."""
    A = np.diag(np.ones(n - 1), 1)
    G = np.zeros((n, 1))
    G[-1, 0] = 1.0
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -A
    M[:n, n:] = q * G @ G.T
    M[n:, n:] = A.T
    E = scipy.linalg.expm(M * dt)
    F = E[n:, n:].T
    return F, F @ E[:n, n:]


@pytest.mark.parametrize(("model", "n"), [("cv", 2), ("ca", 3)])
@pytest.mark.parametrize("dt", [0.004, 0.01, 0.37])
def test_transition_matches_van_loan(model, n, dt):
    F, Q = kf_transition(model, dt, 0.7)
    F_ref, Q_ref = _van_loan(n, dt, 0.7)
    np.testing.assert_allclose(F, F_ref, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(Q, Q_ref, rtol=1e-9, atol=1e-18)


@pytest.mark.parametrize("model", ["cv", "ca"])
def test_compiled_filter_matches_the_textbook_equations_on_irregular_stamps(model):
    rng = np.random.default_rng(21)
    n_steps, q, r = 150, 0.3, R_MOCAP
    t = np.cumsum(DT * rng.uniform(0.3, 3.0, n_steps))
    z = np.array([0.5, -1.0, 1.0]) + 0.01 * rng.standard_normal((n_steps, 3)).cumsum(axis=0)
    kf = KalmanVelocity(q, r, model=model, v0_std=1.5, a0_std=0.8)
    n = kf.dim_x
    assert kf.update(z[0], t[0]) == NOT_READY and np.all(np.isnan(kf.v))
    x = np.zeros((n, 3))
    x[0] = z[0]
    P = np.diag([r, 1.5**2, 0.8**2][:n])
    H, R = np.eye(1, n), np.array([[r]])
    for k in range(1, n_steps):
        F, Q = kf_transition(model, t[k] - t[k - 1], q)
        x, P = kf_predict(x, P, F, Q)
        x_prior, P_prior = x, P
        x, P, K = kf_update(x, P, z[k][None, :], H, R)
        assert kf.update(z[k], t[k]) == OK
        np.testing.assert_allclose(kf.x_prior, x_prior, rtol=1e-10, atol=1e-14)
        np.testing.assert_allclose(kf.P_prior, P_prior, rtol=1e-10, atol=1e-20)
        np.testing.assert_allclose(kf.x, x, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(kf.P, P, rtol=1e-9, atol=1e-20)
        np.testing.assert_allclose(kf.K, K, rtol=1e-10)
        np.testing.assert_allclose(kf.F, F, rtol=1e-15)
        np.testing.assert_allclose(kf.Q, Q, rtol=1e-15)
        np.testing.assert_array_equal(kf.v, kf.x[1])
        np.testing.assert_array_equal(kf.P, kf.P.T)


@pytest.mark.parametrize(("model", "q"), [("cv", 1.0), ("cv", 0.02), ("ca", 5.0)])
def test_covariance_converges_to_the_riccati_solution(model, q):
    n = 2 if model == "cv" else 3
    kf = KalmanVelocity(q, R_MOCAP, model=model)
    t = DT * np.arange(3000)
    kf.batch_filter(np.zeros((3000, 3)), t)
    F, Q = _van_loan(n, DT, q)
    H = np.eye(1, n)
    P_dare = scipy.linalg.solve_discrete_are(F.T, H.T, Q, np.array([[R_MOCAP]]))
    np.testing.assert_allclose(kf.P_prior, P_dare, rtol=1e-8)
    ss = kalman_steady_state(model, q, R_MOCAP, DT)
    np.testing.assert_allclose(ss.P_prior, P_dare, rtol=1e-12)
    np.testing.assert_allclose(kf.P, ss.P_post, rtol=1e-8)
    np.testing.assert_allclose(kf.K, ss.K, rtol=1e-8)
    # the steady state is a fixed point of one predict + update
    Pp = F @ ss.P_post @ F.T + Q
    np.testing.assert_allclose(Pp, ss.P_prior, rtol=1e-9)


def test_converges_to_the_true_velocity_on_a_noisy_ramp():
    rng = np.random.default_rng(2022)
    v_true = np.array([0.2, -0.1, 0.0])  # the paper's walking speeds are 0.075-0.2 m/s
    t = 0.02 + DT * np.arange(1000)
    z = np.array([0.0, 0.0, 1.0]) + np.outer(t, v_true)
    z += np.sqrt(R_MOCAP) * rng.standard_normal(z.shape)
    kf = KalmanVelocity(q=0.05, r=R_MOCAP)
    trace = kf.batch_filter(z, t)
    err = trace.v[500:] - v_true
    sigma_v = np.sqrt(kf.P[1, 1])
    # no process noise in the truth: the actual error is below the filter's own σ
    assert np.sqrt(np.mean(err**2)) < sigma_v
    assert np.all(np.abs(err) < 4 * sigma_v)
    assert np.all(np.abs(err.mean(axis=0)) < 0.01 * 0.2)


def test_error_statistics_match_the_covariance_on_the_model_itself():
    """Data drawn from the CV model (white acceleration q): the velocity error variance must
    equal the filter's steady-state posterior variance."""
    rng = np.random.default_rng(99)
    q, r, n = 0.5, (2e-3) ** 2, 20000
    F, Q = kf_transition("cv", DT, q)
    L = np.linalg.cholesky(Q)
    x = np.zeros((2, 3))
    x[1] = [0.1, -0.1, 0.0]
    truth = np.empty((n, 2, 3))
    for k in range(n):
        truth[k] = x
        x = F @ x + L @ rng.standard_normal((2, 3))
    t = DT * np.arange(n)
    z = truth[:, 0, :] + np.sqrt(r) * rng.standard_normal((n, 3))
    kf = KalmanVelocity(q, r)
    trace = kf.batch_filter(z, t)
    err_v = trace.v[1000:] - truth[1000:, 1, :]
    ss = kalman_steady_state("cv", q, r, DT)
    assert np.mean(err_v**2) / ss.P_post[1, 1] == pytest.approx(1.0, abs=0.1)
    assert np.abs(err_v.mean()) < 3 * np.sqrt(ss.P_post[1, 1] / 300)


def test_steady_state_gain_mode_agrees_with_the_converged_filter():
    rng = np.random.default_rng(4)
    t = DT * np.arange(3000)
    z = np.cumsum(0.002 * rng.standard_normal((3000, 3)), axis=0)
    full = KalmanVelocity(1.0, R_MOCAP).batch_filter(z, t)
    steady = KalmanVelocity(1.0, R_MOCAP, steady_state=True, dt=DT).batch_filter(z, t)
    np.testing.assert_allclose(steady.v[2000:], full.v[2000:], rtol=0, atol=1e-9)


@pytest.mark.parametrize(("model", "q"), [("cv", 0.5), ("cv", 5.0), ("ca", 2.0)])
def test_quadratic_lag_equals_the_steady_state_delay(model, q):
    """On z = a t²/2 the LTI steady-state filter settles to a (t − D), D its group delay at
    f = 0 (from its transfer function); CA is exact on quadratics: D = 0."""
    kf = KalmanVelocity(q, R_MOCAP, model=model, steady_state=True, dt=DT)
    a = 0.4
    t = DT * np.arange(4000)
    z = np.column_stack([0.5 * a * t**2, np.zeros_like(t), np.ones_like(t)])
    trace = kf.batch_filter(z, t)
    D = kf.delay()
    if model == "ca":
        assert abs(D) < 1e-9
    else:
        assert D > 0
    np.testing.assert_allclose(trace.v[3000:, 0], a * (t[3000:] - D), rtol=0, atol=1e-8)


def test_sinusoid_estimate_matches_the_steady_state_frequency_response():
    q, f, amp = 0.5, 1.5, 0.1
    om = 2 * np.pi * f
    kf = KalmanVelocity(q, R_MOCAP, steady_state=True, dt=DT)
    t = DT * np.arange(4000)
    z = np.column_stack([amp * np.sin(om * t), np.zeros_like(t), np.zeros_like(t)])
    trace = kf.batch_filter(z, t)
    r = kf.frequency_response([f])
    expected = r.gain[0] * amp * om * np.cos(om * t - r.phase_lag[0])
    np.testing.assert_allclose(trace.v[3000:, 0], expected[3000:], atol=1e-8)


def test_non_finite_measurements_are_rejected_without_touching_the_state():
    kf = KalmanVelocity(0.5, R_MOCAP)
    assert kf.update([np.nan, 0.0, 0.0], 0.0) == REJECTED and np.all(np.isnan(kf.v))
    for k in range(5):
        kf.update([0.001 * k, 0.0, 1.0], k * DT)
    before, v = kf.state.copy(), kf.v.copy()
    assert kf.update([0.005, -np.inf, 1.0], 5 * DT) == REJECTED
    assert kf.update([0.005, 0.0, 1.0], 4 * DT) == BAD_TIME
    assert kf.update([0.005, 0.0, 1.0], np.nan) == BAD_TIME
    np.testing.assert_array_equal(kf.state, before)
    np.testing.assert_array_equal(kf.v, v)
    assert kf.update([0.005, 0.0, 1.0], 5 * DT) == OK


@pytest.mark.parametrize("steady", [False, True])
def test_class_and_compiled_paths_agree_exactly(steady):
    rng = np.random.default_rng(8)
    n = 120
    t = np.cumsum(DT * rng.uniform(0.5, 2.0, n))
    t[70] = t[69]
    z = rng.standard_normal((n, 3))
    z[33, 0] = np.nan
    par = kalman_params(0.3, R_MOCAP, model="ca", steady_state=steady, dt=DT)
    state = kalman_init(par)
    vs, status = np.empty((n, 3)), np.empty(n, dtype=np.int64)
    kalman_run(state, par, z, t, vs, status)
    kf = KalmanVelocity(0.3, R_MOCAP, model="ca", steady_state=steady, dt=DT)
    for k in range(n):
        assert kf.update(z[k], t[k]) == status[k]
        np.testing.assert_array_equal(kf.v, vs[k])
    np.testing.assert_array_equal(kf.state, state)
    assert kf.x.shape == (3, 3) and kf.P.shape == (3, 3) and kf.K.shape == (3, 1)
    assert kf.H.tolist() == [[1.0, 0.0, 0.0]] and kf.R.tolist() == [[R_MOCAP]]


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"q": 0.0}, ValueError, "q must be finite and > 0, got 0.0"),
        ({"r": -1e-6}, ValueError, "r must be finite and > 0"),
        ({"r": np.nan}, ValueError, "r must be finite"),
        ({"model": "cj"}, ValueError, r"model must be one of \['ca', 'cv'\], got 'cj'"),
        ({"v0_std": 0.0}, ValueError, "v0_std must be finite and > 0"),
        ({"a0_std": "big"}, TypeError, "a0_std must be a real number"),
        ({"steady_state": True}, ValueError, "steady_state=True needs the nominal"),
        ({"steady_state": "yes", "dt": DT}, TypeError, "steady_state must be a bool"),
        ({"dt": -0.01}, ValueError, "dt must be finite and > 0"),
    ],
)
def test_bad_parameters_raise_naming_the_field(kwargs, error, match):
    args = {"q": 0.5, "r": R_MOCAP} | kwargs
    with pytest.raises(error, match=match):
        KalmanVelocity(**args)


def test_frequency_response_needs_the_nominal_period():
    with pytest.raises(ValueError, match="dt is None"):
        KalmanVelocity(0.5, R_MOCAP).delay()
