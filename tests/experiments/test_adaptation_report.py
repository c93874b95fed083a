"""``aeroguide reproduce`` with the adaptive arms (issue #11 item 5): report.md's section, the
summary's ``adaptation`` block and the claims, from the command line."""

import json

from typer.testing import CliRunner

from aeroguide.cli import app
from aeroguide.experiments.claims import evaluate_adaptation_claims

SHORT = {"duration": 6.0, "window": 3.0, "n_subjects": 1, "speeds": "[0.075,0.2]",
         "b_a_gamma_h": "[180,60]", "changing_segment": 4.0, "changing_window": 2.0}  # fmt: skip
IDS = ["adaptive_no_worse_than_tuned", "adaptive_taut_no_stops",
       "walk_adaptive_no_worse_than_best_fixed", "walk_adaptive_stable",
       "walk_slow_tuned_fails_fast"]  # fmt: skip


def test_reproduce_reports_the_adaptive_arms(tmp_path):
    out = tmp_path / "rep"
    args = ["reproduce", "--out", str(out), "--json", "--no-sensitivity", "--no-animation"]
    r = CliRunner().invoke(app, args + [f"--set={k}={v}" for k, v in SHORT.items()])
    assert r.exit_code == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["n_runs"] == 6  # 2 speeds × (Γ, Γ_H, Γ_H adaptive)
    ad = summary["adaptation"]
    assert ad["method"] == "rls" and [c["id"] for c in ad["claims"]] == IDS
    assert [a["b_a_hand_tuned"] for a in ad["arms"]] == [180.0, 60.0]
    assert {(w["arm"], w["segment"]) for w in ad["walk"]} == {
        (a, s) for a in ("slow_tuned", "fast_tuned", "adaptive") for s in range(3)
    }
    text = (out / "report.md").read_text()
    assert "## Online adaptation of b_A (issue #11)" in text
    assert "Changing walk (0.075 → 0.2 → 0.1 m/s, 4 s per segment" in text
    for c in ad["claims"]:
        assert c["claim"] in text
    runs = json.loads((out / "results.json").read_text())
    assert sum(r["controller"] == "gamma_h_adaptive" for r in runs) == 2


def test_no_adaptation_no_section(tmp_path):
    args = ["reproduce", "--out", str(tmp_path), "--json", "--no-sensitivity", "--no-animation",
            "--set=adaptation=none"] + [f"--set={k}={v}" for k, v in SHORT.items()]  # fmt: skip
    r = CliRunner().invoke(app, args)
    assert r.exit_code == 0, r.stderr
    assert json.loads(r.stdout)["adaptation"] is None
    assert "Online adaptation" not in (tmp_path / "report.md").read_text()


def _row(c, v, e, stops=0):
    return {"controller": c, "speed": v, "subject": 1, "force_error_mean": e,
            "force_error_std": 0.0, "slack_fraction": 0.0, "stop_and_go_cycles": stops,
            "gate_stops": 0}  # fmt: skip


def test_claims_decide_on_the_numbers():
    """5 % worse than the hand-tuned gain is within the tolerance, 6 % is not; a stop fails."""
    fixed = _row("gamma_h", 0.1, 0.2)
    ok = evaluate_adaptation_claims([fixed, _row("gamma_h_adaptive", 0.1, 0.21)], [])
    assert [c["verdict"] for c in ok] == ["confirmed", "confirmed"]
    bad = evaluate_adaptation_claims([fixed, _row("gamma_h_adaptive", 0.1, 0.212, stops=1)], [])
    assert [c["verdict"] for c in bad] == ["not confirmed", "not confirmed"]
