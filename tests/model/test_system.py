"""The coupled dynamics (eqn:closedLoopSystemDynPassivity) against an independent transcription."""

import numpy as np
import pytest

from aeroguide.control import guidance, robot_reference
from aeroguide.model import ground_reaction, pack_plant, rhs
from aeroguide.params import G, Scenario


def _spd(rng: np.random.Generator, low: float, high: float) -> np.ndarray:
    """A random symmetric positive definite 3×3 matrix with eigenvalues in [low, high]."""
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return q @ np.diag(rng.uniform(low, high, size=3)) @ q.T


def _general_scenario(rng: np.random.Generator) -> Scenario:
    def sym(m):
        m = 0.5 * (m + m.T)
        return m.tolist()

    return Scenario().with_updates(
        {
            "human.m_h": float(rng.uniform(40.0, 120.0)),
            "human.b_h": sym(_spd(rng, 5.0, 60.0)),
            "robot.M_a": sym(_spd(rng, 1.0, 10.0)),
            "robot.b_a": sym(_spd(rng, 2.0, 30.0)),
            "cable.k_c": float(rng.uniform(50.0, 2000.0)),
            "cable.l_c": float(rng.uniform(0.5, 3.0)),
        }
    )


def _transcription(x, u_a, u_h, delta, s: Scenario):
    """eqn:closedLoopSystemDynPassivity written from the paper, in plain NumPy.

    m_H a_H = −g_H − B_H v_H + f_c + f_g + u_H with f_g ∥ z_W such that a_H·z_W = 0;
    a_R = M_A^{-1}(−B_A v_R − f_c + u_A + δ); f_c = t_c l/‖l‖ (eqn:cableForce).
    """
    p_h, v_h, p_r, v_r = x[0:3], x[3:6], x[6:9], x[9:12]
    l_vec = p_r - p_h
    length = np.linalg.norm(l_vec)
    t_c = s.cable.k_c * (length - s.cable.l_c) if length - s.cable.l_c > 0 else 0.0
    f_c = t_c * l_vec / length if t_c > 0 else np.zeros(3)
    z = np.array([0.0, 0.0, 1.0])
    g_h = s.human.m_h * G * z
    free = -g_h - s.human.B_H @ v_h + f_c + u_h
    f_g = -(free @ z) * z  # the ground cancels the vertical balance
    a_h = (free + f_g) / s.human.m_h
    a_r = np.linalg.solve(s.robot.M_A, -s.robot.B_A @ v_r - f_c + u_a + delta)
    return np.concatenate([v_h, a_h, v_r, a_r]), f_g[2]


def test_rhs_matches_the_transcription_for_general_spd_matrices():
    rng = np.random.default_rng(20220101)
    for _ in range(20):
        s = _general_scenario(rng)
        for _ in range(10):
            x = rng.normal(scale=1.5, size=12)
            x[2] = 0.0
            x[5] = 0.0
            if rng.random() < 0.5:  # make sure both taut and slack states are visited
                x[6:9] = x[0:3] + rng.normal(size=3) * s.cable.l_c
            u = rng.normal(scale=10.0, size=9)
            got = rhs(0.0, x, u, s)
            want, _ = _transcription(x, u[0:3], u[3:6], u[6:9], s)
            np.testing.assert_allclose(got, want, rtol=1e-11, atol=1e-11)


def test_rhs_with_u_a_only_uses_the_scenarios_u_h_and_delta():
    s = Scenario().with_updates({"human.u_h": (1.0, -2.0, 3.0), "robot.delta": (0.5, 0.1, -0.2)})
    rng = np.random.default_rng(1)
    x = rng.normal(size=12)
    x[2] = x[5] = 0.0
    u_a = rng.normal(size=3)
    np.testing.assert_array_equal(
        rhs(0.0, x, u_a, s), rhs(0.0, x, np.concatenate([u_a, s.human.u_h, s.robot.delta]), s)
    )
    want, _ = _transcription(x, u_a, np.array(s.human.u_h), np.array(s.robot.delta), s)
    np.testing.assert_allclose(rhs(0.0, x, u_a, s), want, rtol=1e-12, atol=1e-12)


def test_rhs_rejects_wrong_shapes():
    s = Scenario()
    with pytest.raises(ValueError, match=r"shape \(12,\).*\(3,\) or \(9,\).*\(4,\)"):
        rhs(0.0, np.zeros(12), np.zeros(4), s)
    with pytest.raises(ValueError, match=r"\(11,\)"):
        rhs(0.0, np.zeros(11), np.zeros(3), s)


def test_rhs_is_time_invariant():
    s = Scenario()
    x = s.initial_state() + 0.1
    x[2] = x[5] = 0.0
    np.testing.assert_array_equal(rhs(0.0, x, np.ones(3), s), rhs(123.4, x, np.ones(3), s))


@pytest.mark.parametrize("law", ["gamma", "gamma_h"])
def test_regulation_state_is_an_equilibrium(law):
    # Theorem thm:stability / thm:stability:velFeedback: x_eq = [p_H^r, 0, p_R^r, 0] with
    # p_R^r from eqn:regulation:pRRef is an equilibrium of eqn:closedLoopSystemDyn under Γ.
    rng = np.random.default_rng(5)
    for _ in range(10):
        s = _general_scenario(rng).with_updates(
            {"controller.law": law, "controller.f_z": float(rng.uniform(1, 50))}
        )
        goal = np.array([*rng.uniform(-10, 10, size=2), 0.0])
        x_eq = np.concatenate([goal, np.zeros(3), robot_reference(goal, s), np.zeros(3)])
        _, u_a = guidance(x_eq, goal, s)
        np.testing.assert_allclose(u_a, [0.0, 0.0, s.controller.f_z], atol=1e-12)
        np.testing.assert_allclose(rhs(0.0, x_eq, u_a, s), 0.0, atol=1e-10)


def test_ground_constraint_keeps_the_human_on_the_ground():
    # a_H·z_W = 0 and, with v_H·z_W = 0, p_H stays on the ground (eqn:humanModel).
    rng = np.random.default_rng(2)
    for _ in range(10):
        s = _general_scenario(rng)
        for _ in range(10):
            x = rng.normal(scale=3.0, size=12)
            x[2] = x[5] = 0.0
            xd = rhs(0.0, x, rng.normal(scale=50.0, size=9), s)
            assert xd[5] == 0.0
            assert xd[2] == 0.0


def test_ground_reaction_matches_the_transcription():
    rng = np.random.default_rng(3)
    for _ in range(10):
        s = _general_scenario(rng)
        xs = rng.normal(scale=2.0, size=(20, 12))
        xs[:, 2] = xs[:, 5] = 0.0
        got = ground_reaction(xs, s)
        assert got.shape == (20,)
        for x, g in zip(xs, got, strict=True):
            _, f_g = _transcription(x, np.zeros(3), np.zeros(3), np.zeros(3), s)
            assert g == pytest.approx(f_g, rel=1e-12, abs=1e-9)
        assert ground_reaction(xs[0], s) == pytest.approx(got[0], rel=1e-15)


def test_ground_reaction_at_the_regulation_state_is_weight_minus_f_z():
    # At x_eq the cable holds f_z vertically: f_g = m_H g − f_z > 0 iff f_z < m_H g
    # (the condition of Theorem thm:stability).
    s = Scenario()
    assert ground_reaction(s.initial_state(), s) == pytest.approx(
        s.human.m_h * G - s.controller.f_z
    )


def test_ground_reaction_turns_negative_when_the_cable_lifts_the_human():
    s = Scenario()
    x = s.initial_state()
    x[8] = s.cable.l_c + 1.1 * s.human.m_h * G / s.cable.k_c  # tension 1.1 m_H g upwards
    assert ground_reaction(x, s) < 0.0


def test_pack_plant_layout():
    s = _general_scenario(np.random.default_rng(9))
    theta = pack_plant(s)
    assert theta.shape == (32,)
    assert theta[0] == s.human.m_h and theta[1] == G and theta[31] == 1.0 / s.human.m_h
    assert (theta[2], theta[3]) == (s.cable.k_c, s.cable.l_c)
    np.testing.assert_array_equal(theta[4:13].reshape(3, 3), s.human.B_H)
    np.testing.assert_allclose(theta[13:22].reshape(3, 3) @ s.robot.M_A, np.eye(3), atol=1e-12)
    np.testing.assert_array_equal(theta[22:31].reshape(3, 3), s.robot.B_A)
