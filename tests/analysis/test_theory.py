"""Closed forms of aeroguide.analysis.theory against the paper and against simulation."""

import numpy as np
import pytest

from aeroguide.analysis.theory import (
    TAB_DAMPING_SUMMARY,
    damping_from_speed,
    regulation_equilibrium,
    saturated_guidance,
    saturated_steady_state,
    saturated_velocity_paper,
)
from aeroguide.control import guidance
from aeroguide.model import cable_force, rhs
from aeroguide.params import Scenario
from aeroguide.sim import simulate_batch

# Far goal: the planar error stays saturated for the whole run (k_H e ≫ gamma_max). The slowest
# mode is the relaxation of the cable angle against b_A (rate ≈ (‖f_c‖/‖l‖)/b_A ≈ 0.05 1/s for
# b_A = 80 kg/s), so 200 s settle below 1e-4; the window is the last 2 s.
FAR = Scenario().with_updates(
    {
        "reference.p_h": [1000.0, 0.0, 0.0],
        "sim.duration": 200.0,
        "sim.metrics_window": 2.0,
        "sim.record_every": 100_000,
    }
)
B_H_GRID = (15.0, 30.0, 40.0)
# Γ: b_A of the paper (13 kg/s) and a stiffer one; Γ_H: b_A < 4 b_H (thm:stability:posCtrlSat:Hvel).
GRID = [("gamma", b_h, b_a) for b_h in B_H_GRID for b_a in (13.0, 30.0)] + [
    ("gamma_h", b_h, b_a) for b_h in B_H_GRID for b_a in (13.0, 2.0 * b_h)
]
REL = 0.01  # the brief's 1 %; the measured worst case is ~1e-4


@pytest.fixture(scope="module")
def grid_runs():
    scenarios = [
        FAR.with_updates({"controller.law": law, "human.b_h": b_h, "robot.b_a": b_a})
        for law, b_h, b_a in GRID
    ]
    return scenarios, simulate_batch(scenarios)


def test_paper_formulas_for_scalar_dampings():
    """eqn:equilibria:positionControllerSat:velocity, eqn:cableForce_posCtrlSat and the Γ_H pair,
    written out for b_H I, b_A I, ‖γ_xy‖ = 3 N."""
    for b_h, b_a in [(15.0, 13.0), (30.0, 13.0), (40.0, 100.0)]:
        s = FAR.with_updates({"human.b_h": b_h, "robot.b_a": b_a})
        ss = saturated_steady_state(s)
        v = 3.0 / (b_h + b_a)
        np.testing.assert_allclose(ss.v_star, [v, 0.0, 0.0], rtol=1e-14)
        np.testing.assert_allclose(ss.f_c, [3.0 - b_a * v, 0.0, 5.0], rtol=1e-14)
        assert ss.force_error == pytest.approx(b_a * v, rel=1e-14)
        assert ss.theorem == "thm:stability:posCtrlSat"
        assert "eqn:cableForce_posCtrlSat" in ss.equations
        ss_h = saturated_steady_state(s.with_updates({"controller.law": "gamma_h"}))
        np.testing.assert_allclose(ss_h.v_star, [3.0 / b_h, 0.0, 0.0], rtol=1e-14)
        np.testing.assert_allclose(ss_h.f_c, [3.0, 0.0, 5.0], rtol=1e-14)
        assert ss_h.force_error == 0.0
        assert ss_h.theorem == "thm:stability:posCtrlSat:Hvel"
        assert "eqn:cableForce_posCtrlHVelSat" in ss_h.equations
        # Γ_H walks faster: b_H v* = ‖γ_xy‖ instead of (b_H + b_A) v*.
        assert ss_h.human_speed > ss.human_speed


def test_steady_state_is_a_trajectory_of_the_model():
    """x(t) = ss.state(p_H(0) + v* t) solves eqn:closedLoopSystemDyn with the saturated law:
    accelerations vanish, positions move with v*, the cable force equals f_c."""
    bh = [[30.0, 4.0, 3.0], [4.0, 20.0, 1.0], [3.0, 1.0, 25.0]]
    ba = [[13.0, 2.0, 1.0], [2.0, 10.0, 0.5], [1.0, 0.5, 12.0]]
    for law in ("gamma", "gamma_h"):
        s = FAR.with_updates(
            {
                "controller.law": law,
                "human.b_h": bh,
                "robot.b_a": ba,
                "reference.p_h": [1e9, 0.0, 0.0],
            }
        )
        ss = saturated_steady_state(s)
        x = ss.state([2.0, 0.0, 0.0])
        gamma, u = guidance(x, s.reference.p_h, s)
        np.testing.assert_allclose(gamma, ss.gamma, atol=1e-12)
        xd = rhs(0.0, x, u, s)
        np.testing.assert_allclose(xd[3:6], 0.0, atol=1e-12)
        np.testing.assert_allclose(xd[9:12], 0.0, atol=1e-12)
        np.testing.assert_allclose(xd[0:3], ss.v_star, atol=1e-15)
        f, t = cable_force(x, s.cable)
        np.testing.assert_allclose(f, ss.f_c, atol=1e-12)
        assert t == pytest.approx(ss.tension, rel=1e-12)
        assert np.linalg.norm(ss.cable_vector) == pytest.approx(ss.cable_length, rel=1e-14)
        assert ss.ground_reaction > 0


def test_saturated_steady_state_by_simulation(grid_runs):
    """Theorems thm:stability:posCtrlSat and thm:stability:posCtrlSat:Hvel, by simulation:
    human speed, felt planar force and force error converge to the closed forms within 1 %."""
    scenarios, out = grid_runs
    m = out.metrics
    worst = 0.0
    for j, s in enumerate(scenarios):
        ss = saturated_steady_state(s)
        rel_v = abs(m["human_speed_mean"][j] / ss.human_speed - 1.0)
        rel_f = abs(m["cable_force_planar_mean"][j] / ss.felt_force_planar - 1.0)
        worst = max(worst, rel_v, rel_f)
        assert rel_v < REL, (s.controller.law, s.human.b_h, s.robot.b_a, rel_v)
        assert rel_f < REL, (s.controller.law, s.human.b_h, s.robot.b_a, rel_f)
        # Force error: relative for Γ, absolute (vs gamma_max) for Γ_H where it is zero.
        scale = ss.force_error if s.controller.law == "gamma" else s.controller.gamma_max
        assert abs(m["force_error_mean"][j] - ss.force_error) < REL * scale
        # The final velocities of both bodies equal v* (robot and human move together).
        np.testing.assert_allclose(out.final_state[j, 3:6], ss.v_star, atol=REL * ss.human_speed)
        np.testing.assert_allclose(out.final_state[j, 9:12], ss.v_star, atol=REL * ss.human_speed)
        assert m["slack_fraction"][j] == 0.0
    assert worst < 1e-3


def test_felt_force_shortfall_under_gamma_only(grid_runs):
    """Remarks after thm:stability:posCtrlSat and thm:stability:posCtrlSat:Hvel: under Γ the
    human feels f_xy = γ_xy − B_A v* < γ_xy, shortfall growing with walking speed (lower b_H);
    under Γ_H the felt force is γ_xy regardless of b_H."""
    scenarios, out = grid_runs
    f = out.metrics["cable_force_planar_mean"]
    v = out.metrics["human_speed_mean"]
    gmax = FAR.controller.gamma_max
    for law, b_a in (("gamma", 13.0), ("gamma_h", 13.0)):
        idx = [j for j, s in enumerate(scenarios) if s.controller.law == law and s.robot.b_a == b_a]
        if law == "gamma":
            shortfall = gmax - f[idx]
            np.testing.assert_allclose(shortfall, b_a * v[idx], rtol=REL)  # = B_A v*
            assert np.all(shortfall > 0.5)
            order = np.argsort(v[idx])
            assert np.all(np.diff(shortfall[order]) > 0)  # faster walk, less felt force
        else:
            np.testing.assert_allclose(f[idx], gmax, rtol=1e-3)


def test_planar_blocks_not_the_papers_3x3_inverse():
    """With B_H, B_A coupling the planar and vertical axes, the ground-constrained steady state
    is the 2×2 planar-block solution; the paper's (B_A + B_H)^{-1}[γx γy 0] (resp. B_H^{-1})
    has a vertical velocity the ground forbids. Checked by simulation."""
    bh = [[30.0, 5.0, 8.0], [5.0, 25.0, 2.0], [8.0, 2.0, 30.0]]
    ba = [[13.0, 2.0, 4.0], [2.0, 11.0, 1.0], [4.0, 1.0, 13.0]]
    scenarios = [
        FAR.with_updates(
            {
                "controller.law": law,
                "human.b_h": bh,
                "robot.b_a": ba,
                "reference.p_h": [1e5, 0.0, 0.0],
                "sim.duration": 150.0,
            }
        )
        for law in ("gamma", "gamma_h")
    ]
    out = simulate_batch(scenarios)
    for j, s in enumerate(scenarios):
        ss = saturated_steady_state(s)
        paper = saturated_velocity_paper(s)
        assert abs(paper[2]) > 1e-3  # not on the ground
        assert np.linalg.norm(paper[:2] - ss.v_star[:2]) > 1e-3  # and a different planar part
        assert ss.v_star[2] == 0.0
        np.testing.assert_allclose(out.final_state[j, 3:6], ss.v_star, rtol=0, atol=1e-4)
        assert out.metrics["human_speed_mean"][j] == pytest.approx(ss.human_speed, rel=1e-3)
        assert out.metrics["cable_force_planar_mean"][j] == pytest.approx(
            ss.felt_force_planar, rel=1e-3
        )
    diag = FAR.with_updates(
        {
            "human.b_h": [20.0, 30.0, 40.0],
            "robot.b_a": [13.0, 9.0, 7.0],
            "reference.p_h": [3.0, 4.0, 0.0],
        }
    )
    for law in ("gamma", "gamma_h"):
        s = diag.with_updates({"controller.law": law})
        np.testing.assert_allclose(
            saturated_velocity_paper(s), saturated_steady_state(s).v_star, rtol=1e-14, atol=1e-16
        )


def test_constant_disturbances_shift_the_steady_state():
    """With constant u_H and δ (eqn:closedLoopSystemDynPassivity) the closed form still gives an
    equilibrium of the model."""
    for law in ("gamma", "gamma_h"):
        s = FAR.with_updates(
            {
                "controller.law": law,
                "human.u_h": [0.4, -0.2, 0.0],
                "robot.delta": [-0.3, 0.1, 0.2],
                "reference.p_h": [1e9, 0, 0],
            }
        )
        ss = saturated_steady_state(s)
        x = ss.state()
        _, u = guidance(x, s.reference.p_h, s)
        xd = rhs(0.0, x, u, s)
        # (γ points at a goal 1e9 m away from the robot, so it is off +x by ~1e-10 N.)
        np.testing.assert_allclose(xd[3:6], 0.0, atol=1e-9)
        np.testing.assert_allclose(xd[9:12], 0.0, atol=1e-9)


def test_saturated_guidance_direction_and_errors():
    s = Scenario().with_updates({"initial.p_h": [1.0, 1.0, 0.0], "reference.p_h": [4.0, 5.0, 0.0]})
    np.testing.assert_allclose(saturated_guidance(s), [1.8, 2.4, 5.0])
    np.testing.assert_allclose(saturated_guidance(s, [0.5, 0.0]), [0.5, 0.0, 5.0])
    with pytest.raises(ValueError, match="gamma_xy"):
        saturated_guidance(s, [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="undefined"):
        saturated_guidance(s.with_updates({"reference.p_h": [1.0, 1.0, 0.0]}))


def test_regulation_equilibrium_is_an_equilibrium():
    """Theorem thm:stability / thm:stability:velFeedback: f(x̄, Γ(x̄)) = 0 for both laws."""
    for law in ("gamma", "gamma_h"):
        s = Scenario().with_updates({"controller.law": law, "robot.b_a": 40.0})
        goal = [3.0, -2.0, 0.0]
        xbar = regulation_equilibrium(s, goal)
        _, u = guidance(xbar, goal, s)
        np.testing.assert_allclose(rhs(0.0, xbar, u, s), 0.0, atol=1e-12)
    with pytest.raises(ValueError, match="ground"):
        regulation_equilibrium(Scenario(), [1.0, 0.0, 0.5])


def test_regulation_converges_by_simulation():
    """Theorem thm:stability (Γ) and thm:stability:velFeedback (Γ_H, b_A < 4 b_H): from rest
    2.2 m away (saturated at first), the state converges to x̄. The slowest mode has rate
    ≈ k_H/(b_H + b_A) (Γ) or k_H/b_H (Γ_H), i.e. a time constant of about 30 s here."""
    base = Scenario().with_updates(
        {"reference.p_h": [2.0, 1.0, 0.0], "sim.duration": 400.0, "sim.record_every": 10**6}
    )
    scenarios = [base, base.with_updates({"controller.law": "gamma_h", "robot.b_a": 60.0})]
    out = simulate_batch(scenarios)
    for j, s in enumerate(scenarios):
        xbar = regulation_equilibrium(s)
        np.testing.assert_allclose(out.final_state[j], xbar, atol=1e-3)


def test_damping_from_speed_reproduces_table():
    """Table tab:damping_summary: b_H ≈ ‖γ_xy‖ / v̄_H with ‖γ_xy‖ = 3 N, and the limit 4 b_H."""
    for row in TAB_DAMPING_SUMMARY:
        b_h = damping_from_speed(3.0, row.v_mean)
        assert b_h == pytest.approx(row.b_h, rel=1e-12)
        assert 4.0 * b_h == pytest.approx(row.b_a_limit, rel=1e-12)
    np.testing.assert_allclose(
        damping_from_speed(3.0, [r.v_mean for r in TAB_DAMPING_SUMMARY]),
        [r.b_h for r in TAB_DAMPING_SUMMARY],
    )
    # Inverse check with the Γ_H closed form: b_H from the simulated-theory speed is b_H.
    s = Scenario().with_updates({"controller.law": "gamma_h", "human.b_h": 40.0})
    assert damping_from_speed(3.0, saturated_steady_state(s).human_speed) == pytest.approx(40.0)
    for bad in (0.0, -1.0, np.nan):
        with pytest.raises(ValueError, match="v_mean"):
            damping_from_speed(3.0, bad)
    with pytest.raises(ValueError, match="gamma_xy_norm"):
        damping_from_speed(-3.0, 0.1)
