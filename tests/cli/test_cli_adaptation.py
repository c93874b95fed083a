"""controller.adaptation and human.b_h_steps from the command line: simulate --realistic
reports the estimate, b_A and the re-convergence time; the ideal simulator refuses them;
analyze reports the schedule."""

import json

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


def test_ideal_simulate_refuses_adaptation_and_b_h_steps():
    assert_bad_input(
        CliRunner().invoke(app, ["simulate", *ADAPT]),
        "controller.adaptation = 'rls' runs in the guidance node",
    )
    assert_bad_input(
        CliRunner().invoke(app, ["simulate", "-s", "human.b_h_steps=[[1.0, 20.0]]"]),
        "human.b_h_steps = [[1.0, 20.0]] runs in the realistic simulator only",
    )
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
