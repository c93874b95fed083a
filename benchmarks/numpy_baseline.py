"""The baseline: the closed loop as one writes it for ``scipy.integrate.solve_ivp`` without
aeroguide — a plain NumPy transcription of ``eqn:closedLoopSystemDyn`` with the saturated
guidance law (``eqn:controller``, ``eqn:controllerVelFeedback``) evaluated inside the
right-hand side (the paper's continuous-time ODE). It shares no code with the package on
purpose: it is also an independent check of the final state.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from aeroguide import Scenario


def numpy_closed_loop_rhs(s: Scenario) -> Callable[[float, np.ndarray], np.ndarray]:
    """``f(t, x)`` of the closed loop in NumPy, for a single-goal scenario."""
    m_h, B_H, u_h = s.human.m_h, s.human.B_H, np.asarray(s.human.u_h)
    k_c, l_c = s.cable.k_c, s.cable.l_c
    M_inv, B_A, delta = np.linalg.inv(s.robot.M_A), s.robot.B_A, np.asarray(s.robot.delta)
    c = s.controller
    goal = np.asarray(s.reference.p_h)
    gamma_h = c.law == "gamma_h"

    def f(t: float, x: np.ndarray) -> np.ndarray:
        p_h, v_h, p_r, v_r = x[0:3], x[3:6], x[6:9], x[9:12]
        cable = p_r - p_h
        length = np.linalg.norm(cable)
        f_c = k_c * (length - l_c) * cable / length if length > l_c else np.zeros(3)
        g_xy = c.k_h * (goal[:2] - p_r[:2])
        norm = np.linalg.norm(g_xy)
        if norm > c.gamma_max:
            g_xy = g_xy * (c.gamma_max / norm)
        u_a = np.array([g_xy[0], g_xy[1], c.f_z])
        if gamma_h:
            u_a = u_a + B_A @ v_h
        a_h = (-B_H @ v_h + f_c + u_h) / m_h
        a_h[2] = 0.0  # the ground reaction balances the vertical forces
        a_r = M_inv @ (-B_A @ v_r - f_c + u_a + delta)
        return np.concatenate([v_h, a_h, v_r, a_r])

    return f
