"""controller.adaptation and human.b_h_steps from the command line: simulate (ideal and
--realistic) reports the estimate, b_A and the re-convergence time; bad steps exit 2;
analyze reports the schedule."""

import json

import numpy as np
import pytest
from cli_checks import assert_bad_input
from typer.testing import CliRunner

from aeroguide.cli import app

ADAPT = ["-s", "controller.law=gamma_h", "-s", "controller.adaptation=rls", "-s", "robot.b_a=60"]


def test_simulate_realistic_reports_the_adaptation():
    args = [*ADAPT, "-s", "human.b_h=40", "-s", "human.b_h_steps=[[3.0, 20.0]]",
            "-s", "sim.duration=8", "-s", "initial.v_h=[0.075, 0, 0]",
            "-s", "reference.p_h=[100.0, 0, 0]"]  # fmt: skip
    res = CliRunner().invoke(app, ["simulate", "--realistic", "--json", *args])
    assert res.exit_code == 0, res.stderr
    m = json.loads(res.stdout)["metrics"]
    assert m["b_h_reconverge_time_0"] <= 5.0, m
    assert abs(m["b_h_estimate_final"] - 20.0) / 20.0 == m["b_h_estimate_error_final"] < 0.1
    assert 0.0 < m["b_a_final"] < 4.0 * 20.0  # Theorem 5 at the new b_H


WALK = ["-s", "human.b_h=40", "-s", "human.b_h_steps=[[8.0, 15.0], [16.0, 30.0]]",
        "-s", "sim.duration=24", "-s", "sim.control_dt=0.01", "-s", "initial.v_h=[0.075, 0, 0]",
        "-s", "reference.p_h=[100.0, 0, 0]"]  # fmt: skip


def test_ideal_simulate_reports_the_adaptation_after_each_step():
    """The ideal simulator runs the node on exact measurements (sim.ideal_adaptive): b̂_H is
    back within 10 % in at most 5 s after each step (measured 4.0 s and 2.27 s with RLS)."""
    res = CliRunner().invoke(app, ["simulate", "--json", *ADAPT, *WALK])
    assert res.exit_code == 0, res.stderr
    out = json.loads(res.stdout)
    m = out["metrics"]
    assert m["b_h_reconverge_time_0"] <= 5.0 and m["b_h_reconverge_time_1"] <= 5.0, m
    assert abs(m["b_h_estimate_final"] - 30.0) / 30.0 == m["b_h_estimate_error_final"] < 0.01
    assert 0.0 < m["b_a_final"] < 4.0 * 30.0  # Theorem 5 at the last b_H
    assert out["predicted"] is None  # the step at 16 s lies in the window (from 12 s)
    # with the window after the last step, the prediction is that of the last step's human
    res = CliRunner().invoke(app, ["simulate", "--json", *ADAPT, *WALK, "-s",
                                   "sim.metrics_window=6"])  # fmt: skip
    assert json.loads(res.stdout)["predicted"]["v_star"] == pytest.approx([3.0 / 30.0, 0.0, 0.0])


def test_ideal_simulate_with_b_h_steps_writes_b_h_and_its_plot(tmp_path):
    args = ["simulate", "--json", "-s", "controller.law=gamma_h", "-s", "robot.b_a=50", "-s",
            "human.b_h_steps=[[20.0, 15.0], [40.0, 45.0]]", "--out", str(tmp_path)]  # fmt: skip
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.stderr
    out = json.loads(res.stdout)
    assert not any(k.startswith("b_h_") for k in out["metrics"])  # no estimate without adaptation
    assert out["predicted"] is None  # the step at 40 s lies inside the window (from 30 s)
    with np.load(tmp_path / "trajectory.npz") as z:
        t, b_h = z["t"], z["b_h"]
    assert b_h[t < 20.0].tolist() == [30.0] * int((t < 20.0).sum()) and b_h[-1] == 45.0
    assert (tmp_path / "trajectory.png").stat().st_size > 0


@pytest.mark.parametrize(
    ("value", "needle"),
    [
        ("[[8.0, 15.0], [4.0, 30.0]]", "step times must increase strictly, got [8.0, 4.0]"),
        ("[[8.0, -15.0]]", "human.b_h_steps[0][1]: value=-15.0: must be > 0"),
        ("[[3.0, 15.0], [80.0, 30.0]]",
         "human.b_h_steps[1][0] = 80.0 s must be < sim.duration = 60.0 s"),
        ("[[3.0005, 15.0]]", "human.b_h_steps[0][0] = 3.0005 s must be a whole number of "
         "control periods sim.control_dt = 0.001 s"),
    ],
    ids=["unsorted", "negative", "beyond-the-end", "off-the-grid"],
)  # fmt: skip
def test_bad_b_h_steps_exit_2_naming_the_field_value_and_rule(value, needle):
    assert_bad_input(
        CliRunner().invoke(app, ["simulate", "-s", f"human.b_h_steps={value}"]), needle
    )


def test_ideal_simulate_refuses_a_b_h_step_that_breaks_theorem_5():
    """b_A = 100 kg/s is within 0 < b_A < 4 b_H at 30 kg/s but not after the step to 20."""
    args = ["simulate", "-s", "controller.law=gamma_h", "-s", "robot.b_a=100"]
    assert CliRunner().invoke(app, [*args, "-s", "human.b_h_steps=[[2.0, 40.0]]"]).exit_code == 0
    res = CliRunner().invoke(app, [*args, "-s", "human.b_h_steps=[[2.0, 20.0]]"])
    assert_bad_input(res, "0 < b_A < 4 b_H fails", "b_H = [20.0, 20.0]", "--allow-unstable")


def test_ideal_simulate_refuses_what_it_cannot_do_with_adaptation(tmp_path):
    assert_bad_input(
        CliRunner().invoke(app, ["simulate", *ADAPT, "--bag", str(tmp_path / "bag")]),
        "--bag with controller.adaptation = 'rls'",
    )
    assert not (tmp_path / "bag").exists()
    assert_bad_input(
        CliRunner().invoke(app, ["simulate", "-s", "controller.adaptation=rls"]),
        "needs controller.law = 'gamma_h'",
    )


def test_analyze_reports_the_schedule():
    res = CliRunner().invoke(app, ["analyze", "--json", *ADAPT])
    assert res.exit_code == 0, res.stderr
    a = json.loads(res.stdout)["adaptation"]
    assert a["method"] == "rls" and a["paper_bound_b_a"] == 120.0  # 4 b_H at 30 kg/s
    assert a["scheduled_b_a"] == 0.8 * 120.0 and a["fallback_b_a"] == 32.0  # 0.8 · 4 · 10
    plain = CliRunner().invoke(app, ["analyze", "--json"])
    assert "adaptation" not in json.loads(plain.stdout)


def test_analyze_reports_the_exact_limit_table_the_node_flies_with():
    """``analyze --realistic`` gives the node's table of exact b_A limits (the adaptation's
    ``NodeConfig.b_a_limits``) with the band the schedule keeps to, ``limit_margin`` inside
    each limit; each row's upper limit is :func:`linear_report`'s own search at that b_H."""
    from aeroguide.analysis.linear_report import linear_report
    from aeroguide.cli.realistic import load_realistic

    res = CliRunner().invoke(app, ["analyze", "--realistic", "--json", *ADAPT])
    assert res.exit_code == 0, res.stderr
    a = json.loads(res.stdout)["adaptation"]
    rows, m = a["exact_limits"], a["limit_margin"]
    assert len(rows) >= 2 and [r["b_h"] for r in rows] == sorted(r["b_h"] for r in rows)
    assert rows[0]["b_h"] == a["b_h_range"][0] and rows[-1]["b_h"] == a["b_h_range"][1]
    for r in rows:
        lo, hi = r["allowed_b_a"]
        assert lo == pytest.approx((1 + m) * r["min_stable_b_a"]) and lo > r["min_stable_b_a"]
        assert hi == pytest.approx((1 - m) * r["max_stable_b_a"]) and hi < r["max_stable_b_a"]
    loaded = load_realistic(None, [])
    scenario = loaded.scenario.with_updates({"controller.law": "gamma_h", "robot.b_a": 60.0})
    first = linear_report(scenario.with_updates({"human.b_h": rows[0]["b_h"]}),
                          loaded.realism.realism())  # fmt: skip
    assert first.max_stable_b_a == pytest.approx(rows[0]["max_stable_b_a"], rel=1e-3)
