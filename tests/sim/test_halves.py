"""The batch convergence check (aeroguide.sim.halves): its half-window sums against the
recorded samples, and its verdicts against the single-run drift test."""

import numpy as np
import pytest

from aeroguide import Scenario, simulate, simulate_batch
from aeroguide.analysis.convergence import RTOL
from aeroguide.sim import METRIC_NAMES
from aeroguide.sim.halves import CHECKED

FAR = Scenario().with_updates({"reference.p_h": (100.0, 0.0, 0.0)})  # saturated throughout


def test_half_means_are_those_of_the_recorded_samples():
    # Every physics step recorded: the halves are the window's samples split at n // 2.
    s = FAR.with_updates({"sim.duration": 3.0, "sim.record_every": 1, "controller.law": "gamma_h"})
    conv = simulate_batch([s]).convergence
    one = simulate(s)
    win = one.t >= one.t[-1] - s.sim.window - 1e-9
    n = int(win.sum())
    assert n % 2 == 1  # the second half is the longer one
    first, second = np.flatnonzero(win)[: n // 2], np.flatnonzero(win)[n // 2 :]
    signals = {
        "cable_force_planar_mean": np.hypot(one.f_c[:, 0], one.f_c[:, 1]),
        "human_speed_mean": np.hypot(one.v_h[:, 0], one.v_h[:, 1]),
        "force_error_mean": np.hypot(*(one.gamma[:, :2] - one.f_c[:, :2]).T),
        "slack_fraction": (one.tension == 0.0).astype(float),
    }
    assert set(signals) == set(CHECKED)
    for name, x in signals.items():
        np.testing.assert_allclose(conv.first[name][0], x[first].mean(), rtol=1e-12, err_msg=name)
        np.testing.assert_allclose(conv.second[name][0], x[second].mean(), rtol=1e-12)
    gamma = np.hypot(one.gamma[win, 0], one.gamma[win, 1]).mean()
    scale = max(gamma, signals["cable_force_planar_mean"][win].mean(), 0.1)
    np.testing.assert_allclose(conv.tolerance["force_error_mean"][0], RTOL * scale, rtol=1e-12)


def test_the_slow_gamma_h_member_is_flagged_and_the_gamma_member_is_not():
    # issue #8: b_A = 100 kg/s under Γ_H still approaches Theorem 5's 3 N at 60 s (2.45 N);
    # Γ at b_A = 13 kg/s has long settled.
    batch = simulate_batch(
        [
            FAR.with_updates({"controller.law": "gamma_h", "robot.b_a": 100.0}),
            FAR.with_updates({"controller.law": "gamma", "robot.b_a": 13.0}),
        ]
    )
    conv = batch.convergence
    assert conv.converged.tolist() == [False, True]
    assert not conv.flags["cable_force_planar_mean"][0]
    assert (
        conv.drift["cable_force_planar_mean"][0] > 10 * conv.tolerance["cable_force_planar_mean"][0]
    )
    assert "cable_force_planar_mean" in conv.describe(0)[0] and conv.describe(1) == []


# Clear cases, chosen from a scan of law × b_A ∈ {13, 30, 60, 100} × b_H ∈ {30, 40} at the
# default 60 s (all 16 agreed): members whose single-run drift is below a quarter of the
# tolerance on every metric, or above five times it on the felt force; a borderline member
# (Γ at b_A = 100, b_H = 40: 0.4–1.7 tolerances) would test the two tests' noise handling,
# not the batch sums.
CLEAR = [
    ("gamma", 13.0, True),
    ("gamma", 30.0, True),
    ("gamma_h", 13.0, True),
    ("gamma_h", 60.0, False),
    ("gamma_h", 100.0, False),
]


@pytest.fixture(scope="module")
def clear_cases():
    group = [
        FAR.with_updates({"controller.law": law, "robot.b_a": b_a, "human.b_h": 40.0})
        for law, b_a, _ in CLEAR
    ]
    return group, simulate_batch(group).convergence


@pytest.mark.parametrize("j", range(len(CLEAR)))
def test_batch_flags_agree_with_the_single_run_test_on_clear_cases(clear_cases, j):
    group, conv = clear_cases
    single = simulate(group[j]).convergence
    ratio = {m: abs(single[m].drift) / single[m].tolerance for m in CHECKED}
    settled = CLEAR[j][2]
    # the case is clear for the single-run test
    assert max(ratio.values()) < 0.25 if settled else ratio["cable_force_planar_mean"] > 5
    assert {m: bool(conv.flags[m][j]) for m in METRIC_NAMES} == single.flags
    assert bool(conv.converged[j]) is settled
    if not settled:  # two estimates of one drift: the two-block line and the ten-block fit
        for m in ("cable_force_planar_mean", "human_speed_mean", "force_error_mean"):
            np.testing.assert_allclose(conv.drift[m][j], single[m].drift, rtol=0.05)
