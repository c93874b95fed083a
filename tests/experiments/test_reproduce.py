"""The reproduction of the experimental validation: Table I, determinism, the measured claims
and a golden regression of its headline numbers.

Regenerate the golden file (after an intended change of the models or defaults) with::

    AEROGUIDE_REGENERATE_GOLDEN=1 pytest tests/experiments/test_reproduce.py -k golden

and review the diff of ``tests/experiments/golden_reproduce.json``.
"""

import json
import os
from pathlib import Path

import numpy as np
import pytest

from aeroguide.analysis.theory import TAB_DAMPING_SUMMARY
from aeroguide.experiments.claims import aggregate, evaluate_claims
from aeroguide.experiments.reproduce import LAWS, ReproduceConfig, build_runs, run_reproduction
from aeroguide.experiments.table import table1_csv, table1_rows

GOLDEN = Path(__file__).with_name("golden_reproduce.json")
HEADLINE = ("force_error_mean", "force_error_std", "human_speed_mean", "cable_force_planar_mean",
            "slack_fraction", "stop_and_go_cycles")  # fmt: skip


@pytest.fixture(scope="module")
def default_rep():
    return run_reproduction(ReproduceConfig())


def test_table1_is_the_papers(default_rep):
    rows = table1_rows(default_rep.config)
    assert [(r["v_mean"], r["b_h"], r["four_b_h"], r["b_a"]) for r in rows] == [
        tuple(row) for row in TAB_DAMPING_SUMMARY
    ]
    assert [r["b_a_below_limit"] for r in rows] == [False, True, False]  # 180 > 160, 60 = 60
    assert table1_csv(rows).splitlines()[0] == "v_mean,b_h,four_b_h,b_a,b_a_below_limit"


def test_design_of_the_experiment(default_rep):
    runs = default_rep.runs
    assert len(runs) == 27
    arms = ("gamma", "gamma_h", "gamma_h_adaptive")
    assert {(r["controller"], r["speed"], r["subject"]) for r in runs} == {
        (c, v, k) for c in arms for v in (0.075, 0.1, 0.2) for k in (1, 2, 3)
    }
    for r in runs:
        assert r["b_a"] == {"gamma": 13.0, "gamma_h_adaptive": 32.0}.get(
            r["controller"], {0.075: 180.0, 0.1: 100.0, 0.2: 60.0}[r["speed"]]
        )
    # the adaptive arm adapts: at the slow walk its b_A ends far above its fallback 32 kg/s
    assert all(r["b_a_final"] > 64.0 for r in runs
               if r["controller"] == "gamma_h_adaptive" and r["speed"] == 0.075)  # fmt: skip
    # common random numbers: every arm of a subject and speed shares the sensor noise seed
    seeds = {(r["speed"], r["subject"], r["controller"]): r["seed"] for r in runs}
    assert all(seeds[(v, k, "gamma")] == seeds[(v, k, c)] for v, k, c in seeds)
    # the changing walk: 3 arms × 3 subjects × 3 segments at the speeds
    walk = default_rep.walk
    assert len(walk) == 27
    assert [w["speed"] for w in walk[:3]] == [0.075, 0.2, 0.1]
    assert {w["b_a"] for w in walk} == {180.0, 60.0, 32.0}
    # subjects differ, and keep their traits across speeds
    info, _ = build_runs(ReproduceConfig())
    b = {(d["speed"], d["subject"]): d["b_h_subject"] / d["b_h_nominal"] for d in info}
    assert len({round(b[(0.1, k)], 9) for k in (1, 2, 3)}) == 3
    assert b[(0.075, 2)] == pytest.approx(b[(0.2, 2)])


def test_deterministic_and_independent_of_chunking(default_rep):
    again = run_reproduction(ReproduceConfig(), chunk=5)
    assert again.runs == default_rep.runs
    other = run_reproduction(ReproduceConfig(seed=1))
    assert other.runs != default_rep.runs


def test_measured_claims_pinned(default_rep):
    """The honest outcome under the default realistic model (see report.md): the force-error
    claims hold; the slack claim under Γ does not. The subjects keep the instructed 0.2 m/s on
    average (oral feedback), so the felt force γ − b_A v falls to ≈ 0.4–0.6 N with dips below
    the force at which the modelled subjects stop: their gate stops and goes (gate_stops), but
    they brake only briefly, so the body never stops (no stop_and_go_cycles)."""
    claims = {c["id"]: c for c in evaluate_claims(
        default_rep.runs, 3.0, {0.075: (180.0, 160.0), 0.1: (100.0, 120.0), 0.2: (60.0, 60.0)}
    )}  # fmt: skip
    confirmed = {k for k, c in claims.items() if c["verdict"] == "confirmed"}
    assert confirmed == {
        "gamma_error_grows",
        "gamma_oscillation_grows",
        "gamma_h_below_gamma",
        "gamma_h_speed_independent",
        "gamma_h_taut",
        "gamma_h_no_stop_and_go",
        "b_a_above_limit_stable",
        "gamma_stop_and_go",
    }
    assert set(claims) - confirmed == {"gamma_felt_near_zero"}
    agg = aggregate(default_rep.runs)
    g = [agg[("gamma", v)] for v in (0.075, 0.1, 0.2)]
    h = [agg[("gamma_h", v)] for v in (0.075, 0.1, 0.2)]
    # Γ's stop-and-go is at the gate, not in the body's speed; Γ_H's gate never stops
    assert g[-1]["gate_stops"] >= 1.0 and g[-1]["stop_and_go_cycles"] < 1.0
    assert all(a["gate_stops"] == 0.0 for a in h)
    # Γ: the error follows eqn:cableForce_posCtrlSat, error = b_A · v (13 kg/s)
    for a in g:
        # within 5%: the mean speed includes the gait ripple, the error follows the mean velocity
        assert a["force_error_mean"] == pytest.approx(13.0 * a["human_speed_mean"], rel=0.05)
    assert 0.5 < g[-1]["cable_force_planar_mean"] < 1.5  # reduced, not near zero
    assert all(a["force_error_mean"] < 0.1 * 3.0 for a in h)
    assert all(a["slack_fraction"] == 0.0 for a in g + h)


def test_paper_model_variant_follows_theory():
    """The paper's model (ideal everything, passive subjects): Γ's error b_A v* with
    v* = γ/(b_A + b_H) (eqn:equilibria:positionControllerSat:velocity); Γ_H's error ≈ 0."""
    cfg = ReproduceConfig().with_updates(
        {"subjects": "passive", "realism.sensing.mode": "ideal",
         "realism.estimator.method": "measured", "realism.tracking.mode": "ideal",
         "n_subjects": 1, "duration": 40.0, "window": 10.0}
    )  # fmt: skip
    agg = aggregate(run_reproduction(cfg).runs)
    for v in (0.075, 0.1, 0.2):
        b_h = 3.0 / v
        assert agg[("gamma", v)]["force_error_mean"] == pytest.approx(
            13.0 * 3.0 / (13.0 + b_h), rel=0.01
        )
        assert agg[("gamma_h", v)]["force_error_mean"] < 0.01 * 3.0


def _headline(rep) -> dict:
    agg = aggregate(rep.runs)
    return {f"{law}@{v:g}": {k: agg[(law, v)][k] for k in HEADLINE} for (law, v) in sorted(agg)}


def test_golden_headline_numbers(default_rep):
    now = _headline(default_rep)
    if os.environ.get("AEROGUIDE_REGENERATE_GOLDEN"):
        GOLDEN.write_text(json.dumps({
            "regenerate": "AEROGUIDE_REGENERATE_GOLDEN=1 pytest tests/experiments/"
                          "test_reproduce.py -k golden",
            "seed": default_rep.config.seed,
            "headline": now,
        }, indent=2) + "\n")  # fmt: skip
    gold = json.loads(GOLDEN.read_text())
    assert gold["seed"] == default_rep.config.seed
    assert set(gold["headline"]) == set(now)
    for key, metrics in gold["headline"].items():
        for m, v in metrics.items():
            assert now[key][m] == pytest.approx(v, rel=1e-6, abs=1e-9), (key, m)


def test_config_errors_name_the_field():
    with pytest.raises(ValueError, match="b_a_gamma_h"):
        ReproduceConfig(speeds=(0.1, 0.2))
    with pytest.raises(ValueError, match="window"):
        ReproduceConfig(window=200.0)  # longer than the 160 s run
    with pytest.raises(ValueError, match="extra"):
        ReproduceConfig().with_updates({"realism.tracking.bandwidth": 2.0})


def test_start_with_the_desired_force():
    """The robot starts where the taut cable gives the standing human f_c = γ = (3, 0, f_z)."""
    s = ReproduceConfig().base_scenario()
    f = np.array([3.0, 0.0, s.controller.f_z])
    length = s.cable.l_c + np.linalg.norm(f) / s.cable.k_c
    np.testing.assert_allclose(s.initial_state()[6:9], f / np.linalg.norm(f) * length)


# ----------------------------------------------------------------- convergence of the window

ONE = {"speeds": [0.075], "b_a_gamma_h": [180.0], "n_subjects": 1, "adaptation": "none"}


def test_noisy_realistic_runs_pass_the_convergence_check_once_settled():
    """Sensor noise, gait ripple and the reactive subject are not drift: settled runs pass."""
    rep = run_reproduction(ReproduceConfig().with_updates({**ONE, "duration": 160.0,
                                                           "window": 80.0}))  # fmt: skip
    assert [(r["converged"], r["unsettled"]) for r in rep.runs] == [(True, [])] * 2


def test_from_rest_is_flagged_and_the_default_start_disclosed():
    """From a vertical cable Γ_H with b_A = 180 kg/s inclines with τ ≈ 47 s (b_A ‖l_c‖/‖f_c‖,
    aeroguide.analysis.settling): the felt force is still rising in a window from 20 s."""
    cfg = ReproduceConfig().with_updates({**ONE, "start": "rest", "duration": 80.0,
                                          "window": 60.0})  # fmt: skip
    rep = run_reproduction(cfg)
    gamma_h = next(r for r in rep.runs if r["controller"] == "gamma_h")
    assert not gamma_h["converged"] and "cable_force_planar_mean" in gamma_h["unsettled"]
    assert gamma_h["cable_force_planar_mean"] < 0.9 * 3.0
    assert cfg.base_scenario().initial.p_r is None
    p_r = ReproduceConfig().base_scenario().initial.p_r  # steady-state angle atan(3/5)
    assert np.degrees(np.arctan2(p_r[0], p_r[2])) == pytest.approx(np.degrees(np.arctan(0.6)))


def test_default_reproduction_is_settled(default_rep):
    """The README's main job: after the default 80 s warm-up every metric of every run passes
    the drift test (with the 20 s warm-up of release 0.1, 10 of 18 runs failed it)."""
    assert default_rep.config.duration - default_rep.config.window == 80.0
    paper = [r for r in default_rep.runs if r["controller"] in LAWS]
    assert [r["unsettled"] for r in paper if not r["converged"]] == []
    # the subjects' oral feedback brings every average speed to the instructed one, except
    # under Γ at 0.2 m/s, where a felt force near the stop threshold slows some subjects down
    for r in default_rep.runs:
        if (r["controller"], r["speed"]) != ("gamma", 0.2):
            assert r["human_speed_mean"] == pytest.approx(r["speed"], rel=0.01)


def test_report_discloses_start_and_flags_unsettled_runs(default_rep):
    from aeroguide.experiments.report import render_report, summarize

    summary = summarize(default_rep)
    text = render_report(default_rep, summary, {})
    assert "the robot starts at the steady-state cable angle, 31.0° from the vertical" in text
    assert "## Convergence of the steady-state metrics" in text
    bad = [r for r in default_rep.runs if not r["converged"]]
    assert len(summary["unsettled_runs"]) == len(bad)
    # the paper's arms pass; what the adaptive arm leaves unsettled is flagged, not hidden
    assert all(r["controller"] == "gamma_h_adaptive" for r in bad)
    if bad:
        assert f"**{len(bad)} of 27 runs do not pass**" in text
        assert summary["warnings"][0].startswith(f"unsettled: {len(bad)} of 27 runs")
    else:
        assert "All 27 runs pass." in text and summary["warnings"] == []
    short = ReproduceConfig().with_updates({**ONE, "duration": 40.0, "window": 30.0})
    rep = run_reproduction(short)  # a 10 s warm-up: the subjects' pace is still settling
    summary = summarize(rep)
    n = len(summary["unsettled_runs"])
    assert n > 0 and f"**{n} of 2 runs do not pass**" in render_report(rep, summary, {})
    assert summary["warnings"][0].startswith(f"unsettled: {n} of 2 runs")
