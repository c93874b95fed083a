"""Shared conventions: status codes, frequency responses, use from a compiled loop."""

import numpy as np
import pytest
from numba import njit

from aeroguide.estimation import (
    STATUS_NAMES,
    FiniteDifferenceVelocity,
    KalmanVelocity,
    SavitzkyGolayVelocity,
    derivative_response,
    fd_init,
    fd_params,
    fd_update,
    kalman_init,
    kalman_params,
    kalman_update,
    savgol_init,
    savgol_params,
    savgol_update,
)
from aeroguide.estimation.base import check_int, check_positive

DT = 0.01


def test_status_codes_are_distinct_and_named():
    assert sorted(STATUS_NAMES) == list(range(len(STATUS_NAMES)))
    assert len(set(STATUS_NAMES.values())) == len(STATUS_NAMES)


@pytest.mark.parametrize("k", [0, 1, 3])
def test_delayed_backward_difference_response(k):
    """``(p[n−k] − p[n−k−1]) / dt``: gain sinc(f dt), delay (k + 1/2) dt at every frequency."""
    b = np.zeros(k + 2)
    b[k], b[k + 1] = 1 / DT, -1 / DT
    f = np.array([0.0, 2.0, 17.0, 40.0])
    r = derivative_response(b, [1.0], DT, f)
    np.testing.assert_allclose(r.group_delay, (k + 0.5) * DT, atol=1e-14)
    np.testing.assert_allclose(r.phase_delay, (k + 0.5) * DT, atol=1e-14)
    np.testing.assert_allclose(r.gain, np.sinc(f * DT), atol=1e-14)
    np.testing.assert_allclose(
        r.response, 1j * 2 * np.pi * f * r.gain * np.exp(-1j * r.phase_lag), atol=1e-9
    )


def test_response_rejects_non_differentiators_and_bad_frequencies():
    with pytest.raises(ValueError, match="does not vanish at z = 1"):
        derivative_response([1.0, 0.5], [1.0], DT, [1.0])
    with pytest.raises(ValueError, match=r"freqs must be finite and within \[0, 50.0\] Hz"):
        derivative_response([1.0, -1.0], [1.0], DT, [60.0])
    with pytest.raises(ValueError, match="dt must be finite and > 0"):
        derivative_response([1.0, -1.0], [1.0], 0.0, [1.0])


def test_low_frequency_delays_of_the_three_estimators_are_ordered_as_designed():
    """Same nominal 100 Hz: SG p=2 and CA Kalman have no delay at f = 0; SG p=1 has the
    window-centre delay; the low-passed difference ≈ τ."""
    assert abs(SavitzkyGolayVelocity(11, 2, DT).delay()) < 1e-10
    assert SavitzkyGolayVelocity(11, 1, DT).delay() == pytest.approx(5 * DT)
    assert FiniteDifferenceVelocity(0.05, dt=DT).delay() == pytest.approx(0.05, rel=0.01)
    assert abs(KalmanVelocity(1.0, 1e-6, model="ca", dt=DT).delay()) < 1e-9


@njit
def _loop(zs, ts, sg_par, fd_par, kf_par, out):
    """A user's compiled loop: states allocated inside, one update per sample per filter."""
    sg, fd, kf = savgol_init(sg_par), fd_init(fd_par), kalman_init(kf_par)
    v = np.empty(3)
    for k in range(ts.shape[0]):
        savgol_update(sg, sg_par, zs[k], ts[k], v)
        for a in range(3):
            out[0, k, a] = v[a]
        fd_update(fd, fd_par, zs[k], ts[k], v)
        for a in range(3):
            out[1, k, a] = v[a]
        kalman_update(kf, kf_par, zs[k], ts[k], v)
        for a in range(3):
            out[2, k, a] = v[a]


def test_update_functions_run_inside_a_compiled_loop_and_match_the_classes():
    rng = np.random.default_rng(0)
    n = 80
    t = DT * np.arange(n)
    z = np.cumsum(0.003 * rng.standard_normal((n, 3)), axis=0)
    out = np.empty((3, n, 3))
    _loop(z, t, savgol_params(7, 2, DT), fd_params(0.03), kalman_params(0.5, 1e-6), out)
    classes = [
        SavitzkyGolayVelocity(7, 2, DT),
        FiniteDifferenceVelocity(0.03),
        KalmanVelocity(0.5, 1e-6),
    ]
    for i, est in enumerate(classes):
        # same source, another compiled context: equal up to FMA rounding (a few ulps)
        ref = est.batch_filter(z, t).v
        np.testing.assert_array_equal(np.isnan(out[i]), np.isnan(ref))
        np.testing.assert_allclose(out[i], ref, rtol=1e-12, atol=1e-14)


def test_check_helpers_name_the_field():
    assert check_positive("x", 2) == 2.0
    assert check_positive("x", 0, allow_zero=True) == 0.0
    assert check_int("n", np.int64(3), 2) == 3
    with pytest.raises(ValueError, match="x must be finite and > 0, got -1"):
        check_positive("x", -1)
    with pytest.raises(ValueError, match="x must be finite"):
        check_positive("x", True)
    with pytest.raises(TypeError, match="n must be an integer, got '3'"):
        check_int("n", "3", 1)
