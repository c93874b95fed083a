"""The stability map (:mod:`aeroguide.experiments.stability_map`) against independent paths:
the paper's closed-form bound, :func:`aeroguide.analysis.linear_report.linear_report` point by
point, and realistic simulations on both sides of the exact boundary."""

from __future__ import annotations

import numpy as np
import pytest

from aeroguide import Scenario
from aeroguide.analysis.linear_report import linear_report
from aeroguide.analysis.stability import is_stable
from aeroguide.experiments.stability_map import (
    DIVERGED,
    GROWING,
    OK,
    OSCILLATING,
    force_envelope,
    paper_stable,
    sim_status,
    stability_map,
)
from aeroguide.params import dotted_grid, with_dotted_updates
from aeroguide.realism import Realism
from aeroguide.realism.settings import RealismSettings

B_H = [15.0, 30.0, 45.0]
B_A = [20.0, 100.0, 170.0]


@pytest.fixture(scope="module")
def ideal():
    base = Scenario().with_updates({"controller.law": "gamma_h"})
    return stability_map(
        base, {"human.b_h": B_H, "robot.b_a": B_A}, laws=["gamma", "gamma_h"], sim_points=0
    )


def test_paper_bound_is_b_a_below_four_b_h_for_gamma_h(ideal):
    # thm:stability:velFeedback:diagonalDamping: B_H − B_A/4 ≻ 0
    expect = np.array([[b_a < 4 * b_h for b_a in B_A] for b_h in B_H])
    assert (ideal.paper_stable["gamma_h"] == expect).all()
    assert not expect.all()  # the grid crosses the bound


def test_each_point_matches_linear_report(ideal):
    for i, b_h in enumerate(B_H):
        for j, b_a in enumerate(B_A):
            for law in ideal.laws:
                s = Scenario().with_updates(
                    {"controller.law": law, "human.b_h": b_h, "robot.b_a": b_a}
                )
                r = linear_report(s)
                assert ideal.exact_stable[law][i, j] == r.stable
                assert ideal.spectral[law][i, j] == pytest.approx(r.spectral_radius, rel=1e-12)
                assert ideal.time_constant_s[law][i, j] == pytest.approx(
                    r.dominant_time_constant_s, rel=1e-9
                )
                assert ideal.settling_time_s[law][i, j] == pytest.approx(
                    r.settling_time_s, rel=1e-9
                )


def test_ideal_gamma_h_stable_beyond_the_paper_bound(ideal):
    # docs/stability.md: the ideal sampled loop is stable for every b_A searched
    assert ideal.exact_stable["gamma_h"].all()
    assert (ideal.exact_stable["gamma_h"] & ~ideal.paper_stable["gamma_h"]).any()


def test_realistic_map_separates_simulations():
    base = Scenario().with_updates(
        {"sim.dt": 0.00125, "sim.control_dt": 0.01, "sim.duration": 12.0}
    )
    m = stability_map(
        base,
        {"robot.b_a": [5.0, 25.0], "realism.sensing.force.latency": [0.0025, 0.02]},
        RealismSettings(),
        sim_points=2,
    )
    law = base.controller.law
    # b_A = 5 kg/s is below the force-delay limit (9.3 kg/s at 2.5 ms, docs/stability.md)
    assert m.exact_stable[law].tolist() == [[False, False], [True, True]]
    assert set(m.sim_status[law][0]) <= {OSCILLATING, GROWING}
    assert m.sim_status[law][1].tolist() == [OK] * 2
    assert m.model == "node" and m.summary()[law]["sim_disagrees"] == 0
    # a realism axis changes the delay structure: the same as the node loop of that realism
    r = with_dotted_updates(Realism(), {"sensing.force.latency": 0.02})
    rep = linear_report(base.with_updates({"robot.b_a": 25.0}), r)
    assert m.spectral[law][1, 1] == pytest.approx(rep.spectral_radius, rel=1e-12)


def test_sim_status_criterion():
    s = [Scenario()] * 3
    x = np.tile(Scenario().initial_state(), (3, 1))
    x[1, 6] = 100.0  # robot 100 m away from the human
    m = {"slack_fraction": np.array([0.5, 0.0, 0.0]), "force_error_std": np.zeros(3)}
    assert sim_status(x, m, s).tolist() == [OSCILLATING, DIVERGED, OK]
    x[2, 0] = np.nan
    assert sim_status(x, m, s)[2] == DIVERGED


REALISTIC = {"sim.dt": 0.00125, "sim.control_dt": 0.01, "sim.duration": 10.0}


@pytest.mark.parametrize("law", ["gamma", "gamma_h"])
def test_max_stable_b_a_separates_simulations(law):
    # issue #10: max_stable_b_a with realism separates stable from unstable simulations,
    # 0.9× stable and 1.1× diverging or oscillating (grown until the node's limits hold it)
    rs = RealismSettings()
    for b_h in (20.0, 45.0):
        base = Scenario().with_updates({**REALISTIC, "controller.law": law, "human.b_h": b_h})
        b = linear_report(base, rs.realism()).max_stable_b_a
        assert b is not None and b > 4 * b_h  # the paper's bound is far inside
        m = stability_map(base, {"human.b_h": [b_h], "robot.b_a": [0.9 * b, 1.1 * b]}, rs)
        assert m.exact_stable[law].tolist() == [[True, False]]
        lo, hi = m.sim_status[law][0]
        assert lo == OK and hi in (GROWING, OSCILLATING, DIVERGED), (b_h, lo, hi)
        assert m.summary()[law]["sim_disagrees"] == 0


def test_force_envelope_detrends_and_measures_growth():
    t = np.arange(0, 8.0, 0.01)
    drift = 3.0 - 2.0 * np.exp(-t / 50.0)  # a slow settling: no oscillation
    grow = 0.001 * np.exp(0.8 * t) * np.sin(2 * np.pi * 5 * t)
    env = force_envelope(t, np.array([drift, drift + grow]))
    assert env.shape == (2, 8) and env[0].max() < 1e-4
    # last window: the oscillation's own peak-to-peak (the drift removed), ≈ e^{0.8} per window
    assert env[1, -1] == pytest.approx(np.ptp(grow[-100:]), rel=0.02)
    assert env[1, -1] / env[1, -2] == pytest.approx(np.exp(0.8), rel=0.1)
    x = np.tile(Scenario().initial_state(), (2, 1))
    m = {"slack_fraction": np.zeros(2)}
    assert sim_status(x, m, [Scenario()] * 2, env).tolist() == [OK, GROWING]
    big = np.full((2, 8), 0.5)  # 0.5 N steady amplitude > 0.1 · γ_max = 0.3 N
    assert sim_status(x, m, [Scenario()] * 2, big).tolist() == [OSCILLATING] * 2


def test_paper_stable_is_is_stable():
    base = Scenario().with_updates({"controller.k_h": 2.0})
    grid = {"human.b_h": [10.0, 25.0, 40.0], "robot.b_a": [30.0, 99.0, 101.0, 170.0]}
    for law in ("gamma", "gamma_h"):
        sc = dotted_grid(base.with_updates({"controller.law": law}), grid)
        assert paper_stable(sc).tolist() == [is_stable(s) for s in sc]


@pytest.mark.parametrize(
    ("axes", "match"),
    [
        ({"robot.b_a": [1.0, 2.0]}, "two axes"),
        ({"robot.b_a": [1.0], "controller.law": ["gamma"]}, "--law both"),
        ({"robot.b_a": [1.0], "reference.p_h": [[5, 0, 0]]}, "numbers"),
        ({"robot.b_a": [1.0], "realism.estimator.window": [5]}, "--realistic"),
    ],
)
def test_bad_axes(axes, match):
    with pytest.raises(ValueError, match=match):
        stability_map(Scenario(), axes, sim_points=0)
