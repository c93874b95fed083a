"""The guidance laws Γ (eqn:controller, saturated) and Γ_H (eqn:controllerVelFeedback)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroguide.control import guidance, robot_reference
from aeroguide.control.guidance import (
    CT_F_Z,
    CT_GAMMA_MAX,
    CT_K_H,
    LAW_GAMMA_H,
    guidance_into,
    pack_controllers,
)
from aeroguide.model import cable_force
from aeroguide.model.system import pack_plant
from aeroguide.params import Scenario

coord = st.floats(-50.0, 50.0, allow_nan=False)


def _scenario(k_h=1.5, f_z=5.0, gamma_max=3.0, law="gamma", b_a=13.0):
    return Scenario().with_updates(
        {
            "controller.k_h": k_h,
            "controller.f_z": f_z,
            "controller.gamma_max": gamma_max,
            "controller.law": law,
            "robot.b_a": b_a,
        }
    )


def _state(p_r, v_h=(0.0, 0.0, 0.0)):
    x = np.zeros(12)
    x[6:9] = p_r
    x[3:6] = v_h
    return x


@settings(max_examples=300, deadline=None)
@given(
    k_h=st.floats(0.01, 100.0),
    gamma_max=st.floats(0.01, 100.0),
    f_z=st.floats(0.1, 600.0),
    px=coord,
    py=coord,
    pz=coord,
    gx=coord,
    gy=coord,
)
def test_saturation_bounds_norm_and_keeps_direction(k_h, gamma_max, f_z, px, py, pz, gx, gy):
    s = _scenario(k_h, f_z, gamma_max)
    goal = np.array([gx, gy, 0.0])
    x = _state((px, py, pz))
    gamma, u_a = guidance(x, goal, s)
    # e_R = p_R^r − p_R; K_H = diag(k_H, k_H, 0), so only the planar error enters.
    raw = k_h * (goal[:2] - x[6:8])
    norm = np.hypot(*gamma[:2])
    assert norm <= gamma_max * (1 + 1e-12)
    assert gamma[2] == f_z  # f_c^r = f_z z_W (eqn:regulation:cableForceRef)
    if np.hypot(*raw) <= gamma_max:
        np.testing.assert_allclose(gamma[:2], raw, rtol=1e-12, atol=1e-12)  # unsaturated
    else:
        assert norm == pytest.approx(gamma_max, rel=1e-12)
        # same direction: parallel and pointing the same way
        assert gamma[:2] @ raw > 0.0
        assert abs(gamma[0] * raw[1] - gamma[1] * raw[0]) <= 1e-9 * norm * np.hypot(*raw)
    np.testing.assert_array_equal(u_a, gamma)  # law Γ: u_A = Γ


def test_unsaturated_law_is_k_h_times_the_planar_error():
    s = _scenario(k_h=2.0, gamma_max=100.0)
    gamma, _ = guidance(_state((1.0, -0.5, 7.0)), [2.0, 1.0, 0.0], s)
    np.testing.assert_allclose(gamma, [2.0, 3.0, 5.0])


def test_zero_error_gives_the_vertical_reference_only():
    s = _scenario()
    goal = [3.0, 4.0, 0.0]
    gamma, u_a = guidance(_state(robot_reference(goal, s)), goal, s)
    np.testing.assert_array_equal(gamma, [0.0, 0.0, 5.0])
    np.testing.assert_array_equal(u_a, [0.0, 0.0, 5.0])


def test_robot_height_does_not_enter_the_law():
    s = _scenario()
    g1, _ = guidance(_state((1.0, 2.0, 0.3)), [0.0, 0.0, 0.0], s)
    g2, _ = guidance(_state((1.0, 2.0, 9.0)), [0.0, 0.0, 0.0], s)
    np.testing.assert_array_equal(g1, g2)


def test_gamma_h_adds_b_a_times_the_human_velocity():
    # eqn:controllerVelFeedback: Γ_H = Γ + B_A v_H, here with a full SPD B_A.
    rng = np.random.default_rng(11)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    b_a = q @ np.diag([5.0, 13.0, 20.0]) @ q.T
    b_a = 0.5 * (b_a + b_a.T)
    s_g = _scenario(law="gamma", b_a=b_a.tolist())
    s_h = _scenario(law="gamma_h", b_a=b_a.tolist())
    for _ in range(50):
        v_h = rng.normal(size=3)
        x = _state(rng.normal(scale=5.0, size=3), v_h)
        goal = np.array([*rng.normal(scale=5.0, size=2), 0.0])
        gamma, u_gamma = guidance(x, goal, s_g)
        gamma_h, u_h = guidance(x, goal, s_h)
        np.testing.assert_array_equal(gamma_h, gamma)  # γ itself is the robot-state law
        np.testing.assert_array_equal(u_gamma, gamma)
        np.testing.assert_allclose(u_h, gamma + s_h.robot.B_A @ v_h, rtol=1e-12, atol=1e-12)


def test_gamma_h_equals_gamma_when_the_human_stands():
    s = _scenario(law="gamma_h")
    x = _state((1.0, 2.0, 1.5))
    assert np.array_equal(
        guidance(x, [5.0, 0.0, 0.0], s)[1], guidance(x, [5.0, 0.0, 0.0], _scenario())[1]
    )


@pytest.mark.parametrize("f_z", [1.0, 5.0, 50.0])
@pytest.mark.parametrize(("k_c", "l_c"), [(500.0, 1.5), (100.0, 0.8), (5000.0, 3.0)])
def test_robot_reference_holds_f_z_in_the_cable(f_z, k_c, l_c):
    # eqn:regulation:pRRef: p_R^r = p_H^r + f_c^r (1/k_c + l̄_c/‖f_c^r‖), f_c^r = f_z z_W;
    # at x_eq the cable then pulls the human up with exactly f_c^r.
    s = Scenario().with_updates({"controller.f_z": f_z, "cable.k_c": k_c, "cable.l_c": l_c})
    goal = np.array([1.0, -2.0, 0.0])
    p_rr = robot_reference(goal, s)
    np.testing.assert_allclose(p_rr, goal + np.array([0.0, 0.0, f_z]) * (1 / k_c + l_c / f_z))
    x = np.concatenate([goal, np.zeros(3), p_rr, np.zeros(3)])
    f_c, t_c = cable_force(x, s.cable)
    np.testing.assert_allclose(f_c, [0.0, 0.0, f_z], rtol=1e-12, atol=1e-12)
    assert t_c == pytest.approx(f_z, rel=1e-12)


def test_pack_controllers_layout():
    s = _scenario(k_h=2.5, f_z=7.0, gamma_max=4.0, law="gamma_h", b_a=[10.0, 11.0, 12.0])
    ct, law = pack_controllers([s])
    assert ct.shape == (1, 3) and law.dtype == np.int64 and law.tolist() == [LAW_GAMMA_H]
    assert (ct[0, CT_K_H], ct[0, CT_F_Z], ct[0, CT_GAMMA_MAX]) == (2.5, 7.0, 4.0)


def test_compiled_entry_point_reports_saturation_and_leaves_other_inputs():
    s = _scenario()
    (ct,), (law,) = pack_controllers([s])
    theta = pack_plant(s)
    goals = np.array([[10.0, 0.0, 0.0], [0.5, 0.0, 0.0]])
    y = np.array([0.0, 0.0, 1.5, 0.0, 0.0, 0.0])  # [p_R, v_H]
    gamma, u = np.empty(3), np.full(9, 7.0)
    assert guidance_into(y, goals, 0, law, ct, theta, gamma, u)  # 1.5 * 10 = 15 N > 3 N: saturated
    np.testing.assert_array_equal(u[3:], 7.0)  # u_H and δ entries untouched
    np.testing.assert_allclose(gamma, [3.0, 0.0, 5.0])
    assert not guidance_into(y, goals, 1, law, ct, theta, gamma, u)  # 0.75 N: not saturated
    np.testing.assert_allclose(gamma, [0.75, 0.0, 5.0])
