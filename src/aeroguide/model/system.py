"""The coupled human–cable–robot dynamics (``eqn:closedLoopSystemDyn``).

``x_dot = f(x, u)`` with ``x = [p_H, v_H, p_R, v_R]`` and ``u = [u_A, u_H, δ]``
(:mod:`aeroguide.state`), i.e. the robustness form ``eqn:closedLoopSystemDynPassivity``;
the nominal ``eqn:closedLoopSystemDyn`` is ``u_H = δ = 0``.

The compiled kernel :func:`plant_rhs_into` reads the plant parameters from a flat vector
``theta`` built once by :func:`pack_plant`, laid out as :mod:`aeroguide.model.layout` names.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from aeroguide._jit import inner, kernel
from aeroguide.model.cable import cable_force_of
from aeroguide.model.human import ground_reaction_of, human_accel
from aeroguide.model.layout import TH_K_C, TH_L_C, THETA
from aeroguide.model.robot import robot_accel
from aeroguide.params import G, Scenario
from aeroguide.state import I_VH, I_VR, NU, NX


def pack_plant(scenario: Scenario) -> np.ndarray:
    """Flat plant parameter vector ``theta`` of shape (32,) for the compiled kernels.

    Examples
    --------
    >>> theta = pack_plant(Scenario())
    >>> float(theta[TH_K_C]), float(theta[TH_L_C]), theta.shape
    (500.0, 1.5, (32,))
    """
    return pack_plants([scenario])[0]


def pack_plants(scenarios: Sequence[Scenario]) -> np.ndarray:
    """:func:`pack_plant` for many scenarios at once, shape (m, 32) (one batched inverse)."""
    m = len(scenarios)
    m_h = np.array([s.human.m_h for s in scenarios], dtype=float)
    return THETA.pack(
        {
            "m_h": m_h,
            "g": G,
            "k_c": [s.cable.k_c for s in scenarios],
            "l_c": [s.cable.l_c for s in scenarios],
            "b_h": np.array([s.human.B_H for s in scenarios]),
            "m_a_inv": np.linalg.inv(np.array([s.robot.M_A for s in scenarios])),
            "b_a": np.array([s.robot.B_A for s in scenarios]),
            "m_h_inv": 1.0 / m_h,
        },
        rows=m,
    )


def pack_input(u_a, scenario: Scenario) -> np.ndarray:
    """Plant input ``u = [u_A, u_H, δ]`` of shape (9,) with the scenario's u_H and δ."""
    return np.concatenate([np.asarray(u_a, float), scenario.human.u_h, scenario.robot.delta])


@inner
def plant_rhs(x, u, theta):
    """``x_dot = f(x, u)`` as a 12-tuple, and the cable tension [N].

    Parameters
    ----------
    x : array or tuple, shape (12,)
    u : array or tuple, shape (9,)
        ``[u_A, u_H, δ]`` [N].
    theta : array, shape (32,)
        From :func:`pack_plant`.

    Returns
    -------
    x_dot : tuple of 12 floats
    t_c : float
    f_c : tuple of 3 floats
        Cable force on the human [N].

    Notes
    -----
    Written on scalars and tuples, without arrays: compiled into the simulation loop it
    becomes straight-line code whose values stay in registers.
    """
    fx, fy, fz, t = cable_force_of(x, theta[TH_K_C], theta[TH_L_C])
    f = (fx, fy, fz)
    ah = human_accel(x, f, u, theta)
    ar = robot_accel(x, f, u, theta)
    x_dot = (
        x[I_VH],
        x[I_VH + 1],
        x[I_VH + 2],
        ah[0],
        ah[1],
        ah[2],
        x[I_VR],
        x[I_VR + 1],
        x[I_VR + 2],
        ar[0],
        ar[1],
        ar[2],
    )
    return x_dot, t, f


@kernel
def plant_rhs_into(x, u, theta, f_c, out):
    """Array form of :func:`plant_rhs`: write ``x_dot`` into ``out`` (12,), ``f_c`` (3,).

    Returns the tension [N]. For callers that hold arrays (the reference solver, runtimes).
    """
    x_dot, t, f = plant_rhs(x, u, theta)
    for i in range(NX):
        out[i] = x_dot[i]
    for i in range(3):
        f_c[i] = f[i]
    return t


def rhs(t: float, x: np.ndarray, u: np.ndarray, params: Scenario) -> np.ndarray:
    """Plant dynamics ``x_dot = f(x, u)`` (``eqn:closedLoopSystemDynPassivity``).

    Parameters
    ----------
    t : float
        Time [s] (the plant is time-invariant; kept for the common calling convention).
    x : numpy.ndarray, shape (12,)
        State, see :mod:`aeroguide.state`.
    u : numpy.ndarray, shape (3,) or (9,)
        ``u_A`` [N], or ``[u_A, u_H, δ]``; with only u_A the scenario's u_H and δ are used.
    params : Scenario

    Returns
    -------
    numpy.ndarray, shape (12,)

    Examples
    --------
    >>> s = Scenario()
    >>> xd = rhs(0.0, s.initial_state(), [0.0, 0.0, 5.0], s)
    >>> bool(np.allclose(xd, 0.0))  # at rest, cable holding f_z = 5 N: an equilibrium
    True
    """
    u = np.asarray(u, dtype=float)
    if u.shape == (3,):
        u = pack_input(u, params)
    if u.shape != (NU,) or np.shape(x) != (NX,):
        raise ValueError(
            f"rhs needs x of shape (12,) and u of shape (3,) or (9,), got "
            f"{np.shape(x)} and {u.shape}"
        )
    out = np.empty(NX)
    plant_rhs_into(np.asarray(x, dtype=float), u, pack_plant(params), np.empty(3), out)
    return out


@kernel
def _ground_rows(x, u, theta, out):
    for i in range(x.shape[0]):
        fx, fy, fz, _ = cable_force_of(x[i], theta[TH_K_C], theta[TH_L_C])
        out[i] = ground_reaction_of(x[i], (fx, fy, fz), u, theta)


def ground_reaction(x: np.ndarray, params: Scenario) -> np.ndarray:
    """Vertical ground reaction ``f_g·z_W`` [N] along states of shape (n, 12) or (12,).

    Negative values mean the model's ground constraint is violated (the human is lifted).

    Examples
    --------
    >>> s = Scenario()
    >>> round(float(ground_reaction(s.initial_state(), s)), 6)  # m_H g - f_z
    681.7
    """
    xs = np.ascontiguousarray(np.atleast_2d(np.asarray(x, dtype=float)))
    out = np.empty(xs.shape[0])
    _ground_rows(xs, pack_input(np.zeros(3), params), pack_plant(params), out)
    return out[0] if np.ndim(x) == 1 else out
