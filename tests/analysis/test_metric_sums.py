"""The one metrics table: its finalisation from sums against the array form, every simulator
against its own recorded trajectory, the docs' copy of the table."""

from pathlib import Path

import numba
import numpy as np
import pytest

from aeroguide import metrics_table as T
from aeroguide.analysis import metric_sums as MS
from aeroguide.analysis.metrics import steady_metrics
from aeroguide.params import Scenario
from aeroguide.realism import Realism
from aeroguide.sim import kernel as K
from aeroguide.sim import realistic_layout as RL
from aeroguide.sim import simulate, simulate_batch
from aeroguide.sim.realistic import F_NEAR_DEFAULT, REALISTIC_SUMS, simulate_realistic
from aeroguide.sim.realistic_result import REALISTIC_METRIC_NAMES
from aeroguide.state import METRIC_NAMES

DOCS = Path(__file__).resolve().parents[2] / "docs" / "conventions.md"


def _samples(n, rng):
    v, f, g = (rng.normal(size=(n, 2)) for _ in range(3))
    tension = np.where(rng.random(n) < 0.3, 0.0, rng.random(n) + 0.1)
    return v, f, g, tension


@numba.njit
def _compiled_sums(v, f, g, tension):
    sums = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    for k in range(v.shape[0]):
        terms = MS.sample_terms(v[k, 0], v[k, 1], f[k, 0], f[k, 1], g[k, 0], g[k, 1], tension[k])
        sums = MS.add_terms(sums, terms)
    return sums


def test_the_finalisation_of_sums_equals_the_array_form():
    """Invariant: the compiled accumulator, the array form of the sums and plain numpy
    means / population standard deviations agree on the same samples."""
    rng = np.random.default_rng(9)
    v, f, g, tension = _samples(2000, rng)
    speed, force = np.hypot(*v.T), np.hypot(*f.T)
    err = np.hypot(*(g - f).T)
    direct = {
        "human_speed_mean": speed.mean(),
        "human_speed_std": speed.std(),
        "cable_force_planar_mean": force.mean(),
        "force_error_mean": err.mean(),
        "force_error_std": err.std(),
        "slack_fraction": np.mean(tension == 0.0),
    }
    compiled = MS.finalise(
        dict(zip([f for f, _ in MS.SUMS.fields], _compiled_sums(v, f, g, tension), strict=True))
    )
    arrays = MS.finalise(MS.sample_sums(speed=speed, force=force, err=err, tension=tension))
    assert tuple(compiled) == tuple(arrays) == METRIC_NAMES
    for k in METRIC_NAMES:
        assert compiled[k] == pytest.approx(direct[k], rel=1e-12), k
        assert arrays[k] == pytest.approx(direct[k], rel=1e-12), k
    # Arrays of sums (a batch) finalise element-wise.
    parts = [
        MS.sample_sums(speed=speed[:i], force=force[:i], err=err[:i], tension=tension[:i])
        for i in (10, 500)
    ]
    acc = np.stack([MS.SUMS.pack(p) for p in parts])
    batch = MS.finalise(MS.sums_of(acc, MS.SUMS))
    assert batch["human_speed_std"][1] == pytest.approx(speed[:500].std(), rel=1e-12)


def test_rms_without_samples_is_nan_and_events_are_not_sums():
    assert np.isnan(MS.finalise({"nve": 0.0, "verr2": 0.0})["velocity_estimate_rmse"])
    assert MS.finalise({"nve": 4.0, "verr2": 1.0}) == {"velocity_estimate_rmse": 0.5}
    with pytest.raises(KeyError, match="stop_and_go_cycles"):
        MS.finalise({"n": 1.0}, ["stop_and_go_cycles"])


def test_every_simulator_keeps_the_table_sums_first_in_order():
    fields = [f for f, _ in MS.SUMS.fields]
    assert [f for f, _ in K.ACC.fields][: MS.N_SUMS] == fields
    assert [REALISTIC_SUMS[f] - RL.RA_N for f in fields] == list(range(MS.N_SUMS))
    assert tuple(T.METRICS)[:6] == METRIC_NAMES
    assert set(REALISTIC_METRIC_NAMES) <= set(T.METRICS)
    for m in T.METRICS.values():  # every metric's sums are laid out by some simulator
        assert set(m.sums) <= set(REALISTIC_SUMS), m.name


SLACKY = Scenario().with_updates(
    {"human.b_h": 15.0, "initial.p_r": [0.0, 0.0, 1.0], "sim.duration": 4.0,
     "sim.metrics_window": 3.0, "sim.record_every": 1}
)  # fmt: skip


def test_single_run_and_batch_equal_the_array_form_of_their_trajectory():
    res = simulate(SLACKY)
    arr = steady_metrics(res.t, res.v_h, res.f_c, res.gamma, res.tension, window=res.window)
    batch = simulate_batch([SLACKY, SLACKY.with_updates({"controller.law": "gamma_h"})])
    assert 0.0 < res.metrics["slack_fraction"] < 1.0
    for k in METRIC_NAMES:
        assert res.metrics[k] == pytest.approx(arr[k], rel=1e-9, abs=1e-12), k
        assert batch.metrics[k][0] == res.metrics[k], k  # bit for bit (tests/sim/test_lanes)


def test_the_realistic_run_equals_the_array_form_of_its_trajectory():
    """record_every = 1: the recorded rows are the samples the kernel summed."""
    s = SLACKY.with_updates({"sim.dt": 0.00125, "sim.control_dt": 0.01, "sim.duration": 3.0})
    r = simulate_realistic(s, None, Realism(), record_every=1)
    m = r.metrics
    sel = r.t >= r.t[-1] - s.sim.window - 1e-9
    arr = steady_metrics(r.t, r.v_h, r.f_c, r.gamma, r.tension, window=s.sim.window)
    for k in METRIC_NAMES:
        assert m[k] == pytest.approx(arr[k], rel=1e-9, abs=1e-12), k
    near = np.hypot(*r.f_c[sel, :2].T) < F_NEAR_DEFAULT
    assert m["near_zero_force_fraction"] == pytest.approx(near.mean(), abs=1e-15)
    ve = r.v_h_est[sel, :2]
    ok = np.isfinite(ve).all(axis=1)
    assert ok.any()
    rmse = np.sqrt(np.mean(np.sum((ve[ok] - r.v_h[sel][ok, :2]) ** 2, axis=1)))
    assert m["velocity_estimate_rmse"] == pytest.approx(rmse, rel=1e-9)


def test_the_docs_hold_the_generated_table():
    assert T.markdown_table() in DOCS.read_text(encoding="utf-8")
