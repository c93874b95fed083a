"""Backward finite difference with optional first-order low-pass."""

import math

import numpy as np
import pytest

from aeroguide.estimation import (
    BAD_TIME,
    NOT_READY,
    OK,
    REJECTED,
    FiniteDifferenceVelocity,
    fd_init,
    fd_params,
    fd_run,
)

DT = 0.01


def _irregular_times(rng, n):
    return 0.5 + np.cumsum(DT * rng.uniform(0.5, 1.5, n))


@pytest.mark.parametrize("tau", [0.0, 0.05])
def test_exact_on_ramps_with_irregular_stamps(tau):
    rng = np.random.default_rng(1)
    t = _irregular_times(rng, 200)
    v = np.array([0.2, -0.075, 0.01])
    z = np.array([1.0, 2.0, 1.1]) + np.outer(t, v)
    trace = FiniteDifferenceVelocity(tau).batch_filter(z, t)
    assert trace.status[0] == NOT_READY and np.all(trace.status[1:] == OK)
    assert np.all(np.isnan(trace.v[0]))
    np.testing.assert_allclose(trace.v[1:], np.broadcast_to(v, (199, 3)), rtol=0, atol=1e-12)


def test_raw_difference_is_the_midpoint_velocity_of_a_quadratic():
    rng = np.random.default_rng(2)
    t = _irregular_times(rng, 100)
    a = 0.6
    z = np.column_stack([0.5 * a * t**2, np.zeros_like(t), np.ones_like(t)])
    trace = FiniteDifferenceVelocity().batch_filter(z, t)
    np.testing.assert_allclose(trace.v[1:, 0], a * 0.5 * (t[1:] + t[:-1]), rtol=0, atol=1e-12)


@pytest.mark.parametrize("tau", [0.0, 0.02, 0.05, 0.2])
def test_delay_closed_form_and_quadratic_lag(tau):
    """On z = a t²/2 the estimate settles to a (t − D), D = dt/2 + dt β/(1 − β), β = e^{−dt/τ}."""
    fd = FiniteDifferenceVelocity(tau, dt=DT)
    beta = math.exp(-DT / tau) if tau > 0 else 0.0
    expected = DT / 2 + DT * beta / (1 - beta)
    assert fd.delay() == pytest.approx(expected, rel=1e-12)
    if tau > 0:  # ≈ τ + dt²/(12 τ)
        assert fd.delay() == pytest.approx(tau + DT**2 / (12 * tau), abs=DT**4 / tau**3)
    a = 0.6
    t = 0.3 + DT * np.arange(3000)
    z = np.column_stack([0.5 * a * t**2, np.zeros_like(t), np.ones_like(t)])
    trace = fd.batch_filter(z, t)
    settled = slice(1500, None)  # β^1500 is negligible
    np.testing.assert_allclose(trace.v[settled, 0], a * (t[settled] - expected), atol=1e-9)


def test_raw_difference_response_is_half_a_sample_at_every_frequency():
    fd = FiniteDifferenceVelocity(dt=DT)
    f = np.array([0.0, 1.0, 10.0, 30.0, 50.0])
    r = fd.frequency_response(f)
    np.testing.assert_allclose(r.group_delay, DT / 2, atol=1e-15)
    np.testing.assert_allclose(r.phase_delay, DT / 2, atol=1e-15)
    np.testing.assert_allclose(r.gain, np.sinc(f * DT), atol=1e-15)  # 2 sin(ωdt/2)/(ωdt)


@pytest.mark.parametrize(("tau", "f"), [(0.03, 0.8), (0.1, 3.0)])
def test_sinusoid_estimate_matches_the_frequency_response(tau, f):
    amp, om = 0.2, 2 * np.pi * f
    t = 0.1 + DT * np.arange(4000)
    z = np.column_stack([amp * np.sin(om * t), np.zeros_like(t), np.zeros_like(t)])
    fd = FiniteDifferenceVelocity(tau, dt=DT)
    trace = fd.batch_filter(z, t)
    r = fd.frequency_response([f])
    expected = r.gain[0] * amp * om * np.cos(om * t - r.phase_lag[0])
    np.testing.assert_allclose(trace.v[2000:, 0], expected[2000:], atol=1e-9)


def test_bad_samples_leave_the_state_unchanged():
    fd = FiniteDifferenceVelocity(0.05)
    assert fd.update([0.0, 0.0, 1.0], 0.0) == NOT_READY
    assert fd.update([0.001, 0.0, 1.0], DT) == OK
    before, v = fd.state.copy(), fd.v.copy()
    assert fd.update([0.002, np.inf, 1.0], 2 * DT) == REJECTED
    assert fd.update([0.002, 0.0, 1.0], DT) == BAD_TIME
    assert fd.update([0.002, 0.0, 1.0], np.nan) == BAD_TIME
    np.testing.assert_array_equal(fd.state, before)
    np.testing.assert_array_equal(fd.v, v)
    assert fd.update([0.002, 0.0, 1.0], 2 * DT) == OK
    np.testing.assert_allclose(fd.v, [0.1, 0.0, 0.0], atol=1e-12)


def test_rejection_before_any_estimate_reports_nan():
    fd = FiniteDifferenceVelocity()
    assert fd.update([np.nan, 0.0, 0.0], 0.0) == REJECTED
    assert np.all(np.isnan(fd.v))
    fd.update([0.0, 0.0, 0.0], 0.0)
    assert fd.update([0.0, 0.0, 0.0], 0.0) == BAD_TIME and np.all(np.isnan(fd.v))


def test_class_and_compiled_paths_agree_exactly():
    rng = np.random.default_rng(5)
    n = 100
    t = _irregular_times(rng, n)
    t[30] = t[29]
    z = rng.standard_normal((n, 3))
    z[50, 2] = np.nan
    par = fd_params(0.04)
    state = fd_init(par)
    vs, status = np.empty((n, 3)), np.empty(n, dtype=np.int64)
    fd_run(state, par, z, t, vs, status)
    fd = FiniteDifferenceVelocity(0.04)
    for k in range(n):
        assert fd.update(z[k], t[k]) == status[k]
        np.testing.assert_array_equal(fd.v, vs[k])
    np.testing.assert_array_equal(fd.state, state)
    fd.reset()
    np.testing.assert_array_equal(fd.state, fd_init(par))


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"tau": -0.1}, ValueError, "tau must be finite and >= 0, got -0.1"),
        ({"tau": np.inf}, ValueError, "tau must be finite"),
        ({"tau": "fast"}, TypeError, "tau must be a real number"),
        ({"dt": 0.0}, ValueError, "dt must be finite and > 0"),
    ],
)
def test_bad_parameters_raise_naming_the_field(kwargs, error, match):
    with pytest.raises(error, match=match):
        FiniteDifferenceVelocity(**kwargs)


def test_delay_needs_the_nominal_period():
    with pytest.raises(ValueError, match="dt is None"):
        FiniteDifferenceVelocity(0.05).delay()
