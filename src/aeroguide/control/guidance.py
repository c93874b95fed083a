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
from collections.abc import Sequence

import numpy as np

from aeroguide._jit import inner, kernel
from aeroguide.layout import Layout
from aeroguide.model.layout import TH_B_A0, mat3_vec
from aeroguide.model.system import pack_plant
from aeroguide.params import LAWS, Scenario
from aeroguide.state import I_Y_PR, I_Y_VH, P_R, V_H

LAW_CODES = {name: code for code, name in enumerate(LAWS)}
"""Integer code of each law of :data:`aeroguide.params.LAWS` (its position there)."""
LAW_GAMMA = LAW_CODES["gamma"]
"""Integer code of the robot-state law Γ."""
LAW_GAMMA_H = LAW_CODES["gamma_h"]
"""Integer code of the human-state-aware law Γ_H."""
LAW_V_H_WEIGHT = (0.0, 1.0)
"""Weight w of each law (by code) in the family ``u_A = Γ + w B_A v_H``: 0 for Γ, 1 for Γ_H.
:func:`apply_law` and the analysis (:func:`aeroguide.analysis.theory.v_h_weight`) read it."""
LAW_READS_V_H = tuple(w != 0.0 for w in LAW_V_H_WEIGHT)
"""Whether each law (by code) reads the human velocity v_H: the node then waits for an
estimate before it guides (:mod:`aeroguide.runtime.step`)."""
if len(LAW_V_H_WEIGHT) != len(LAWS):
    raise ImportError(f"LAW_V_H_WEIGHT needs one entry per law of aeroguide.params.LAWS {LAWS}")

CTHETA = Layout(
    "ctheta",
    [
        ("k_h", 1),  # k_H [N/m]
        ("f_z", 1),  # f_z [N]
        ("gamma_max", 1),  # bound on ‖γ_xy‖ [N]
    ],
)
"""The controller's real parameters. The law is an integer code (:data:`LAW_CODES`) passed
on its own, and B_A is read from the plant vector ``theta`` (packed once, ``TH_B_A``)."""
CT_K_H = CTHETA.offset("k_h")
CT_F_Z = CTHETA.offset("f_z")
CT_GAMMA_MAX = CTHETA.offset("gamma_max")
N_CTHETA = CTHETA.size

_TINY = 1e-300  # guards the saturation ratio at zero error


def law_code(scenario: Scenario) -> int:
    """The integer code of ``scenario.controller.law`` (:data:`LAW_CODES`)."""
    return LAW_CODES[scenario.controller.law]


def pack_controllers(scenarios: Sequence[Scenario]) -> tuple[np.ndarray, np.ndarray]:
    """Controller parameters ``ctheta`` (m, N_CTHETA) and law codes (m,) int64.

    Examples
    --------
    >>> ct, law = pack_controllers([Scenario()])
    >>> ct[0].tolist(), law.tolist()
    ([1.5, 5.0, 3.0], [0])
    """
    c = [s.controller for s in scenarios]
    ct = CTHETA.pack(
        {
            "k_h": [x.k_h for x in c],
            "f_z": [x.f_z for x in c],
            "gamma_max": [x.gamma_max for x in c],
        },
        rows=len(c),
    )
    return ct, np.array([law_code(s) for s in scenarios], dtype=np.int64)


@inner
def law_v_h_weight(law):
    """The weight w of v_H of the law with code ``law`` (:data:`LAW_V_H_WEIGHT`), as a
    select of constants: a table lookup would let the SIMD lanes and the single run fuse the
    products differently (``tests/sim/test_lanes.py`` checks their bits)."""
    return LAW_V_H_WEIGHT[LAW_GAMMA_H] if law == LAW_GAMMA_H else LAW_V_H_WEIGHT[LAW_GAMMA]


@inner
def saturated_gamma(p_x, p_y, goal_x, goal_y, ctheta):
    """Γ(x), the saturated robot-state law, from the planar robot position ``p_x, p_y`` [m]
    and goal [m]: ``(γ_x, γ_y, γ_z)`` [N] (module notes; ``eqn:controller``)."""
    k_h = ctheta[CT_K_H]
    gx = k_h * (goal_x - p_x)
    gy = k_h * (goal_y - p_y)
    gmax = ctheta[CT_GAMMA_MAX]
    scale = min(1.0, gmax / max(math.sqrt(gx * gx + gy * gy), _TINY))
    return gx * scale, gy * scale, ctheta[CT_F_Z]


@inner
def apply_law(y, goal_x, goal_y, law, ctheta, theta):
    """The guidance law on scalars: ``(γ, u_A)``, two 3-tuples [N].

    Parameters
    ----------
    y : array or tuple, shape (6,)
        What the law reads, ``[p_R, v_H]`` (:data:`aeroguide.state.Y_P_R`, ``Y_V_H``): the
        robot position [m] and, for Γ_H, the human velocity [m/s].
    goal_x, goal_y : float
        Planar human goal p_H^r [m] (its z is 0 and ``K_H`` has no z gain).
    law : int
        :data:`LAW_GAMMA` or :data:`LAW_GAMMA_H`.
    ctheta : array or tuple, shape (N_CTHETA,)
        From :func:`pack_controllers`.
    theta : array or tuple, shape (N_THETA,)
        The plant vector (:func:`aeroguide.model.system.pack_plant`): B_A of Γ_H.

    Returns
    -------
    gamma : tuple of 3 floats
        The saturated robot-state law γ = Γ [N].
    u_a : tuple of 3 floats
        The admittance input: Γ, or Γ_H = Γ + B_A v_H [N].

    Notes
    -----
    Branch-free and array-free (see :func:`aeroguide.model.cable.cable_force_of`): the law
    code selects the weight w of the velocity feedback term (:func:`law_v_h_weight`).
    """
    w = law_v_h_weight(law)
    gx, gy, gz = saturated_gamma(y[I_Y_PR], y[I_Y_PR + 1], goal_x, goal_y, ctheta)
    v = I_Y_VH
    fb = mat3_vec(theta, TH_B_A0, y[v], y[v + 1], y[v + 2])
    u_a = (gx + w * fb[0], gy + w * fb[1], gz + w * fb[2])
    return (gx, gy, gz), u_a


@kernel
def guidance_into(y, goals, gi, law, ctheta, theta, gamma, u):
    """Array form of :func:`apply_law`: γ into ``gamma`` (3,), u_A into ``u[0:3]``.

    ``goals`` has shape (n, 3) and ``goals[gi]`` is tracked; other entries of ``u`` are
    left alone. Returns whether the planar error is saturated.
    """
    g, u_a = apply_law(y, goals[gi, 0], goals[gi, 1], law, ctheta, theta)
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
    ct, law = pack_controllers([params])
    guidance_into(y, goals, 0, law[0], ct[0], pack_plant(params), gamma, u_a)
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
