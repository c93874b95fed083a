"""Convergence in the CLI: `unsettled:` warnings, --until-settled, analyze's settle time."""

from __future__ import annotations

import json

import pytest
from cli_checks import assert_bad_input
from typer.testing import CliRunner

from aeroguide.analysis.theory import saturated_steady_state
from aeroguide.cli import app
from aeroguide.params import Scenario

ISSUE = ["--set", "controller.law=gamma_h", "--set", "robot.b_a=100"]
FAR = ["--set", "reference.p_h=[100, 0, 0]"]  # stays saturated for the whole extended run


def run(*args: str):
    return CliRunner().invoke(app, list(args))


def test_issue_case_warns_unsettled_and_marks_the_metrics():
    """Γ_H, b_A = 100 kg/s, 60 s: τ ≈ b_A l_c / ‖f_c‖ ≈ 26 s, mid-transient at 30–60 s."""
    res = run("simulate", *ISSUE, "--json")
    assert res.exit_code == 0, res.stderr
    payload = json.loads(res.stdout)
    felt = [w for w in payload["warnings"] if w.startswith("unsettled: cable_force_planar_mean")]
    assert len(felt) == 1, payload["warnings"]
    assert "N over the 30 s window" in felt[0] and "per s" in felt[0]
    assert "s more to settle (τ ≈" in felt[0]
    conv = payload["convergence"]
    assert conv["converged"]["cable_force_planar_mean"] is False
    assert conv["converged"]["slack_fraction"] is True
    assert conv["checks"]["cable_force_planar_mean"]["drift"] > 0.3  # still rising [N]
    assert payload["metrics"]["cable_force_planar_mean"] < 2.6  # kept, not hidden
    text = run("simulate", *ISSUE)
    assert "aeroguide: warning: unsettled: cable_force_planar_mean" in text.stderr
    assert "2.449*" in text.stdout and "still drifting in the window" in text.stdout


def test_run_json_records_unsettled_metrics(tmp_path):
    """`simulate --out` saves the convergence verdict; old files (without it) still read."""
    from aeroguide.io.output import read_run

    res = run("simulate", *ISSUE, "--out", str(tmp_path / "run"), "--json")
    assert res.exit_code == 0, res.stderr
    path = tmp_path / "run" / "run.json"
    meta = json.loads(path.read_text("utf-8"))
    conv = meta["convergence"]
    assert conv["checked"] is True and conv["all_converged"] is False
    assert conv["converged"]["cable_force_planar_mean"] is False
    assert conv["converged"]["slack_fraction"] is True
    unsettled = [w for w in json.loads(res.stdout)["warnings"] if w.startswith("unsettled")]
    assert conv["warnings"] == unsettled
    assert not read_run(tmp_path / "run").convergence.converged
    del meta["convergence"]  # a run.json written before the block existed
    path.write_text(json.dumps(meta), "utf-8")
    assert read_run(tmp_path / "run").metrics == json.loads(res.stdout)["metrics"]


def test_until_settled_matches_theorem_5():
    """With --until-settled the felt force is Theorem 5's γ (eqn:cableForce_posCtrlHVelSat)."""
    res = run("simulate", *ISSUE, *FAR, "--until-settled", "--json")
    assert res.exit_code == 0, res.stderr
    payload = json.loads(res.stdout)
    assert not [w for w in payload["warnings"] if w.startswith("unsettled")]
    conv = payload["convergence"]
    assert conv["all_converged"] is True
    assert conv["durations_tried"] == [60.0, 120.0, 240.0]
    assert conv["duration_used"] == payload["scenario"]["sim"]["duration"] == 240.0
    s = Scenario.model_validate(payload["scenario"])
    f_star = saturated_steady_state(s).felt_force_planar
    assert f_star == pytest.approx(3.0)
    assert payload["metrics"]["cable_force_planar_mean"] == pytest.approx(f_star, rel=0.01)


def test_until_settled_cap_reached_is_reported():
    res = run("simulate", *ISSUE, *FAR, "--until-settled", "--max-duration", "90", "--json")
    assert res.exit_code == 0, res.stderr
    payload = json.loads(res.stdout)
    assert payload["convergence"]["durations_tried"] == [60.0, 90.0]
    assert any("still not settled at --max-duration 90 s" in w for w in payload["warnings"])


def test_settled_default_run_has_no_convergence_warning():
    res = run("simulate", "--json")
    payload = json.loads(res.stdout)
    assert payload["convergence"]["all_converged"] is True
    assert not [w for w in payload["warnings"] if w.startswith("unsettled")]


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--max-duration", "100"], "--max-duration needs --until-settled"),
        (["--until-settled", "--max-duration", "10"], "at least sim.duration = 60 s"),
        (["--until-settled", "--max-duration", "inf"], "must be finite"),
    ],
)
def test_until_settled_bad_input(args, needle):
    assert_bad_input(run("simulate", *args), needle)


def test_analyze_gives_the_time_to_settle():
    res = run("analyze", *ISSUE, "--json")
    d = json.loads(res.stdout)["settling"]
    # τ = b_A ‖l_c‖ / ‖f_c‖ with ‖f_c‖ = ‖(3, 0, 5)‖ N, ‖l_c‖ = 1.5 + ‖f_c‖/500 m
    f = 34**0.5
    assert d["tau_quasi_static"] == pytest.approx(100 * (1.5 + f / 500) / f)
    assert d["settled_by_window_start"] is False
    text = run("analyze", *ISSUE).stdout
    assert "time to settle" in text and "AFTER the metrics window starts" in text
    assert json.loads(run("analyze", "--json").stdout)["settling"]["settled_by_window_start"]
