"""Human mass–damper walking on the ground (``eqn:humanModel``).

``m_H a_H = -g_H - B_H v_H + f_c + f_g + u_H`` with the ground constraint
``a_H·z_W = v_H·z_W = 0``: the ground reaction ``f_g`` (along z_W) cancels the vertical part,
so only the planar components move the human. The constraint holds while ``f_g ≥ 0``, i.e.
while the cable and the human's own vertical force do not lift the human off the ground.
"""

from __future__ import annotations

from aeroguide._jit import inner
from aeroguide.model.layout import TH_B_H0, TH_G, TH_M_H, TH_M_H_INV, mat3_vec
from aeroguide.state import I_UH, I_VH


@inner
def human_accel(x, f, u, theta):
    """Human acceleration ``a_H = (a_x, a_y, 0)`` [m/s^2] (``eqn:humanModel``).

    Parameters
    ----------
    x : array or tuple, shape (12,)
        State (:mod:`aeroguide.state`); the human velocity is ``x[3:6]``.
    f : tuple of 3 floats
        Cable force on the human [N].
    u : array or tuple, shape (9,)
        Plant input; the human intent force u_H is ``u[3:6]`` [N].
    theta : array, shape (32,)
        Plant parameters (:func:`aeroguide.model.system.pack_plant`).
    """
    damping = mat3_vec(theta, TH_B_H0, x[I_VH], x[I_VH + 1], x[I_VH + 2])
    inv_m = theta[TH_M_H_INV]
    fx = f[0] + u[I_UH] - damping[0]
    fy = f[1] + u[I_UH + 1] - damping[1]
    return inv_m * fx, inv_m * fy, 0.0  # ground constraint: f_g cancels the vertical balance


@inner
def ground_reaction_of(x, f, u, theta):
    """Ground reaction ``f_g·z_W`` [N] that keeps the human on the ground (``eqn:humanModel``).

    A negative value means the constraint would need the ground to pull: the human is lifted.
    """
    damping_z = mat3_vec(theta, TH_B_H0, x[I_VH], x[I_VH + 1], x[I_VH + 2])[2]
    return theta[TH_M_H] * theta[TH_G] - (f[2] + u[I_UH + 2] - damping_z)
