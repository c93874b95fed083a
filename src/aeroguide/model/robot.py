"""Admittance-controlled robot (``eqn:admittance``).

``a_R = M_A^{-1} (-B_A v_R - f_c + u_A + δ)``: the position controller renders a virtual
mass M_A and damping B_A driven by the measured cable force ``-f_c``, the input u_A (the
guidance law) and the bounded tracking error δ.
"""

from __future__ import annotations

from aeroguide._jit import inner
from aeroguide.model.layout import TH_B_A0, TH_M_A_INV0
from aeroguide.state import I_DELTA, I_UA, I_VR


@inner
def robot_accel(x, f, u, theta):
    """Robot acceleration ``a_R`` [m/s^2] as a 3-tuple (``eqn:admittance``).

    Parameters
    ----------
    x : array or tuple, shape (12,)
        State (:mod:`aeroguide.state`); the robot velocity is ``x[9:12]``.
    f : tuple of 3 floats
        Cable force on the human [N] (the robot feels ``-f``).
    u : array or tuple, shape (9,)
        Plant input: u_A is ``u[0:3]``, δ is ``u[6:9]`` [N].
    theta : array, shape (32,)
        Plant parameters (:func:`aeroguide.model.system.pack_plant`).
    """
    vx, vy, vz = x[I_VR], x[I_VR + 1], x[I_VR + 2]
    b, m = TH_B_A0, TH_M_A_INV0
    w0 = u[I_UA] + u[I_DELTA] - f[0] - (theta[b] * vx + theta[b + 1] * vy + theta[b + 2] * vz)
    w1 = (
        u[I_UA + 1]
        + u[I_DELTA + 1]
        - f[1]
        - (theta[b + 3] * vx + theta[b + 4] * vy + theta[b + 5] * vz)
    )
    w2 = (
        u[I_UA + 2]
        + u[I_DELTA + 2]
        - f[2]
        - (theta[b + 6] * vx + theta[b + 7] * vy + theta[b + 8] * vz)
    )
    return (
        theta[m] * w0 + theta[m + 1] * w1 + theta[m + 2] * w2,
        theta[m + 3] * w0 + theta[m + 4] * w1 + theta[m + 5] * w2,
        theta[m + 6] * w0 + theta[m + 7] * w1 + theta[m + 8] * w2,
    )
