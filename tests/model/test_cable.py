"""Invariants of the unilateral-spring cable (eqn:cableForce) over a parameter space."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroguide.model import cable_force, cable_potential, rhs, tension
from aeroguide.model.system import pack_plant, plant_rhs_into
from aeroguide.params import CableParams, Scenario

finite = st.floats(-5.0, 5.0, allow_nan=False)
k_cs = st.floats(1.0, 5e4)
l_cs = st.floats(0.1, 5.0)
points = st.tuples(finite, finite, finite)
SETTINGS = settings(max_examples=300, deadline=None)


def _state(p_h, p_r, v_h=(0.0, 0.0, 0.0), v_r=(0.0, 0.0, 0.0)):
    return np.array([*p_h, *v_h, *p_r, *v_r], dtype=float)


@SETTINGS
@given(k_c=k_cs, l_c=l_cs, p_h=points, p_r=points)
def test_force_is_a_nonnegative_pull_along_the_cable(k_c, l_c, p_h, p_r):
    x = _state(p_h, p_r)
    f, t = cable_force(x, CableParams(k_c=k_c, l_c=l_c))
    l_vec = x[6:9] - x[0:3]
    length = np.linalg.norm(l_vec)
    assert t >= 0.0
    # eqn:cableForce: t_c = k_c (‖l‖ − l̄_c) if stretched, else 0
    expected = k_c * (length - l_c) if length > l_c else 0.0
    assert t == pytest.approx(expected, rel=1e-12, abs=1e-9)
    if length <= l_c:
        assert t == 0.0
        np.testing.assert_array_equal(f, 0.0)
    # magnitude is the tension; direction is l / ‖l‖ (pulls the human towards the robot)
    assert np.linalg.norm(f) == pytest.approx(t, rel=1e-12, abs=1e-9)
    np.testing.assert_allclose(np.cross(f, l_vec), 0.0, atol=1e-9 * max(1.0, t * length))
    assert f @ l_vec >= 0.0


@SETTINGS
@given(k_c=k_cs, l_c=l_cs, eps=st.floats(1e-9, 1e-3))
def test_tension_is_continuous_at_the_rest_length(k_c, l_c, eps):
    assert tension(l_c, k_c, l_c) == 0.0
    assert tension(l_c - eps, k_c, l_c) == 0.0
    above = tension(l_c + eps, k_c, l_c)
    assert above == pytest.approx(k_c * eps, rel=1e-6)
    assert above <= k_c * eps * (1 + 1e-6)  # Lipschitz with constant k_c: no jump


def test_tension_on_a_grid_is_monotone_and_piecewise_linear():
    lengths = np.linspace(0.0, 3.0, 3001)
    for k_c in (10.0, 500.0, 2e4):
        for l_c in (0.5, 1.5, 2.5):
            t = np.array([tension(v, k_c, l_c) for v in lengths])
            assert np.all(t >= 0.0)
            assert np.all(np.diff(t) >= 0.0)
            np.testing.assert_allclose(t, k_c * np.maximum(lengths - l_c, 0.0), atol=1e-9)


def test_zero_length_cable_carries_no_force():
    f, t = cable_force(np.zeros(12), CableParams())
    assert t == 0.0
    np.testing.assert_array_equal(f, 0.0)
    assert np.all(np.isfinite(f))


def test_batched_rows_equal_single_states():
    rng = np.random.default_rng(0)
    xs = rng.normal(scale=2.0, size=(50, 12))
    cab = CableParams(k_c=300.0, l_c=1.2)
    f, t = cable_force(xs, cab)
    assert f.shape == (50, 3) and t.shape == (50,)
    for i in range(50):
        fi, ti = cable_force(xs[i], cab)
        np.testing.assert_array_equal(f[i], fi)
        assert t[i] == ti


@SETTINGS
@given(
    k_c=k_cs,
    l_c=l_cs,
    p_h=points,
    p_r=points,
    m_a=st.lists(st.floats(0.5, 20.0), min_size=3, max_size=3),
    m_h=st.floats(20.0, 150.0),
)
def test_forces_on_human_and_robot_are_equal_and_opposite(k_c, l_c, p_h, p_r, m_a, m_h):
    # At rest (damping forces B v = 0), with u_A = u_H = δ = 0: m_H a_H,xy = f_c,xy and
    # M_A a_R = −f_c (eqn:humanModel, eqn:admittance; "the force at the other end is −f_c").
    p_h = (p_h[0], p_h[1], 0.0)
    s = Scenario().with_updates(
        {"cable.k_c": k_c, "cable.l_c": l_c, "robot.M_a": m_a, "human.m_h": m_h}
    )
    x = _state(p_h, p_r)
    xd = rhs(0.0, x, np.zeros(3), s)
    f, _ = cable_force(x, s.cable)
    on_human = s.human.m_h * xd[3:6]
    on_robot = s.robot.M_A @ xd[9:12]
    scale = 1e-9 * max(1.0, np.abs(f).max())
    np.testing.assert_allclose(on_robot, -f, atol=scale)
    np.testing.assert_allclose(on_human[:2], f[:2], atol=scale)
    np.testing.assert_allclose(on_human[:2] + on_robot[:2], 0.0, atol=scale)


def test_equal_and_opposite_with_zero_damping_and_moving_ends():
    # Zero the damping entries of the packed parameters (not allowed in a Scenario, where
    # B_H and B_A are positive definite) to isolate the cable with nonzero velocities.
    rng = np.random.default_rng(7)
    s = Scenario().with_updates({"robot.M_a": [4.0, 5.0, 6.0]})
    theta = pack_plant(s)
    theta[4:13] = 0.0  # B_H
    theta[22:31] = 0.0  # B_A
    u = np.zeros(9)
    for _ in range(100):
        x = rng.normal(scale=1.5, size=12)
        x[2] = x[5] = 0.0
        out, f = np.empty(12), np.empty(3)
        t = plant_rhs_into(x, u, theta, f, out)
        np.testing.assert_allclose(s.robot.M_A @ out[9:12], -f, atol=1e-10)
        np.testing.assert_allclose(s.human.m_h * out[3:5], f[:2], atol=1e-10)
        assert t == pytest.approx(np.linalg.norm(f), abs=1e-12)


@SETTINGS
@given(k_c=k_cs, l_c=l_cs, length=st.floats(0.0, 8.0))
def test_potential_derivative_is_the_tension(k_c, l_c, length):
    # d/d‖l‖ ∫ t_c = t_c: the integral term of eqn:lyapunovFunction:regulation.
    cab = CableParams(k_c=k_c, l_c=l_c)
    h = 1e-6 * max(1.0, length)
    numeric = (cable_potential(length + h, cab) - cable_potential(length - h, cab)) / (2 * h)
    exact = tension(length, k_c, l_c)
    # the central difference straddling the kink at l̄_c is off by at most k_c h / 4
    assert numeric == pytest.approx(exact, rel=1e-5, abs=k_c * h)
    assert cable_potential(length, cab) >= 0.0
    if length <= l_c:
        assert cable_potential(length, cab) == 0.0


def test_potential_is_vectorised():
    cab = CableParams(k_c=100.0, l_c=1.5)
    v = cable_potential(np.array([1.0, 1.5, 1.7]), cab)
    np.testing.assert_allclose(v, [0.0, 0.0, 0.5 * 100.0 * 0.2**2])
