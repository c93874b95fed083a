"""Admittance-controlled robot (``eqn:admittance``).

``a_R = M_A^{-1} (-B_A v_R - f_c + u_A + δ)``: the position controller renders a virtual
mass M_A and damping B_A driven by the measured cable force ``-f_c``, the input u_A (the
guidance law) and the bounded tracking error δ.
"""

from __future__ import annotations

from aeroguide._jit import inner
from aeroguide.model.layout import TH_B_A0, TH_M_A_INV0, mat3_vec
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
    damping = mat3_vec(theta, TH_B_A0, x[I_VR], x[I_VR + 1], x[I_VR + 2])
    w0 = u[I_UA] + u[I_DELTA] - f[0] - damping[0]
    w1 = u[I_UA + 1] + u[I_DELTA + 1] - f[1] - damping[1]
    w2 = u[I_UA + 2] + u[I_DELTA + 2] - f[2] - damping[2]
    return mat3_vec(theta, TH_M_A_INV0, w0, w1, w2)
