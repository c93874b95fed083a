"""Causal Savitzky–Golay differentiator (the v_H estimate of sec:experimental_validation)."""

import numpy as np
import pytest
import scipy.signal

from aeroguide.estimation import (
    BAD_TIME,
    GAP_RESET,
    NOT_READY,
    OK,
    REJECTED,
    WARMUP,
    SavitzkyGolayVelocity,
    derivative_response,
    savgol_coefficients,
    savgol_init,
    savgol_params,
    savgol_run,
)

DT = 0.01  # the paper's 100 Hz motion capture
CASES = [(2, 1), (5, 1), (9, 2), (11, 3), (8, 3), (15, 4)]


def _times(n, t0=0.3):
    return t0 + DT * np.arange(n)


def _poly(t, coeffs):
    """Positions (n, 3) and velocities (n, 3) of per-axis polynomials Σ_k coeffs[a, k] t^k."""
    deg = coeffs.shape[1] - 1
    powers = t[:, None] ** np.arange(deg + 1)
    dpowers = np.zeros_like(powers)
    dpowers[:, 1:] = np.arange(1, deg + 1) * t[:, None] ** np.arange(deg)
    return powers @ coeffs.T, dpowers @ coeffs.T


def _coeffs(deg):
    """Fixed, non-trivial polynomial coefficients for three axes (heights around 1 m)."""
    base = np.array(
        [
            [0.4, 0.2, -0.7, 0.5, -0.3, 0.25],
            [-1.0, -0.1, 0.3, -0.2, 0.4, -0.1],
            [1.0, 0.05, 0.1, 0.3, -0.2, 0.15],
        ]
    )
    return base[:, : deg + 1]


def _run(sg, z, t):
    trace = sg.batch_filter(z, t)
    return trace.v, trace.status


@pytest.mark.parametrize(("w", "p"), CASES)
def test_exact_on_polynomials_up_to_its_order(w, p):
    t = _times(40)
    for deg in range(p + 1):
        z, v = _poly(t, _coeffs(deg))
        est, status = _run(SavitzkyGolayVelocity(w, p, DT), z, t)
        assert np.all(status[w - 1 :] == OK)
        np.testing.assert_allclose(est[w - 1 :], v[w - 1 :], rtol=0, atol=1e-9)


@pytest.mark.parametrize(("w", "p"), CASES)
def test_not_exact_on_order_p_plus_1(w, p):
    """On t^(p+1) the error is the constant Σ_m c_m (−m dt)^(p+1) (exactness up to order p)."""
    t = _times(40)
    z = np.repeat((t ** (p + 1))[:, None], 3, axis=1)
    v = (p + 1) * t**p
    est, _ = _run(SavitzkyGolayVelocity(w, p, DT), z, t)
    c = savgol_coefficients(w, p, DT)
    lags = np.arange(w - 1, -1, -1) * DT  # oldest sample first
    expected = float(c @ (-lags) ** (p + 1))
    err = est[w - 1 :, 0] - v[w - 1 :]
    assert abs(expected) > 1e-6
    np.testing.assert_allclose(err, expected, rtol=1e-6, atol=1e-10)


def test_matches_a_vectorised_reference_on_random_positions():
    rng = np.random.default_rng(7)
    w, p = 11, 2
    t = _times(200)
    z = 1.0 + 0.01 * rng.standard_normal((200, 3)).cumsum(axis=0)
    est, _ = _run(SavitzkyGolayVelocity(w, p, DT), z, t)
    c = scipy.signal.savgol_coeffs(w, p, deriv=1, delta=DT, pos=w - 1, use="dot")
    ref = np.array([c @ z[n - w + 1 : n + 1] for n in range(w - 1, 200)])
    np.testing.assert_allclose(est[w - 1 :], ref, rtol=0, atol=1e-10)


def test_reduced_warmup_fits_lower_orders_and_reports_it():
    w, p = 9, 3
    t = _times(20)
    sg = SavitzkyGolayVelocity(w, p, DT)
    z, v = _poly(t, _coeffs(1))  # ramp: exact from the 2nd sample (order min(p, k-1) >= 1)
    est, status = _run(sg, z, t)
    assert status.tolist() == [NOT_READY] + [WARMUP] * (w - 2) + [OK] * (20 - w + 1)
    assert np.all(np.isnan(est[0]))
    np.testing.assert_allclose(est[1:], v[1:], atol=1e-9)
    z, v = _poly(t, _coeffs(p))  # order p: exact once k >= p + 1 samples
    sg.reset()
    est, _ = _run(sg, z, t)
    np.testing.assert_allclose(est[p:], v[p:], atol=1e-9)


def test_nan_warmup_reports_nothing_before_a_full_window():
    w = 7
    t = _times(12)
    z, v = _poly(t, _coeffs(2))
    est, status = _run(SavitzkyGolayVelocity(w, 2, DT, warmup="nan"), z, t)
    assert status.tolist() == [NOT_READY] * (w - 1) + [OK] * (12 - w + 1)
    assert np.all(np.isnan(est[: w - 1]))
    np.testing.assert_allclose(est[w - 1 :], v[w - 1 :], atol=1e-9)


@pytest.mark.parametrize("w", [2, 3, 5, 10, 21])
def test_order_one_has_linear_phase_with_the_window_centre_delay(w):
    sg = SavitzkyGolayVelocity(w, 1, DT)
    freqs = [0.0, 0.3, 1.0, 3.0]
    r = sg.frequency_response(freqs)
    np.testing.assert_allclose(r.group_delay, (w - 1) / 2 * DT, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.phase_delay, (w - 1) / 2 * DT, rtol=0, atol=1e-12)
    assert sg.delay() == pytest.approx(sg.window_centre_delay, abs=1e-12)


def test_order_one_estimate_of_a_quadratic_lags_by_its_delay():
    """z = a t²/2: the ramp-exact p = 1 fit returns a (t − (w−1) dt/2), the window-centre slope."""
    w, a = 11, 0.8
    t = _times(60)
    z = np.column_stack([0.5 * a * t**2, -0.5 * a * t**2, np.ones_like(t)])
    sg = SavitzkyGolayVelocity(w, 1, DT)
    est, _ = _run(sg, z, t)
    lagged = a * (t - sg.delay())
    np.testing.assert_allclose(est[w - 1 :, 0], lagged[w - 1 :], atol=1e-9)
    np.testing.assert_allclose(est[w - 1 :, 1], -lagged[w - 1 :], atol=1e-9)


def test_order_one_estimate_of_a_sinusoid_is_delayed_and_scaled():
    w, f, amp = 15, 1.3, 0.25
    om = 2 * np.pi * f
    t = _times(300)
    z = np.column_stack([amp * np.sin(om * t), np.zeros_like(t), np.ones_like(t)])
    sg = SavitzkyGolayVelocity(w, 1, DT)
    est, _ = _run(sg, z, t)
    gain = sg.frequency_response([f]).gain[0]
    expected = gain * amp * om * np.cos(om * (t - (w - 1) / 2 * DT))
    assert gain < 1.0
    np.testing.assert_allclose(est[w - 1 :, 0], expected[w - 1 :], atol=1e-9)


@pytest.mark.parametrize(("w", "p", "f"), [(9, 2, 2.0), (11, 3, 4.0), (15, 4, 1.0), (5, 1, 8.0)])
def test_sinusoid_estimate_matches_the_frequency_response(w, p, f):
    amp = 0.1
    om = 2 * np.pi * f
    t = _times(200)
    z = np.column_stack([amp * np.sin(om * t), amp * np.cos(om * t), np.zeros_like(t)])
    sg = SavitzkyGolayVelocity(w, p, DT)
    est, _ = _run(sg, z, t)
    r = sg.frequency_response([f])
    g, lag = r.gain[0], r.phase_lag[0]
    np.testing.assert_allclose(
        est[w - 1 :, 0], (g * amp * om * np.cos(om * t - lag))[w - 1 :], atol=1e-9
    )
    np.testing.assert_allclose(
        est[w - 1 :, 1], (-g * amp * om * np.sin(om * t - lag))[w - 1 :], atol=1e-9
    )


@pytest.mark.parametrize(("w", "p"), [(9, 2), (11, 3), (15, 4), (21, 5)])
def test_higher_orders_have_no_delay_at_low_frequency(w, p):
    """Exact on polynomials of order p >= 2, so H(ω)/(iω) = 1 + C (iω)^p + O(ω^(p+1)): the
    group delay vanishes at f = 0 and grows as ω^(2⌊p/2⌋) near it."""
    sg = SavitzkyGolayVelocity(w, p, DT)
    assert abs(sg.delay()) < 1e-10
    gd = sg.frequency_response([0.2, 0.4]).group_delay
    assert gd[1] / gd[0] == pytest.approx(2.0 ** (2 * (p // 2)), rel=0.05)
    np.testing.assert_allclose(sg.frequency_response([0.0, 0.05]).gain, 1.0, atol=1e-3)


@pytest.mark.parametrize(("w", "p"), [(5, 0), (9, 2), (11, 3)])
def test_window_centre_delay_is_that_of_the_centred_filter_used_causally(w, p):
    """The documented meaning of (w − 1)/2 · dt: a centred SG fit (smoothing or slope) is
    symmetric about the window centre, hence a pure delay when applied to the newest window."""
    sg = SavitzkyGolayVelocity(w, max(p, 1), DT)
    om = 2 * np.pi * np.array([0.0, 0.5, 2.0]) * DT
    smooth = scipy.signal.savgol_coeffs(w, p, deriv=0, use="dot")[::-1]
    _, gd = scipy.signal.group_delay((smooth, [1.0]), w=om)
    np.testing.assert_allclose(gd * DT, sg.window_centre_delay, atol=1e-12)
    if p >= 1:
        slope = scipy.signal.savgol_coeffs(w, p, deriv=1, delta=DT, use="dot")[::-1]
        r = derivative_response(slope, [1.0], DT, [0.0, 0.5, 2.0])
        np.testing.assert_allclose(r.group_delay, sg.window_centre_delay, atol=1e-12)


def test_noise_gain_predicts_the_estimate_spread():
    rng = np.random.default_rng(11)
    sigma, n = 1e-3, 20000
    sg = SavitzkyGolayVelocity(11, 2, DT, warmup="nan")
    t = _times(n)
    est, _ = _run(sg, sigma * rng.standard_normal((n, 3)), t)
    spread = np.nanstd(est)
    assert spread == pytest.approx(sigma * sg.noise_gain, rel=0.03)


def test_dropped_sample_restarts_the_window():
    w = 5
    t = np.delete(_times(20), 8)  # sample 8 missing: interval 2 dt
    z, v = _poly(t, _coeffs(2))
    est, status = _run(SavitzkyGolayVelocity(w, 2, DT), z, t)
    assert status[8] == GAP_RESET and np.all(np.isnan(est[8]))
    assert status[9 : 9 + w - 2].tolist() == [WARMUP] * (w - 2)
    assert status[8 + w - 1] == OK
    np.testing.assert_allclose(est[8 + w - 1 :], v[8 + w - 1 :], atol=1e-9)


def test_jitter_within_tolerance_is_accepted_and_beyond_it_resets():
    t = _times(12)
    t[6] += 0.3 * DT
    _, status = _run(SavitzkyGolayVelocity(3, 1, DT), np.zeros((12, 3)), t)
    assert GAP_RESET not in status.tolist()
    _, status = _run(SavitzkyGolayVelocity(3, 1, DT, gap_tol=0.2), np.zeros((12, 3)), t)
    assert status[6] == GAP_RESET and status[7] == GAP_RESET  # both intervals are off


def test_on_gap_raise_names_the_interval_and_leaves_the_state():
    sg = SavitzkyGolayVelocity(4, 2, DT, on_gap="raise")
    for k in range(5):
        sg.update([0.01 * k, 0, 0], k * DT)
    before = sg.state.copy()
    with pytest.raises(ValueError, match=r"sampling interval.*dt=0.01"):
        sg.update([0.2, 0, 0], 7 * DT)
    np.testing.assert_array_equal(sg.state, before)
    with pytest.raises(ValueError, match="sampling interval"):
        sg.batch_filter(np.zeros((2, 3)), [5 * DT, 9 * DT])


def test_bad_samples_leave_the_state_unchanged():
    sg = SavitzkyGolayVelocity(4, 2, DT)
    for k in range(6):
        sg.update([0.02 * k, 0.0, 1.0], k * DT)
    before, v = sg.state.copy(), sg.v.copy()
    assert sg.update([np.nan, 0.0, 1.0], 6 * DT) == REJECTED
    assert sg.update([0.1, 0.0, 1.0], 5 * DT) == BAD_TIME  # repeated stamp
    assert sg.update([0.1, 0.0, 1.0], np.inf) == BAD_TIME
    np.testing.assert_array_equal(sg.state, before)
    np.testing.assert_array_equal(sg.v, v)  # the last estimate is reported
    assert sg.update([0.12, 0.0, 1.0], 6 * DT) == OK


def test_class_and_compiled_paths_agree_exactly():
    rng = np.random.default_rng(3)
    n = 120
    t = _times(n) + 0.2 * DT * rng.uniform(-1, 1, n)
    t[40:] += 2 * DT  # a gap
    z = rng.standard_normal((n, 3))
    z[17, 1] = np.nan
    t[60] = t[59]  # a repeated stamp
    par = savgol_params(7, 2, DT)
    state = savgol_init(par)
    vs, status = np.empty((n, 3)), np.empty(n, dtype=np.int64)
    savgol_run(state, par, z, t, vs, status)
    sg = SavitzkyGolayVelocity(7, 2, DT)
    for k in range(n):
        assert sg.update(z[k], t[k]) == status[k]
        np.testing.assert_array_equal(sg.v, vs[k])
    np.testing.assert_array_equal(sg.state, state)
    assert {GAP_RESET, REJECTED, BAD_TIME, WARMUP, OK} <= set(status.tolist())


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"window": 1}, ValueError, "window must be >= 2, got 1"),
        ({"window": 5.0}, TypeError, "window must be an integer"),
        ({"window": True}, TypeError, "window"),
        ({"order": 5}, ValueError, "order must be < window, got order=5, window=5"),
        ({"order": 0}, ValueError, "order must be >= 1"),
        ({"order": 2.5}, TypeError, "order must be an integer"),
        ({"dt": 0.0}, ValueError, "dt must be finite and > 0, got 0.0"),
        ({"dt": np.nan}, ValueError, "dt must be finite"),
        ({"gap_tol": 0.0}, ValueError, "gap_tol"),
        ({"gap_tol": 1.5}, ValueError, "gap_tol must be < 1"),
        ({"warmup": "zero"}, ValueError, "warmup must be one of"),
        ({"on_gap": "regrid"}, ValueError, "on_gap must be"),
    ],
)
def test_bad_parameters_raise_naming_the_field(kwargs, error, match):
    args = {"window": 5, "order": 2, "dt": DT} | kwargs
    with pytest.raises(error, match=match):
        SavitzkyGolayVelocity(**args)


def test_batch_shapes_are_checked():
    with pytest.raises(ValueError, match=r"zs must have shape \(n, 3\)"):
        SavitzkyGolayVelocity(5, 2, DT).batch_filter(np.zeros((4, 2)), np.arange(4) * DT)
