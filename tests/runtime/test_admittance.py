"""The runtime's admittance filter against the closed-form solution of eqn:admittance."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from aeroguide import Scenario
from aeroguide.model.system import pack_plant
from aeroguide.runtime.admittance import (
    LIMITED_ACCEL,
    LIMITED_SPEED,
    advance_reference,
)

PERIOD = 1.0 / 800.0
# Full SPD virtual inertia and damping, so that the axes couple.
M = np.array([[5.0, 0.5, 0.0], [0.5, 4.0, 0.3], [0.0, 0.3, 6.0]])
B = np.array([[13.0, 2.0, 0.0], [2.0, 20.0, -1.0], [0.0, -1.0, 10.0]])
SCENARIO = Scenario().with_updates({"robot.M_a": M.tolist(), "robot.b_a": B.tolist()})
THETA = pack_plant(SCENARIO)
F = (0.5, -0.2, 5.0)  # cable force on the human f_c [N]
U = (3.0, 1.0, 5.0)  # admittance input u_A [N]
BIG = 1e9  # no limit


def exact(p0, v0, t):
    """eqn:admittance with constant input: v̇ = A(v∞ − v), A = M⁻¹B, v∞ = B⁻¹(u − f)."""
    A = np.linalg.solve(M, B)
    v_inf = np.linalg.solve(B, np.subtract(U, F))
    E = scipy.linalg.expm(-A * t)
    v = v_inf + E @ (v0 - v_inf)
    p = p0 + v_inf * t + np.linalg.solve(A, (np.eye(3) - E) @ (v0 - v_inf))
    return p, v


def test_rk4_with_held_input_matches_the_closed_form():
    p0, v0 = np.array([1.0, 2.0, 1.5]), np.array([0.3, -0.1, 0.05])
    state = np.concatenate([p0, v0])
    for _ in range(1600):  # 2 s at 800 Hz
        assert advance_reference(state, F, U, THETA, PERIOD, PERIOD, BIG, BIG) == 0
    p, v = exact(p0, v0, 2.0)
    np.testing.assert_allclose(state[:3], p, rtol=0, atol=1e-12)
    np.testing.assert_allclose(state[3:], v, rtol=0, atol=1e-12)


def test_late_step_is_split_into_periods():
    a = np.array([0.0, 0.0, 1.5, 0.2, 0.0, 0.0])
    b = a.copy()
    advance_reference(a, F, U, THETA, 10 * PERIOD, PERIOD, BIG, BIG)
    for _ in range(10):
        advance_reference(b, F, U, THETA, PERIOD, PERIOD, BIG, BIG)
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-14)
    c = a.copy()
    assert advance_reference(c, F, U, THETA, 0.0, PERIOD, BIG, BIG) == 0
    np.testing.assert_array_equal(c, a)  # no time, no motion


def test_acceleration_limit_caps_each_velocity_change():
    state = np.zeros(6)
    u = (300.0, 0.0, 5.0)  # 60 m/s² unlimited
    velocities = []
    for _ in range(40):
        flags = advance_reference(state, F, u, THETA, PERIOD, PERIOD, 2.0, BIG)
        assert flags == LIMITED_ACCEL
        velocities.append(state[3:].copy())
    dv = np.linalg.norm(np.diff(velocities, axis=0), axis=1)
    np.testing.assert_allclose(dv, 2.0 * PERIOD, rtol=1e-12)


def test_speed_limit_caps_the_reference_speed():
    state = np.zeros(6)
    flags = 0
    for _ in range(800):
        flags |= advance_reference(state, F, (30.0, 0.0, 5.0), THETA, PERIOD, PERIOD, BIG, 0.5)
    assert flags & LIMITED_SPEED
    assert np.linalg.norm(state[3:]) == pytest.approx(0.5, rel=1e-12)


def test_braking_stops_at_max_accel_over_the_kinematic_distance():
    """From 0.5 m/s at 2 m/s² the reference stops after 0.5/(2·h) = 200 periods, having
    travelled v²/(2a) = 62.5 mm along its velocity (exact: trapezoid rule on a linear ramp)."""
    v0 = np.array([0.3, 0.4, 0.0])
    state = np.concatenate([np.zeros(3), v0])
    speeds = []
    for _ in range(250):
        advance_reference(state, F, U, THETA, PERIOD, PERIOD, 2.0, BIG, True)
        speeds.append(np.linalg.norm(state[3:]))
    speeds = np.array(speeds)
    assert np.all(speeds[199:] == 0.0) and speeds[198] > 0.0
    np.testing.assert_allclose(state[:3], 0.0625 * v0 / 0.5, rtol=1e-12)
