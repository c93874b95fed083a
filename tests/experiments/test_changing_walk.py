"""Issue #11's tests of the reproduction's adaptive arms (item 5, "How we will know it works").

(i) On a grid of subjects and speed changes with the realistic delays (``Realism()``: force
800 Hz / 2.5 ms, handle and pose 100 Hz / 10 ms, Savitzky–Golay v̂_H, 4 Hz tracking),
adaptation never becomes unstable, oscillating or stop-and-go (the stability map's
simulation check, slack, gate stops and stop-and-go cycles), where the fixed b_A tuned for the
slow walk does once the human speeds up. *Which realistic setting makes the slow-tuned gain
fail*: not a delay. The exact limit table of the node's sampled loop
(:func:`aeroguide.experiments.tuning.b_a_limits_many`, as
:func:`aeroguide.analysis.linear_report.b_a_limits`) gives the same upper limit of b_A at
b_H = 10, 15 and 40 kg/s, the node's RK4 step ``2.7853 M_A / T`` = 1392.6 kg/s
(:func:`aeroguide.analysis.delay_bounds.rk4_max_b_a`), for the default delays and for 100 ms
handle, pose and force latencies: the loop has no b_H-dependent instability to find
(``test_the_upper_limit_of_b_a_does_not_fall_with_b_h``). What makes the slow-tuned 180 kg/s
fail is a stronger gait ripple of the handle velocity, α = 0.3 (``population.gait_ratio``; the
nominal 0.2 is an assumption, the form is vyas2021's biased sinusoid): at 0.2 m/s the felt
force then oscillates beyond the check's 0.1 ‖γ‖ in some subjects (``oscillating``,
``growing``), while the adapted gain never does. The cause is the isotropic gain's *vertical*
entry: the same 180 kg/s in the plane with a vertical B_A of 32 kg/s is ok in every segment
(``test_the_slow_tuned_failure_is_its_vertical_damping``).

(ii) The force error under adaptation is no worse than the best fixed Γ_H gain of the paper's
form ``B_A = b_A I`` at every speed, within :data:`aeroguide.experiments.claims.ADAPT_FORCE_TOL`
(5 %: the arms share subjects and noise, and the paired ratio moves by at most ±4 % between
seeds 0–3). It is *not* no worse than a fixed anisotropic gain (planar 180, vertical 32 kg/s):
that test is a strict expected failure, with the measured numbers.
"""

import numpy as np
import pytest

from aeroguide.analysis.delay_bounds import rk4_max_b_a
from aeroguide.experiments.changing_walk import (
    WALK_ARMS,
    changing_runs,
    run_changing_walk,
    segment_rows,
)
from aeroguide.experiments.claims import ADAPT_FORCE_TOL
from aeroguide.experiments.reproduce import ReproduceConfig, build_runs
from aeroguide.experiments.tuning import b_a_limits_many
from aeroguide.params import with_dotted_updates
from aeroguide.realism import Realism
from aeroguide.sim.realistic import simulate_realistic_batch
from aeroguide.sim.realistic_result import RealisticRun

SCHEDULES = ((0.075, 0.2, 0.1), (0.1, 0.2, 0.075))
"""Speed changes of the grid [m/s]: the issue's walk and its reverse start."""


def _walk(gait_ratio: float, speeds) -> list[dict]:
    cfg = ReproduceConfig(
        seed=7, n_subjects=4, changing_speeds=speeds, changing_segment=40.0,
        changing_window=15.0,
    ).with_updates({"population.gait_ratio": gait_ratio})  # fmt: skip
    return run_changing_walk(cfg)[0]


@pytest.fixture(scope="module")
def grid() -> dict[float, list[dict]]:
    """The changing walk of 4 subjects (seed 7, not the reproduction's) for each schedule, at
    the nominal gait ripple α = 0.2 and at α = 0.3; 40 s segments."""
    return {a: [r for sp in SCHEDULES for r in _walk(a, sp)] for a in (0.2, 0.3)}


def test_the_upper_limit_of_b_a_does_not_fall_with_b_h():
    cfg = ReproduceConfig()
    base = cfg.base_scenario().with_updates({"controller.law": "gamma_h"})
    sc = [base.with_updates({"human.b_h": b}) for b in (10.0, 15.0, 40.0)]
    rk4 = rk4_max_b_a(cfg.M_a, cfg.control_dt)
    for upd in ({}, {f"sensing.{k}.latency": 0.1 for k in ("handle", "robot", "force")}):
        realism = with_dotted_updates(Realism(), upd)
        b_max, b_min = b_a_limits_many(sc, realism)
        assert b_max == pytest.approx([rk4] * 3, rel=2e-3), upd
        assert all(b < 60.0 for b in b_min)  # the fast-tuned gain is inside, too


@pytest.mark.parametrize("gait_ratio", [0.2, 0.3])
def test_adaptation_never_unstable_oscillating_or_stop_and_go(grid, gait_ratio):
    rows = [r for r in grid[gait_ratio] if r["arm"] == "adaptive"]
    assert len(rows) == 4 * 3 * len(SCHEDULES)
    bad = [(r["subject"], r["speed"], r["status"]) for r in rows if r["status"] != "ok"]
    assert not bad
    assert all(r["slack_fraction"] == 0.0 for r in rows)
    assert all(r["gate_stops"] == 0 and r["stop_and_go_cycles"] == 0 for r in rows)


def test_the_slow_tuned_failure_is_its_vertical_damping():
    """The slow-tuned planar 180 kg/s with the adaptive arm's vertical 32 kg/s, on the α = 0.3
    grid's first schedule: every segment ok."""
    cfg = ReproduceConfig(
        seed=7, n_subjects=4, changing_speeds=SCHEDULES[0], changing_segment=40.0,
        changing_window=15.0,
    ).with_updates({"population.gait_ratio": 0.3})  # fmt: skip
    info, runs = changing_runs(cfg)
    pick = [j for j, d in enumerate(info) if d["arm"] == "slow_tuned"]
    runs = [RealisticRun(runs[j].scenario.with_updates({"robot.b_a": [180.0, 180.0, 32.0]}),
                         runs[j].subject, runs[j].realism) for j in pick]  # fmt: skip
    res = simulate_realistic_batch(runs, record_every=cfg.record_every, allow_unstable=True)
    rows = segment_rows(cfg, [info[j] for j in pick], res)
    assert [r["status"] for r in rows] == ["ok"] * len(rows)


def test_the_slow_tuned_gain_fails_once_the_human_speeds_up(grid):
    """At α = 0.3 some subject's fast segment under the slow-tuned 180 kg/s is not ok, and
    its failures are all at speeds above the slow walk it was tuned for."""
    slow = [r for r in grid[0.3] if r["arm"] == "slow_tuned"]
    failed = [r for r in slow if r["status"] != "ok"]
    assert any(r["speed"] == 0.2 for r in failed)
    assert all(r["speed"] > 0.075 for r in failed)
    assert all(r["status"] != "diverged" for r in slow)  # linearly stable (the table above)


@pytest.mark.parametrize("gait_ratio", [0.2, 0.3])
def test_walk_force_error_no_worse_than_the_better_fixed_gain(grid, gait_ratio):
    """Per schedule and segment, the adaptive arm's mean over subjects against the better of
    the slow- and fast-tuned fixed gains."""
    rows = grid[gait_ratio]
    for k, sp in enumerate(SCHEDULES):
        part = rows[k * 4 * len(WALK_ARMS) * 3 : (k + 1) * 4 * len(WALK_ARMS) * 3]
        for seg in range(3):
            e = {
                arm: np.mean([r["force_error_mean"] for r in part
                              if r["arm"] == arm and r["segment"] == seg])
                for arm in WALK_ARMS
            }  # fmt: skip
            best = min(e["slow_tuned"], e["fast_tuned"])
            assert e["adaptive"] <= (1 + ADAPT_FORCE_TOL) * best, (sp, seg, e)


FIXED = (32.0, 60.0, 100.0, 180.0)
"""Fixed Γ_H gains B_A = b_A I [kg/s] (the paper's form) compared at every speed: the paper's
180 / 100 / 60 and the adaptation's certified fallback 32 (= its vertical B_A, adaptive_b_a)."""
ANISOTROPIC = ((180.0, 180.0, 32.0),)
"""A fixed gain the paper's form excludes: planar 180, vertical 32 kg/s [kg/s]."""


@pytest.fixture(scope="module")
def fixed_speed_errors() -> dict:
    """Mean force error over the reproduction's 3 subjects per (speed, arm): the adaptive arm
    and every fixed gain, on common random numbers (100 s runs, 40 s window)."""
    cfg = ReproduceConfig(duration=100.0, window=40.0, changing_speeds=())
    info, runs = build_runs(cfg)
    arms, batch = [], []
    for d, r in zip(info, runs, strict=True):
        if d["controller"] == "gamma_h_adaptive":
            arms.append((d["speed"], "adaptive"))
            batch.append(r)
        elif d["controller"] == "gamma_h":
            for b in FIXED + ANISOTROPIC:
                arms.append((d["speed"], b))
                batch.append(RealisticRun(r.scenario.with_updates({"robot.b_a": b}), r.subject,
                                          r.realism))  # fmt: skip
    res = simulate_realistic_batch(batch, record_every=8, allow_unstable=True)
    err: dict = {}
    for key, rr in zip(arms, res, strict=True):
        err.setdefault(key, []).append(rr.metrics["force_error_mean"])
    return {k: float(np.mean(v)) for k, v in err.items()}


@pytest.mark.parametrize("speed", [0.075, 0.1, 0.2])
def test_force_error_no_worse_than_the_best_fixed_gain_at_every_speed(fixed_speed_errors, speed):
    err = fixed_speed_errors
    best = min(err[(speed, b)] for b in FIXED)
    assert err[(speed, "adaptive")] <= (1 + ADAPT_FORCE_TOL) * best, err


@pytest.mark.xfail(
    strict=True,
    reason="measured: the fixed planar 180 / vertical 32 kg/s has an 11-25 % lower force "
    "error than adaptation at every speed in the 160 s reproduction, seed 0 (the schedule's "
    "Theorem 5 cap 0.8·4·b̂_H keeps the planar b_A below it; the exact limit is 1392 kg/s)",
)
@pytest.mark.parametrize("speed", [0.075, 0.1, 0.2])
def test_force_error_no_worse_than_a_fixed_anisotropic_gain(fixed_speed_errors, speed):
    err = fixed_speed_errors
    best = min(err[(speed, b)] for b in ANISOTROPIC)
    assert err[(speed, "adaptive")] <= (1 + ADAPT_FORCE_TOL) * best, err
