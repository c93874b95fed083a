"""Metrics of aeroguide.analysis.metrics against the simulator and synthetic signals."""

import numpy as np
import pytest

from aeroguide.analysis import metrics as M
from aeroguide.params import Scenario
from aeroguide.sim import simulate
from aeroguide.sim.result import METRIC_NAMES


@pytest.mark.parametrize("law", ["gamma", "gamma_h"])
def test_steady_metrics_equal_simresult_metrics(law):
    """Same definitions as the compiled loop's running sums (every step recorded: sim.record_dt
    = 0). The run has slack phases (robot started low) so slack_fraction is non-trivial."""
    s = Scenario().with_updates(
        {
            "controller.law": law,
            "human.b_h": 15.0,
            "initial.p_r": [0.0, 0.0, 1.0],
            "sim.duration": 6.0,
            "sim.metrics_window": 4.5,
            "sim.record_dt": 0.0,
        }
    )
    res = simulate(s)
    m = M.steady_metrics(res.t, res.v_h, res.f_c, res.gamma, res.tension, window=res.window)
    assert tuple(m) == METRIC_NAMES
    assert 0.0 < res.metrics["slack_fraction"] < 1.0
    for k in METRIC_NAMES:
        assert m[k] == pytest.approx(res.metrics[k], rel=1e-9, abs=1e-12), k
    # Default tension = ‖f_c‖ gives the same slack samples.
    m2 = M.steady_metrics(res.t, res.v_h, res.f_c, res.gamma, window=res.window)
    assert m2 == m
    # Default window: half the span, as sim.window with metrics_window unset.
    d = simulate(s.with_updates({"sim.metrics_window": None}))
    m3 = M.steady_metrics(d.t, d.v_h, d.f_c, d.gamma, d.tension)
    for k in METRIC_NAMES:
        assert m3[k] == pytest.approx(d.metrics[k], rel=1e-9, abs=1e-12), k


def test_steady_metrics_window_and_planar_inputs():
    t = np.arange(11.0)
    v = np.zeros((11, 2))
    v[:, 0] = t  # speed = t
    f = np.zeros((11, 2))
    g = np.tile([3.0, 4.0], (11, 1))
    ten = np.where(t >= 9, 0.0, 1.0)
    m = M.steady_metrics(t, v, f, g, ten, window=2.0)  # samples t = 8, 9, 10
    assert m["human_speed_mean"] == pytest.approx(9.0)
    assert m["human_speed_std"] == pytest.approx(np.std([8.0, 9.0, 10.0]))
    assert m["force_error_mean"] == pytest.approx(5.0)
    assert m["force_error_std"] == pytest.approx(0.0)
    assert m["slack_fraction"] == pytest.approx(2.0 / 3.0)


def test_steady_metrics_errors():
    t = np.arange(5.0)
    a = np.zeros((5, 3))
    with pytest.raises(ValueError, match="v_h"):
        M.steady_metrics(t, np.zeros((4, 3)), a, a)
    with pytest.raises(ValueError, match="non-decreasing"):
        M.steady_metrics(t[::-1], a, a, a)
    with pytest.raises(ValueError, match="window"):
        M.steady_metrics(t, a, a, a, window=0.0)
    with pytest.raises(ValueError, match="tension"):
        M.steady_metrics(t, a, np.zeros((5, 2)), a)


def synthetic_walk(dt=0.01, noise=0.004, seed=0):
    """Walk at 0.1 m/s with 3 stops of 1 s, one 0.1 s dip (not a stop), a stop at the start and
    a stop at the end (neither is a cycle); small noise that crosses neither threshold."""
    t = np.arange(0.0, 20.0, dt)
    v = np.full(t.size, 0.1)
    for a, b in [(0.0, 0.8), (3.0, 4.0), (7.0, 8.0), (11.0, 12.0), (14.0, 14.1), (18.5, 20.0)]:
        v[(t >= a) & (t < b)] = 0.0
    rng = np.random.default_rng(seed)
    return t, np.abs(v + rng.uniform(-noise, noise, t.size))


def test_stop_and_go_counts_known_cycles():
    t, v = synthetic_walk()
    assert M.stop_and_go_cycles(t, v) == 3
    stops = M.stop_intervals(t, v)
    np.testing.assert_allclose(
        stops, [[0.0, 0.79], [3.0, 3.99], [7.0, 7.99], [11.0, 11.99], [18.5, 19.99]], atol=1e-9
    )
    # Shorter minimum stop: the 0.1 s dip becomes a cycle too.
    assert M.stop_and_go_cycles(t, v, min_stop_duration=0.05) == 4


def test_stop_and_go_hysteresis():
    """Chatter between the thresholds during a stop does not split it; a slow walk that never
    exceeds go_above after a stop does not count as walking again."""
    t = np.arange(0.0, 10.0, 0.01)
    v = np.full(t.size, 0.1)
    stop = (t >= 2.0) & (t < 4.0)
    v[stop] = np.where(np.sin(40 * t[stop]) > 0, 0.035, 0.0)  # between 0 and the go threshold
    assert M.stop_and_go_cycles(t, v) == 1
    assert len(M.stop_intervals(t, v)) == 1
    v2 = v.copy()
    v2[t >= 4.0] = 0.04  # creeping below go_above: never walking again
    assert M.stop_and_go_cycles(t, v2) == 0
    assert len(M.stop_intervals(t, v2)) == 1


def test_stop_and_go_errors():
    t = np.arange(5.0)
    with pytest.raises(ValueError, match="speed"):
        M.stop_and_go_cycles(t, np.zeros((5, 3)))
    with pytest.raises(ValueError, match="stop_below"):
        M.stop_and_go_cycles(t, np.zeros(5), stop_below=0.1, go_above=0.05)


def test_near_zero_force_fraction():
    f = np.array([0.0, 0.01, 0.5, 3.0, 0.09])
    assert M.near_zero_force_fraction(f, 0.1) == pytest.approx(0.6)
    assert M.near_zero_force_fraction(f, 0.005) == pytest.approx(0.2)
    with pytest.raises(ValueError, match="threshold"):
        M.near_zero_force_fraction(f, 0.0)
    with pytest.raises(ValueError, match="f_c_xy_norm"):
        M.near_zero_force_fraction(np.zeros((3, 2)), 0.1)
