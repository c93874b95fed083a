"""The guidance laws Γ (``eqn:controller``) and Γ_H (``eqn:controllerVelFeedback``).

Robot-state law (Theorem ``thm:stability``)::

    Γ(x) = K_H e_R + f_c^r,   K_H = diag(k_H, k_H, 0),   e_R = p_R^r - p_R
    f_c^r = f_z z_W                                   (eqn:regulation:cableForceRef)
    p_R^r = p_H^r + f_c^r (1/k_c + l̄_c/‖f_c^r‖)       (eqn:regulation:pRRef)

Far from the goal the planar error is saturated so that the planar guidance force has norm at
most ``gamma_max``: ``γ_xy = k_H e_R,xy · min(1, gamma_max / ‖k_H e_R,xy‖)``, ``γ_z = f_z``
(``K_H`` has no z gain, so the vertical reference offset of p_R^r never enters Γ).

Human-state-aware law (Theorem ``thm:stability:velFeedback``)::

    Γ_H(x) = Γ(x) + B_A v_H
"""

from __future__ import annotations

import math

import numpy as np

from aeroguide._jit import inner, kernel
from aeroguide.params import Scenario
from aeroguide.state import I_Y_PR, I_Y_VH, P_R, V_H

LAW_GAMMA = 0
"""Integer code of the robot-state law Γ."""
LAW_GAMMA_H = 1
"""Integer code of the human-state-aware law Γ_H."""
LAW_CODES = {"gamma": LAW_GAMMA, "gamma_h": LAW_GAMMA_H}

# Layout of the flat controller parameter vector.
CT_LAW = 0
CT_K_H = 1  # k_H [N/m]
CT_F_Z = 2  # f_z [N]
CT_GAMMA_MAX = 3  # bound on ‖γ_xy‖ [N]
CT_B_A0 = 4  # B_A, row-major in 9 entries [kg/s]
CT_B_A = slice(CT_B_A0, CT_B_A0 + 9)
N_CTHETA = 13
_TINY = 1e-300  # guards the saturation ratio at zero error


def pack_controller(scenario: Scenario) -> np.ndarray:
    """Flat controller parameter vector of shape (13,) for the compiled kernels.

    Examples
    --------
    >>> pack_controller(Scenario())[:4].tolist()
    [0.0, 1.5, 5.0, 3.0]
    """
    c = scenario.controller
    ct = np.empty(N_CTHETA)
    ct[CT_LAW] = LAW_CODES[c.law]
    ct[CT_K_H] = c.k_h
    ct[CT_F_Z] = c.f_z
    ct[CT_GAMMA_MAX] = c.gamma_max
    ct[CT_B_A] = scenario.robot.B_A.ravel()
    return ct


@inner
def guidance_law(y, goal_x, goal_y, ctheta):
    """The guidance law on scalars: ``(γ, u_A)``, two 3-tuples [N].

    Parameters
    ----------
    y : array or tuple, shape (6,)
        What the law reads, ``[p_R, v_H]`` (:data:`aeroguide.state.Y_P_R`, ``Y_V_H``): the
        robot position [m] and, for Γ_H, the human velocity [m/s].
    goal_x, goal_y : float
        Planar human goal p_H^r [m] (its z is 0 and ``K_H`` has no z gain).
    ctheta : array, shape (13,)
        From :func:`pack_controller`.

    Returns
    -------
    gamma : tuple of 3 floats
        The saturated robot-state law γ = Γ [N].
    u_a : tuple of 3 floats
        The admittance input: Γ, or Γ_H = Γ + B_A v_H [N].

    Notes
    -----
    Branch-free and array-free (see :func:`aeroguide.model.cable.cable_force_of`): the law
    code (0 for Γ, 1 for Γ_H) weights the velocity feedback term.
    """
    k_h = ctheta[CT_K_H]
    gx = k_h * (goal_x - y[I_Y_PR])
    gy = k_h * (goal_y - y[I_Y_PR + 1])
    gmax = ctheta[CT_GAMMA_MAX]
    scale = min(1.0, gmax / max(math.sqrt(gx * gx + gy * gy), _TINY))
    gx *= scale
    gy *= scale
    gz = ctheta[CT_F_Z]
    w = ctheta[CT_LAW]
    b, v = CT_B_A0, I_Y_VH
    vx, vy, vz = y[v], y[v + 1], y[v + 2]
    u_a = (
        gx + w * (ctheta[b] * vx + ctheta[b + 1] * vy + ctheta[b + 2] * vz),
        gy + w * (ctheta[b + 3] * vx + ctheta[b + 4] * vy + ctheta[b + 5] * vz),
        gz + w * (ctheta[b + 6] * vx + ctheta[b + 7] * vy + ctheta[b + 8] * vz),
    )
    return (gx, gy, gz), u_a


@kernel
def guidance_into(y, goals, gi, ctheta, gamma, u):
    """Array form of :func:`guidance_law`: γ into ``gamma`` (3,), u_A into ``u[0:3]``.

    ``goals`` has shape (n, 3) and ``goals[gi]`` is tracked; other entries of ``u`` are
    left alone. Returns whether the planar error is saturated.
    """
    g, u_a = guidance_law(y, goals[gi, 0], goals[gi, 1], ctheta)
    for i in range(3):
        gamma[i] = g[i]
        u[i] = u_a[i]
    k_h = ctheta[CT_K_H]
    ex = goals[gi, 0] - y[I_Y_PR]
    ey = goals[gi, 1] - y[I_Y_PR + 1]
    return k_h * math.sqrt(ex * ex + ey * ey) > ctheta[CT_GAMMA_MAX]


def guidance(x: np.ndarray, goal, params: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """Guidance force γ and admittance input u_A for a state (``eqn:controllerVelFeedback``).

    Parameters
    ----------
    x : numpy.ndarray, shape (12,)
        State, see :mod:`aeroguide.state`.
    goal : array_like, shape (3,)
        Human goal p_H^r [m].
    params : Scenario

    Returns
    -------
    gamma : numpy.ndarray, shape (3,)
        Saturated robot-state law γ = Γ(x) [N].
    u_a : numpy.ndarray, shape (3,)
        ``Γ(x)`` for law ``"gamma"``, ``Γ(x) + B_A v_H`` for ``"gamma_h"`` [N].

    Examples
    --------
    >>> s = Scenario()
    >>> gamma, u = guidance(s.initial_state(), [10.0, 0.0, 0.0], s)
    >>> gamma.tolist()  # far goal: saturated at 3 N along +x, f_z = 5 N up
    [3.0, 0.0, 5.0]
    """
    x = np.asarray(x, dtype=float)
    y = np.concatenate([x[P_R], x[V_H]])
    gamma, u_a = np.empty(3), np.empty(3)
    goals = np.asarray(goal, dtype=float).reshape(1, 3)
    guidance_into(y, goals, 0, pack_controller(params), gamma, u_a)
    return gamma, u_a


def robot_reference(goal, params: Scenario) -> np.ndarray:
    """Robot reference position p_R^r for a human goal (``eqn:regulation:pRRef``).

    ``p_R^r = p_H^r + f_c^r (1/k_c + l̄_c/‖f_c^r‖)`` with ``f_c^r = f_z z_W``: the point
    straight above the goal at which the cable holds f_z.

    Examples
    --------
    >>> robot_reference([1.0, 2.0, 0.0], Scenario()).tolist()
    [1.0, 2.0, 1.51]
    """
    f_z, cable = params.controller.f_z, params.cable
    p = np.array(goal, dtype=float)
    p[2] += f_z * (1.0 / cable.k_c + cable.l_c / abs(f_z))
    return p
