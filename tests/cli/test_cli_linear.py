"""``aeroguide analyze``'s ``"linear"`` block (aeroguide.analysis.linear_report) as the user
calls it."""

from __future__ import annotations

import json

import pytest
from cli_checks import assert_bad_input
from typer.testing import CliRunner

from aeroguide.analysis.delay_bounds import rk4_max_b_a
from aeroguide.analysis.linear_loop import spectrum_of
from aeroguide.cli import app
from aeroguide.params import Scenario

REALISTIC_GRID = ["--set", "sim.dt=0.00125", "--set", "sim.control_dt=0.01"]


def _json(*args: str, code: int = 0) -> dict:
    res = CliRunner().invoke(app, ["analyze", *args, "--json"])
    assert res.exit_code == code, res.stderr

    def no_constant(name):
        raise AssertionError(f"non-strict JSON constant {name}")

    return json.loads(res.stdout, parse_constant=no_constant)["linear"]


def test_default_scenario_is_stable_with_the_exact_time_constant():
    lin = _json()
    assert lin["model"] == "zoh" and lin["operating_point"] == "saturated"
    assert lin["stable"] is True and lin["spectral_radius"] < 1.0
    assert lin["spectral_abscissa"] < 0.0
    exact = spectrum_of([Scenario()], "continuous").time_constant()[0]
    assert lin["dominant_time_constant_s"] == pytest.approx(exact, rel=1e-3)  # ZOH at 1 ms
    assert lin["settling_time_s"] > lin["dominant_time_constant_s"]
    assert lin["max_stable_b_a"] is None and lin["b_a_search"] == [0.1, 2000.0]
    assert lin["paper_bound_b_a"] == pytest.approx(120.0)  # 4 b_H


def test_beyond_the_paper_bound_is_refused_but_linearly_stable():
    """b_A = 150 > 4 b_H: the theorems do not certify Γ_H (exit 1), the exact linear loop is
    stable all the same: the bound is sufficient, not necessary."""
    lin = _json("--set", "controller.law=gamma_h", "--set", "robot.b_a=150", code=1)
    assert lin["stable"] is True and lin["paper_bound_b_a"] == pytest.approx(120.0)


def test_realistic_limits_of_b_a():
    lin = _json("--realistic", *REALISTIC_GRID)
    assert lin["model"] == "node" and lin["control_period_s"] == pytest.approx(0.01)
    assert lin["max_stable_b_a"] == pytest.approx(rk4_max_b_a(5.0, 0.01), rel=1e-3)
    assert 5.0 < lin["min_stable_b_a"] < 13.0


def test_realistic_needs_a_grid_that_fits_the_sensors():
    # without sim.dt / sim.control_dt the realistic grid of simulate --realistic is taken;
    # a step that is no whole fraction of the 800 Hz force sensor's period is refused
    ok = CliRunner().invoke(app, ["analyze", "--realistic", "--json"])
    assert ok.exit_code == 0, ok.stderr
    assert json.loads(ok.stdout)["linear"]["control_period_s"] == 0.01
    res = CliRunner().invoke(app, ["analyze", "--realistic", "--set", "sim.dt=0.001"])
    assert_bad_input(res, "--realistic", "sim.dt", "0.00125")


def test_text_output_has_the_linear_lines():
    res = CliRunner().invoke(app, ["analyze", "--set", "controller.law=gamma_h"])
    assert res.exit_code == 0, res.stderr
    assert "linear (zoh model, about the saturated point): stable" in res.stdout
    text = " ".join(res.stdout.split())  # lines fold at the terminal width
    assert "dominant in-plane (felt-force) time constant" in text and "4·b_H = 120" in text


def test_realistic_with_a_reactive_subject_analyses_its_states():
    # realism.subject.kind=reactive: the subject's speed keeping, oral feedback and reaction
    # delay are states of the loop (aeroguide.analysis.subject_loop); a short delay keeps it fast
    sub = ["--set", "realism.subject.kind=reactive", "--set", "robot.b_a=13",
           "--set", "realism.subject.population.reaction_delay=0.02"]  # fmt: skip
    lin = _json("--realistic", *REALISTIC_GRID, *sub)
    assert lin["stable"] and lin["subject"].startswith("reactive: speed keeping, oral")
    assert lin["least_damping_ratio"] < 0.1  # Γ's cable bounce at b_A = 13 kg/s
    # Γ's b_A limit is where the subject stops walking: γ − b_A v̄ = f_perceive (v̄ = 0.1 m/s)
    assert lin["max_stable_b_a"] == pytest.approx((3.0 - 0.3) / 0.1, rel=0.05)
    assert _json("--realistic", *REALISTIC_GRID)["subject"] is None  # passive: as before


def test_reactive_subject_without_a_steady_walk_is_a_finding_not_bad_input():
    # Γ at b_A = 40 kg/s, v̄ = 0.1 m/s: γ − b_A v̄ = 3 − 4 < f_perceive, the subject stops
    # (force level, aeroguide.analysis.subject_loop.walk_points): exit 1 and the reason, not 2
    sub = ["--set", "realism.subject.kind=reactive", "--set", "robot.b_a=40",
           "--set", "realism.subject.population.reaction_delay=0.02"]  # fmt: skip
    lin = _json("--realistic", *REALISTIC_GRID, *sub, code=1)
    assert lin["walk"] is False and lin["stable"] is None
    assert "not above the stop threshold" in lin["reason"]
    res = CliRunner().invoke(app, ["analyze", "--realistic", *REALISTIC_GRID, *sub])
    assert res.exit_code == 1 and "Traceback" not in res.output
    assert "NO STEADY WALK" in " ".join(res.stdout.split())
