"""The drift test of aeroguide.analysis.convergence on signals with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from aeroguide.analysis.convergence import RTOL, check_convergence
from aeroguide.analysis.metrics import steady_metrics


def _signals(felt, speed, tension=None):
    n = felt.size
    v = np.zeros((n, 3))
    v[:, 0] = speed
    f = np.zeros((n, 3))
    f[:, 0], f[:, 2] = felt, 5.0
    g = np.tile([3.0, 0.0, 5.0], (n, 1))
    return v, f, g, tension


T = np.linspace(0.0, 80.0, 8001)


def test_exponential_approach_fails_with_its_drift_and_time_constant():
    tau = 20.0
    e = np.exp(-T / tau)
    rep = check_convergence(T, *_signals(3.0 * (1 - e), 0.1 * (1 - e)), window=40.0)
    c = rep["cable_force_planar_mean"]
    assert not rep.converged and not c.converged
    # drift of the fitted line over [40, 80] s against the exact change 3 (e^-2 - e^-4)
    exact = 3.0 * (np.exp(-2.0) - np.exp(-4.0))
    assert c.drift == pytest.approx(exact, rel=0.1)
    assert c.rate == pytest.approx(c.drift / 40.0)
    assert c.tau == pytest.approx(tau, rel=0.01)  # Aitken on thirds (exact up to sampling)
    # the drift over a 40 s window falls below 1 % of 3 N after τ ln(drift / tol)
    assert c.time_needed == pytest.approx(c.tau * np.log(abs(c.drift) / (RTOL * 3.0)))
    assert rep["slack_fraction"].converged
    assert rep["force_error_std"].via_mean and not rep["force_error_std"].converged
    drifting = "unsettled: cable_force_planar_mean drifts by +"
    assert any(w.startswith(drifting) for w in rep.warnings())


def test_the_same_approach_passes_once_settled():
    e = np.exp(-T / 4.0)
    rep = check_convergence(T, *_signals(3.0 * (1 - e), 0.1 * (1 - e)), window=40.0)
    assert rep.converged and rep.warnings() == [] and all(rep.flags.values())


def test_noise_and_oscillation_are_not_drift():
    """Stationary noise 10× the tolerance, a 7 s stop-and-go cycle with slack: settled."""
    rng = np.random.default_rng(1)
    osc = np.sin(2 * np.pi * T / 7.0)
    felt = 2.0 + 0.3 * rng.standard_normal(T.size) + 0.5 * osc
    speed = np.maximum(0.1 + 0.05 * osc + 0.01 * rng.standard_normal(T.size), 0.0)
    tension = np.where(osc < -0.9, 0.0, 5.0)
    rep = check_convergence(T, *_signals(felt, speed, tension))
    assert rep.converged, rep.warnings()


def test_a_small_drift_under_noise_is_found():
    rng = np.random.default_rng(2)
    felt = 2.0 + 0.2 * T / 80.0 + 0.05 * rng.standard_normal(T.size)  # +0.1 N over the window
    rep = check_convergence(T, *_signals(felt, np.full(T.size, 0.1)))
    c = rep["cable_force_planar_mean"]
    assert not c.converged and c.drift == pytest.approx(0.1, rel=0.1)
    assert c.tau is None and c.time_needed is None and "time to settle unknown" in c.describe()


def test_same_window_as_the_metrics():
    """The checked window is the metrics' window (samples with t ≥ T − window)."""
    e = np.exp(-T / 20.0)
    sig = _signals(3.0 * (1 - e), 0.1 * (1 - e))
    m = steady_metrics(T, *sig[:3], window=10.0)
    rep = check_convergence(T, *sig[:3], window=10.0)
    assert rep["cable_force_planar_mean"].window == 10.0 and 2.9 < m["cable_force_planar_mean"]


def test_too_few_samples_is_an_error():
    t = np.linspace(0.0, 1.0, 11)
    with pytest.raises(ValueError, match="needs at least 20"):
        check_convergence(t, *_signals(np.ones(11), np.ones(11))[:3])


def _gait(speed_mean, t, f_step=0.49, ratio=0.2):
    """A handle speed with the gait ripple of aeroguide.realism.subject (relative amplitude)."""
    return speed_mean * (1.0 + ratio * np.sin(2.0 * np.pi * f_step * t + 0.3))


def test_gait_ripple_aliased_by_the_blocks_is_not_drift():
    """A settled walk at 0.1 m/s with a 20 % ripple at 0.49 Hz: each 8 s block of an 80 s
    window holds 3.92 steps, so the block means alone trace a slow alias (≈ 1 % over the
    window, the tolerance) that the fitted line reads as drift; the ripple is removed first."""
    t = np.linspace(0.0, 160.0, 16001)
    rep = check_convergence(t, *_signals(np.full(t.size, 1.7), _gait(0.1, t)), window=80.0)
    assert rep["human_speed_mean"].converged, rep.warnings()
    assert abs(rep["human_speed_mean"].drift) < 0.1 * RTOL * 0.1


def test_a_real_approach_under_gait_ripple_is_still_found():
    t = np.linspace(0.0, 160.0, 16001)
    speed = _gait(0.1 * (1.0 - 0.2 * np.exp(-t / 40.0)), t)  # 3 % still to go at t = 80 s
    rep = check_convergence(t, *_signals(np.full(t.size, 1.7), speed), window=80.0)
    c = rep["human_speed_mean"]
    exact = 0.02 * (np.exp(-2.0) - np.exp(-4.0))  # change of the mean speed over [80, 160] s
    assert not c.converged and c.drift == pytest.approx(exact, rel=0.1)
