"""Recording apart from integration (aeroguide.sim.recording): what is stored never changes
what is integrated or summed."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

from aeroguide import Scenario, simulate
from aeroguide.sim.recording import CHECK_SAMPLES, record_plan

S = Scenario().with_updates(
    {"sim.duration": 4.0, "sim.control_dt": 0.005, "initial.p_r": (0.4, 0.1, 1.3)}
)
FIELDS = ("t", "x", "u_a", "gamma", "f_c", "tension", "goal_index")


def _every_step() -> object:
    return simulate(S.with_updates({"sim.record_dt": 0.0}))


def test_default_records_at_100_hz_the_samples_of_every_step():
    full, res = _every_step(), simulate(S)
    assert S.sim.record_dt is None and S.sim.record_every == 10
    np.testing.assert_allclose(np.diff(res.t), 0.01, rtol=1e-9)
    assert res.t.size == 401 and full.t.size == 4001
    for f in FIELDS:  # the 100 Hz samples are those of the full-rate run, bit for bit
        np.testing.assert_array_equal(getattr(res, f), getattr(full, f)[::10], err_msg=f)
    np.testing.assert_array_equal(res.final_state, full.final_state)
    assert res.metrics == full.metrics  # summed in the loop over every physics step


def test_record_dt_is_a_period_in_seconds_and_record_every_its_alias():
    a = simulate(S.with_updates({"sim.record_dt": 0.05}))
    b = simulate(S.with_updates({"sim.record_every": 50}))
    assert a.scenario.sim.record_every == b.scenario.sim.record_every == 50
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)
    np.testing.assert_allclose(np.diff(a.t), 0.05, rtol=1e-9)
    # a coarser dt: the default period is the longest multiple of dt up to 0.01 s
    assert S.with_updates({"sim.dt": 0.003, "sim.control_dt": None}).sim.record_every == 3


@pytest.mark.parametrize(
    ("update", "match"),
    [
        ({"sim.record_dt": 0.0105}, r"record_dt = 0.0105 must be 0 \(every step\) or an integer"),
        ({"sim.record_dt": -0.01}, "greater than or equal to 0"),
        ({"sim.record_every": 1.5}, r"sim.record_every = 1.5 must be an integer ≥ 1"),
        ({"sim.record_every": 0}, r"sim.record_every = 0 must be an integer ≥ 1"),
    ],
)
def test_bad_recording_settings_are_refused(update, match):
    with pytest.raises(ValidationError, match=match):
        S.with_updates(update)


def test_without_trajectory_only_the_window_is_kept_and_nothing_else_changes():
    full, res = _every_step(), simulate(S, trajectory=False)
    k0 = S.sim.n_steps // 2  # the window: the last half
    np.testing.assert_allclose(res.t[0], S.sim.duration - S.sim.window)
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(res, f), getattr(full, f)[k0::10], err_msg=f)
    assert res.metrics == full.metrics
    np.testing.assert_array_equal(res.final_state, full.final_state)
    # the convergence check reads the window only: the same verdict as on a trajectory
    assert res.convergence.checks == simulate(S).convergence.checks


def test_a_long_run_without_trajectory_keeps_a_bounded_number_of_samples():
    sim = S.with_updates({"sim.duration": 36000.0}).sim
    every, first, n = record_plan(sim, trajectory=False)
    assert n <= CHECK_SAMPLES + 1 and first == sim.n_steps // 2
    assert every % sim.record_every == 0  # a multiple of the recording period
    assert first + (n - 2) * every < sim.n_steps <= first + (n - 1) * every
    # with a trajectory: the recording period over the whole run
    assert record_plan(sim, trajectory=True) == (10, 0, sim.n_steps // 10 + 1)


def test_metrics_do_not_depend_on_what_is_recorded_in_continuous_mode():
    s = S.with_updates({"sim.control_mode": "continuous", "sim.control_dt": None})
    runs = [simulate(s.with_updates({"sim.record_dt": r})) for r in (0.0, 0.007, 1.0)]
    runs.append(simulate(s, trajectory=False))
    for r in runs[1:]:
        assert r.metrics == runs[0].metrics
        np.testing.assert_array_equal(r.final_state, runs[0].final_state)
