"""The gating rule at the command line: a too coarse step is refused (or warned with
--allow-coarse-step), analyze / scenario check exit 1 exactly when simulate refuses, and the
CLI refuses exactly what the API refuses."""

from __future__ import annotations

import itertools
import json

import pytest
from cli_checks import assert_bad_input
from typer.testing import CliRunner

from aeroguide.cli import app
from aeroguide.params import Scenario
from aeroguide.sim import CoarseStepError, UnstableScenarioError, simulate

COARSE = ["--set", "sim.dt=0.5", "--set", "sim.duration=20"]
UNSTABLE = ["--set", "controller.law=gamma_h", "--set", "robot.b_a=150"]


def run(*args: str):
    return CliRunner().invoke(app, list(args))


def test_the_issue_step_is_refused():
    assert_bad_input(
        run("simulate", *COARSE),
        "sim.dt = 0.5 s",
        "largest safe step 0.147 s for rk4",
        "|R(λ·dt)| ≤ 1",
        "--allow-coarse-step",
    )


def test_allow_coarse_step_turns_it_into_a_warning():
    res = run("simulate", *COARSE, "--allow-coarse-step", "--json")
    assert res.exit_code == 0, res.stderr
    warnings = json.loads(res.stdout)["warnings"]
    assert any(w.startswith("coarse step: sim.dt = 0.5 s") for w in warnings)
    res = run("simulate", *COARSE, "--allow-coarse-step")
    assert res.exit_code == 0 and "aeroguide: warning: coarse step:" in res.stderr


def test_default_step_passes():
    res = run("simulate", "--set", "sim.duration=2", "--json")
    assert res.exit_code == 0, res.stderr
    assert not any(w.startswith("coarse step") for w in json.loads(res.stdout)["warnings"])


def test_analyze_reports_the_step_and_exits_1_when_a_condition_fails():
    res = run("analyze", "--json")
    assert res.exit_code == 0, res.stderr
    step = json.loads(res.stdout)["step_size"]
    assert step["ok"] and step["method"] == "rk4"
    assert step["fastest_mode_rad_s"] == pytest.approx(10.05, abs=0.01)
    assert step["dt_limit"] == pytest.approx(0.147, abs=0.001)
    res = run("analyze", *COARSE, "--json")
    assert res.exit_code == 1
    assert json.loads(res.stdout)["step_size"]["reasons"]
    res = run("analyze", *UNSTABLE)
    assert res.exit_code == 1 and "NOT certified" in res.stdout
    assert run("analyze", "--set", "human.b_h=-1").exit_code == 2  # bad input stays 2


def test_scenario_check_exits_1_when_simulate_would_refuse():
    ok = run("scenario", "check")
    assert ok.exit_code == 0 and ok.stdout.startswith("ok:")
    for args, tag in ((UNSTABLE, "unstable:"), (COARSE, "coarse step:")):
        res = run("scenario", "check", *args)
        assert res.exit_code == 1 and tag in res.stderr and res.stdout == ""
    assert run("scenario", "check", "--set", "human.m_h=0").exit_code == 2


def test_sweep_refuses_coarse_members_unless_allowed():
    args = ["sweep", "--set", "sim.duration=20", "-a", "sim.dt=[0.001, 0.5]"]
    assert_bad_input(run(*args), "1 of 2 members", "sim.dt=0.5", "--allow-coarse-step")
    res = run(*args, "--allow-coarse-step", "--json")
    assert res.exit_code == 0, res.stderr
    assert json.loads(res.stdout)["warnings"][0].startswith(
        "coarse step: 1 of 2 members, e.g. sim.dt = 0.5 s"
    )


GRID = list(
    itertools.product(
        ["gamma", "gamma_h"], [13.0, 150.0], [0.001, 0.05, 0.5], ["zoh", "continuous"]
    )
)


@pytest.mark.parametrize("law,b_a,dt,mode", GRID)
def test_cli_refuses_exactly_what_the_api_refuses(law, b_a, dt, mode):
    sets = {
        "controller.law": law,
        "robot.b_a": b_a,
        "sim.dt": dt,
        "sim.duration": 1.0,
        "sim.control_mode": mode,
    }
    args = [a for k, v in sets.items() for a in ("--set", f"{k}={json.dumps(v)}")]
    try:
        simulate(Scenario().with_updates(sets))
        refused = None
    except (UnstableScenarioError, CoarseStepError) as exc:
        refused = exc
    res = run("simulate", *args, "--json")
    assert res.exit_code == (0 if refused is None else 2), res.stderr
    for command in (("analyze", "--json"), ("scenario", "check")):
        assert run(*command, *args).exit_code == (0 if refused is None else 1)
    if refused is not None:
        flag = "--allow-coarse-step" if isinstance(refused, CoarseStepError) else "--allow-unstable"
        assert flag in res.stderr
