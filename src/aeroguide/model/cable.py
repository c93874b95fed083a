"""Unilateral-spring cable (``eqn:cableForce``).

``f_c = t_c(‖l_c‖) l_c / ‖l_c‖`` with ``l_c = p_R - p_H`` and
``t_c = k_c (‖l_c‖ - l̄_c)`` if the cable is stretched beyond its rest length, else 0.
``f_c`` acts on the human at O_H; the robot feels ``-f_c``.
"""

from __future__ import annotations

import math

import numpy as np

from aeroguide._jit import inner, kernel
from aeroguide.params import CableParams
from aeroguide.state import I_PH, I_PR


@inner
def tension(length: float, k_c: float, l_c: float) -> float:
    """Cable tension ``t_c(‖l_c‖)`` [N] (``eqn:cableForce``).

    Parameters
    ----------
    length : float
        Distance ``‖p_R - p_H‖`` [m].
    k_c : float
        Elastic coefficient [N/m].
    l_c : float
        Rest length l̄_c [m].

    Examples
    --------
    >>> tension(1.6, 500.0, 1.5), tension(1.4, 500.0, 1.5)
    (50.0..., 0.0)
    """
    return k_c * max(length - l_c, 0.0)


@inner
def cable_force_of(x, k_c, l_c):
    """Cable force on the human and tension, ``(f_x, f_y, f_z, t_c)`` [N].

    ``x`` is a state (array or 12-tuple, :mod:`aeroguide.state`). A cable of zero length
    carries no force (its direction is undefined, and ``t_c = 0`` there since ``l̄_c > 0``).

    Notes
    -----
    Branch-free (``max`` instead of ``if``) and array-free (scalars in, a tuple out), so that
    it compiles to straight-line code inside the simulation loop.
    """
    lx = x[I_PR] - x[I_PH]
    ly = x[I_PR + 1] - x[I_PH + 1]
    lz = x[I_PR + 2] - x[I_PH + 2]
    length = math.sqrt(lx * lx + ly * ly + lz * lz)
    t = tension(length, k_c, l_c)
    s = t / max(length, l_c)  # t = 0 whenever length <= l_c, so this never divides by 0
    return s * lx, s * ly, s * lz, t


@kernel
def _cable_force_rows(x, k_c, l_c, f, t):
    for i in range(x.shape[0]):
        f[i, 0], f[i, 1], f[i, 2], t[i] = cable_force_of(x[i], k_c, l_c)


def cable_force(x: np.ndarray, cable: CableParams) -> tuple[np.ndarray, np.ndarray]:
    """Cable force on the human and tension along states (``eqn:cableForce``).

    Parameters
    ----------
    x : numpy.ndarray, shape (12,) or (n, 12)
        State(s), see :mod:`aeroguide.state`.
    cable : CableParams

    Returns
    -------
    f_c : numpy.ndarray, shape (3,) or (n, 3)
        Force applied to the human [N]; the robot feels ``-f_c``.
    t_c : float or numpy.ndarray, shape (n,)
        Tension [N], zero when slack.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.zeros(12); x[8] = 1.6
    >>> f, t = cable_force(x, CableParams(k_c=500.0, l_c=1.5))
    >>> f.round(6).tolist(), round(float(t), 6)
    ([0.0, 0.0, 50.0], 50.0)
    """
    xs = np.ascontiguousarray(np.atleast_2d(np.asarray(x, dtype=float)))
    f = np.empty((xs.shape[0], 3))
    t = np.empty(xs.shape[0])
    _cable_force_rows(xs, cable.k_c, cable.l_c, f, t)
    if np.ndim(x) == 1:
        return f[0], t[0]
    return f, t


def cable_potential(length, cable: CableParams):
    """Elastic energy ``∫_{l̄_c}^{‖l_c‖} t_c(τ) dτ = k_c/2 · max(0, ‖l_c‖ - l̄_c)^2`` [J].

    This is the integral term of the Lyapunov functions ``eqn:lyapunovFunction:regulation``
    and ``eqn:lyapunovFunction:posCtrlSat:error``, taken from the rest length (the paper's
    lower limit ``l_c0`` only shifts it by a constant).

    Examples
    --------
    >>> round(float(cable_potential(1.7, CableParams(k_c=100.0, l_c=1.5))), 9)
    2.0
    """
    stretch = np.maximum(np.asarray(length, dtype=float) - cable.l_c, 0.0)
    return 0.5 * cable.k_c * stretch**2
