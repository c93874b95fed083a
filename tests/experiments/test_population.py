"""Population studies: rows independent of the chunking, the shares of subjects consistent
with the per-subject verdicts, exact Clopper–Pearson intervals, and the figures."""

import io

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from scipy.stats import beta

from aeroguide.experiments import figures as F
from aeroguide.experiments.claims import evaluate_claims
from aeroguide.experiments.population import (
    RUN_COLUMNS,
    check_subject_count,
    claim_shares,
    run_chunk,
    run_population,
    subject_rows,
    subject_verdicts,
)
from aeroguide.experiments.population_report import distributions, results_csv
from aeroguide.experiments.reproduce import ReproduceConfig
from aeroguide.realism.population import draw_members

SHORT = ReproduceConfig().with_updates({"duration": 3.0, "window": 1.5})
LIMITS = {0.075: (180.0, 160.0), 0.1: (100.0, 120.0), 0.2: (60.0, 60.0)}


@pytest.fixture(scope="module")
def pop():
    return run_population(SHORT, 5, chunk=2)


def test_rows_do_not_depend_on_the_chunking(pop):
    assert len(pop.runs) == 5 * 3 * 2
    assert [r["subject"] for r in pop.runs[::6]] == [1, 2, 3, 4, 5]
    assert all(list(r) == list(RUN_COLUMNS) for r in pop.runs)
    for chunk in (1, 5):
        other = run_population(SHORT, 5, chunk=chunk)
        assert other.runs == pop.runs
        assert results_csv(other.runs) == results_csv(pop.runs)  # byte for byte
    # a subject's rows depend on its own index only, not on N or its chunk-mates
    assert run_chunk(SHORT, [3]) == pop.runs[18:24]
    assert run_population(SHORT, 2).runs == pop.runs[:12]
    assert run_population(SHORT.with_updates({"seed": 1}), 5).runs != pop.runs


def test_design_and_common_random_numbers(pop):
    runs = pop.runs
    for r in runs:
        assert r["b_a"] == (13.0 if r["controller"] == "gamma" else
                            {0.075: 180.0, 0.1: 100.0, 0.2: 60.0}[r["speed"]])  # fmt: skip
    seeds = {(r["subject"], r["speed"], r["controller"]): r["seed"] for r in runs}
    assert all(seeds[(k, v, "gamma")] == seeds[(k, v, "gamma_h")] for k, v, _ in seeds)
    assert len({seeds[(k, 0.1, "gamma")] for k in range(1, 6)}) == 5
    # b_H from the instructed speed (tab:damping_summary) times the subject's factor
    members = {m.index: m for m in pop.members}
    for r in runs:
        factor = members[r["subject"]].traits.b_h_factor
        assert r["b_h_subject"] == pytest.approx(3.0 / r["speed"] * factor)


def test_claim_shares_match_the_per_subject_verdicts(pop):
    shares = claim_shares(pop.runs, pop.config)
    means = evaluate_claims(pop.runs, 3.0, LIMITS)
    assert [c["id"] for c in shares] == [c["id"] for c in means]
    assert [c["verdict"] for c in shares] == [c["verdict"] for c in means]
    by_subject = {}
    for r in pop.runs:
        by_subject.setdefault(r["subject"], []).append(r)
    for c in shares:
        k = sum(
            {x["id"]: x["verdict"] for x in evaluate_claims(rs, 3.0, LIMITS)}[c["id"]]
            == "confirmed"
            for rs in by_subject.values()
        )
        assert (c["subjects_confirmed"], c["subjects"], c["share"]) == (k, 5, k / 5)
        lo, hi = c["share_ci95"]
        assert lo <= c["share"] <= hi
    rows = subject_rows(pop)
    assert [r["subject"] for r in rows] == [1, 2, 3, 4, 5]
    for c in shares:
        assert sum(r[c["id"]] for r in rows) == c["subjects_confirmed"]


def _synthetic(errors_at_top: list[float]) -> list[dict]:
    """One subject per entry; Γ's error at 0.1 m/s is 1 N, at 0.2 m/s the entry: the claim
    gamma_error_grows holds exactly for the entries above 1 N."""
    runs = []
    for k, e_top in enumerate(errors_at_top, start=1):
        for law, v, e in [("gamma", 0.1, 1.0), ("gamma", 0.2, e_top),
                          ("gamma_h", 0.1, 0.1), ("gamma_h", 0.2, 0.1)]:  # fmt: skip
            runs.append({"controller": law, "speed": v, "subject": k, "force_error_mean": e,
                         "force_error_std": 0.1, "human_speed_mean": v, "human_speed_std": 0.01,
                         "cable_force_planar_mean": 3.0 - e, "slack_fraction": 0.0,
                         "near_zero_force_fraction": 0.0, "stop_and_go_cycles": 0,
                         "gate_stops": 0})  # fmt: skip
    return runs


@pytest.mark.parametrize("k, n", [(0, 4), (3, 5), (7, 7), (12, 40)])
def test_share_interval_is_clopper_pearson(k, n):
    """The exact interval from the beta quantiles (Clopper & Pearson 1934):
    [B(α/2; k, n−k+1), B(1−α/2; k+1, n−k)], 0 and 1 at the ends."""
    runs = _synthetic([2.0] * k + [0.5] * (n - k))
    cfg = ReproduceConfig(speeds=(0.1, 0.2), b_a_gamma_h=(100.0, 60.0))
    c = next(c for c in claim_shares(runs, cfg) if c["id"] == "gamma_error_grows")
    assert (c["subjects_confirmed"], c["subjects"]) == (k, n)
    lo = 0.0 if k == 0 else beta.ppf(0.025, k, n - k + 1)
    hi = 1.0 if k == n else beta.ppf(0.975, k + 1, n - k)
    assert c["share_ci95"] == pytest.approx([lo, hi], rel=1e-9, abs=1e-12)
    assert subject_verdicts(runs, cfg)[1]["gamma_error_grows"] == (k > 0)


def test_distributions_summarise_each_arm(pop):
    d = {(a["controller"], a["speed"]): a for a in distributions(pop.runs)}
    assert len(d) == 6 and all(a["n"] == 5 for a in d.values())
    x = [r["force_error_mean"] for r in pop.runs if (r["controller"], r["speed"]) == ("gamma",
         0.2)]  # fmt: skip
    a = d[("gamma", 0.2)]["force_error_mean"]
    assert a["median"] == pytest.approx(np.median(x))
    assert a["p5"] <= a["median"] <= a["p95"] and min(x) <= a["p5"]


def test_passive_subjects_keep_their_drawn_damping_and_mass():
    cfg = SHORT.with_updates({"subjects": "passive", "speeds": [0.2], "b_a_gamma_h": [60.0]})
    rows = run_chunk(cfg, [0, 1])
    m = draw_members(cfg.population_model, cfg.seed, [0, 1])
    assert [r["b_h_subject"] for r in rows[::2]] == pytest.approx(
        [15.0 * x.traits.b_h_factor for x in m]
    )


@pytest.mark.parametrize("bad", [0, -2, 1.5, "3", True, None])
def test_bad_subject_count_names_the_field(bad):
    with pytest.raises(ValueError, match=r"subjects = .* must be a whole number >= 1"):
        check_subject_count(bad)
    with pytest.raises(ValueError, match="subjects"):
        run_population(SHORT, bad)


def test_population_figures_have_units_and_one_box_per_arm(pop):
    fig = F.fig_population_metrics(pop.runs, pop.config.speeds)
    FigureCanvasAgg(fig).draw()
    fig.savefig(io.BytesIO(), format="png")
    for ax in fig.axes:
        assert "[" in ax.get_xlabel() and "[" in ax.get_ylabel()
        assert len([t for t in ax.get_xticklabels() if t.get_text()]) == 3
    shares = F.fig_claim_shares(claim_shares(pop.runs, pop.config))
    shares.savefig(io.BytesIO(), format="png")
    assert "95 %" in shares.axes[0].get_xlabel()
