"""The exact limits of b_A at Table I's speeds (:mod:`aeroguide.experiments.tuning`) against
the one-scenario bisection, the RK4 closed form and Γ_H's time constant τ_H = b_A L/‖f_c‖."""

from __future__ import annotations

import math

import pytest

from aeroguide.analysis.delay_bounds import rk4_max_b_a
from aeroguide.analysis.linear_report import b_a_limits
from aeroguide.analysis.node_loop import node_spectrum
from aeroguide.experiments.reproduce import ReproduceConfig
from aeroguide.experiments.tuning import ROOM_WALK_M, RTOL, tuning_lines, tuning_rows


@pytest.fixture(scope="module")
def config():
    return ReproduceConfig()


@pytest.fixture(scope="module")
def rows(config):
    return tuning_rows(config)


def test_rows_are_table_one(rows, config):
    gh = [r for r in rows if r["law"] == "gamma_h"]
    assert [(r["v_mean"], r["b_h"], r["four_b_h"], r["b_a"]) for r in gh] == [
        (0.075, 40.0, 160.0, 180.0), (0.1, 30.0, 120.0, 100.0), (0.2, 15.0, 60.0, 60.0)
    ]  # fmt: skip
    assert {r["b_a"] for r in rows if r["law"] == "gamma"} == {config.b_a_gamma}
    for r in rows:
        assert r["walk_s"] == pytest.approx(ROOM_WALK_M / r["v_mean"])


def test_limits_match_the_one_scenario_bisection(rows, config):
    r = rows[1]  # Γ_H at 0.1 m/s
    s = (
        config.with_updates({"start": "rest"})
        .base_scenario()
        .with_updates({"controller.law": "gamma_h", "human.b_h": r["b_h"], "robot.b_a": r["b_a"]})
    )
    hi, lo = b_a_limits(s, lambda sc: node_spectrum(sc, config.realism, vectors=False))
    assert r["max_stable_b_a"] == pytest.approx(hi, rel=2 * RTOL)
    assert r["min_stable_b_a"] == pytest.approx(lo, rel=2 * RTOL)


def test_upper_limit_is_the_rk4_step(rows, config):
    s = config.base_scenario()
    rk4 = rk4_max_b_a(s.robot.M_A[0, 0], s.sim.control_period)
    for r in rows:
        assert r["max_stable_b_a"] == pytest.approx(rk4, rel=2 * RTOL)
        assert r["max_stable_b_a"] <= rk4  # the stable side of the bracket


def test_gamma_h_time_constant_is_b_a_l_over_f(rows, config):
    # docs/stability.md: τ_H = b_A L / ‖f_c‖, f_c = γ, L = l̄_c + ‖γ‖/k_c
    s = config.base_scenario()
    f = math.hypot(config.gamma_xy, s.controller.f_z)
    length = s.cable.l_c + f / s.cable.k_c
    for r in (r for r in rows if r["law"] == "gamma_h"):
        assert r["time_constant_s"] == pytest.approx(r["b_a"] * length / f, rel=0.05)
        # from a vertical cable (felt force 0): τ ln(1/0.05)
        assert r["settling_from_rest_s"] == pytest.approx(r["time_constant_s"] * math.log(20))


def test_report_lines_say_what_is_confirmed_and_contradicted(rows, config):
    text = "\n".join(tuning_lines(rows, config))
    assert "## The paper's tuning of b_A" in text
    assert "**contradicted for the cable force**" in text and "confirmed" in text
    assert "| 0.075 | 40 | 160 | 180 |" in text


def test_stop_and_go_line_gives_the_felt_force_against_the_stop_threshold(rows, config):
    # eqn:cableForce_posCtrlSat: Γ's steady felt planar force γ − b_A v̄ (3 − 13 v̄ N)
    line = tuning_lines(rows, config)[-1]
    assert line.startswith("- **Stop-and-go under Γ.**")
    assert "is 2.02 / 1.7 / 0.4 N at the three speeds" in line and "threshold 0.3 N." in line
    fast = config.with_updates({"speeds": (0.1, 0.25), "b_a_gamma_h": (100.0, 60.0)})
    assert "at 0.25 m/s there is no steady walk" in tuning_lines(tuning_rows(fast), fast)[-1]
