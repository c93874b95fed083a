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
    stretch = length - l_c
    return k_c * stretch if stretch > 0.0 else 0.0


@inner
def cable_force_into(x, k_c, l_c, out):
    """Write the force on the human ``f_c`` into ``out[0:3]`` and return the tension [N].

    ``x`` is a state of shape (12,) (:mod:`aeroguide.state`). A cable of zero length carries
    no force (its direction is undefined and ``t_c = 0`` there since ``l̄_c > 0``).
    """
    lx = x[6] - x[0]
    ly = x[7] - x[1]
    lz = x[8] - x[2]
    length = math.sqrt(lx * lx + ly * ly + lz * lz)
    t = tension(length, k_c, l_c)
    s = t / length if t > 0.0 else 0.0
    out[0] = s * lx
    out[1] = s * ly
    out[2] = s * lz
    return t


@kernel
def _cable_force_rows(x, k_c, l_c, f, t):
    for i in range(x.shape[0]):
        t[i] = cable_force_into(x[i], k_c, l_c, f[i])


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
    xs = np.atleast_2d(np.asarray(x, dtype=float))
    f = np.empty((xs.shape[0], 3))
    t = np.empty(xs.shape[0])
    _cable_force_rows(np.ascontiguousarray(xs), cable.k_c, cable.l_c, f, t)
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
    >>> cable_potential(1.7, CableParams(k_c=100.0, l_c=1.5))
    2.0...
    """
    stretch = np.maximum(np.asarray(length, dtype=float) - cable.l_c, 0.0)
    return 0.5 * cable.k_c * stretch**2
