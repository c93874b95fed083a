"""The paper's Lyapunov functions, evaluated along trajectories, and their closed-form rates.

Two functions of the state ``x = [p_H, v_H, p_R, v_R]`` (:mod:`aeroguide.state`), vectorised
over rows of an ``(n, 12)`` array. Both use the cable energy ``U(‖l‖) = k_c/2 · max(0, ‖l‖ −
l̄_c)²`` (:func:`aeroguide.model.cable_potential`), whose gradient in ``l = p_R − p_H`` is the
cable force f_c.

Regulation, :func:`lyapunov_regulation` (``eqn:lyapunovFunction:regulation``)::

    V = ½ (m_H |v_H|² + v_Rᵀ M_A v_R) + P(e_R,xy) + U(‖l‖) − lᵀ f^r + V_0,   f^r = f_z z_W

with ``e_R = p_R^r − p_R``. Unsaturated, the paper's ``P = ½ e_Rᵀ K_H e_R``. Since the guidance
saturates ``‖γ_xy‖ ≤ gamma_max``, this module uses the potential whose gradient is the saturated
force (a Huber function of the planar error, :func:`position_potential`): it equals the paper's
``P`` while unsaturated and makes the rate identities hold globally, saturated or not::

    Γ  : V̇ = −v_Hᵀ B_H v_H − v_Rᵀ B_A v_R
    Γ_H: V̇ = −[v_H; v_R]ᵀ B [v_H; v_R],   B = [[B_H, −B_A/2], [−B_A/2, B_A]]

(plus ``v_H·u_H + v_R·δ`` with human force and model error, the supply rate of
``thm:passivity:regulation``). The constant V_0 makes ``V(x̄) = 0`` at the equilibrium of
:func:`aeroguide.analysis.theory.regulation_equilibrium`. The paper writes
``V_0 = f_z²/k_c + 2 l̄_c f_z``; with the cable integral taken from the rest length, the
constant that zeroes V at x̄ is ``f_z²/(2 k_c) + l̄_c f_z`` (half the paper's). Constants do
not change V̇.

Saturated input, :func:`lyapunov_saturated` (``eqn:lyapunovFunction:posCtrlSat:error``)::

    V = ½ (m_H |v_H − v*|² + (v_R − v*)ᵀ M_A (v_R − v*)) + U(‖l‖) − lᵀ f* + V_0

with v* and the steady cable force f* of :func:`~aeroguide.analysis.theory.saturated_steady_state`
and V_0 zeroing V on the steady trajectory (``l = l*``). Its rate along the dynamics with the
constant input γ* is ``−ṽ_Hᵀ B_H ṽ_H − ṽ_Rᵀ B_A ṽ_R`` (Γ) or ``−[ṽ_H; ṽ_R]ᵀ B [ṽ_H; ṽ_R]``
(Γ_H), ``ṽ = v − v*``. The paper writes the linear term as ``−lᵀ B_H v*``, which is only the
planar part of f* (``f*_xy = B_H,xy v*_xy``); it omits ``−l_z f*_z`` and with its literal form
V̇ has the extra term ``f*_z v_R,z`` (≈ ``f_z v_R,z``), which is not sign-definite. Using f*
(the full steady cable force) removes it.

Both functions assume the ground constraint ``v_H,z = 0`` that every trajectory of the model
satisfies. V is continuously differentiable (the cable and the saturation are C¹), so the
rates hold with a slack cable too.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from aeroguide.analysis.theory import _goal, saturated_steady_state, v_h_weight
from aeroguide.model.cable import cable_potential
from aeroguide.params import Scenario
from aeroguide.state import NX, P_H, P_R, V_H, V_R

__all__ = [
    "dissipation_matrix",
    "lyapunov_rate_closed_form",
    "lyapunov_regulation",
    "lyapunov_saturated",
    "position_potential",
]


def _states(x: ArrayLike) -> tuple[np.ndarray, bool]:
    a = np.asarray(x, dtype=float)
    single = a.ndim == 1
    a = np.atleast_2d(a)
    if a.ndim != 2 or a.shape[1] != NX:
        raise ValueError(f"x must have shape (12,) or (n, 12), got {np.shape(x)}")
    return a, single


def _out(v: np.ndarray, single: bool):
    return float(v[0]) if single else v


def _quad(v: np.ndarray, m: np.ndarray) -> np.ndarray:
    return np.einsum("ni,ij,nj->n", v, m, v)


def position_potential(e_xy: ArrayLike, k_h: float, gamma_max: float) -> np.ndarray:
    """Potential of the saturated planar guidance force [J], shape ``e_xy.shape[:-1]``.

    ``P(e) = ½ k_H |e|²`` for ``k_H |e| ≤ γ_max`` and ``γ_max |e| − γ_max²/(2 k_H)`` beyond: C¹,
    convex, with gradient ``γ_xy = k_H e · min(1, γ_max / (k_H |e|))``, the saturated law of
    :func:`aeroguide.control.guidance`. Unsaturated it is the paper's ``½ e_Rᵀ K_H e_R``
    (``eqn:lyapunovFunction:regulation``).

    Parameters
    ----------
    e_xy : array_like, shape (..., 2)
        Planar robot position error ``p_R^r − p_R`` [m].
    k_h : float
        Planar gain k_H [N/m].
    gamma_max : float
        Saturation of ‖γ_xy‖ [N].

    Examples
    --------
    >>> position_potential([[1.0, 0.0], [4.0, 0.0]], k_h=1.5, gamma_max=3.0).tolist()
    [0.75, 9.0]
    """
    e = np.asarray(e_xy, dtype=float)
    r = np.hypot(e[..., 0], e[..., 1])
    r0 = gamma_max / k_h
    return np.where(r <= r0, 0.5 * k_h * r**2, gamma_max * r - 0.5 * gamma_max * r0)


def dissipation_matrix(scenario: Scenario) -> np.ndarray:
    """Damping matrix of the Lyapunov rate ``V̇ = −wᵀ B w``, ``w = [v_H; v_R]``, shape (6, 6).

    ``blockdiag(B_H, B_A)`` for Γ (Theorems ``thm:stability``, ``thm:stability:posCtrlSat``);
    ``[[B_H, −B_A/2], [−B_A/2, B_A]]`` for Γ_H (``eqn:dampingLyapunov:schurComplement``)
    [kg/s].

    Examples
    --------
    >>> s = Scenario().with_updates({"controller.law": "gamma_h", "robot.b_a": 20.0})
    >>> dissipation_matrix(s)[0, [0, 3]].tolist()
    [30.0, -10.0]
    """
    B_H, B_A = scenario.human.B_H, scenario.robot.B_A
    off = -0.5 * v_h_weight(scenario) * B_A
    return np.block([[B_H, off], [off.T, B_A]])


def lyapunov_regulation(
    x: ArrayLike, scenario: Scenario, goal: ArrayLike | None = None
) -> np.ndarray | float:
    """Regulation Lyapunov function V(x) [J] (``eqn:lyapunovFunction:regulation``).

    See the module notes for the saturated position potential and the constant V_0. V ≥ 0 with
    ``V = 0`` only at the equilibrium x̄, for both laws.

    Parameters
    ----------
    x : array_like, shape (12,) or (n, 12)
        States (:mod:`aeroguide.state`).
    scenario : Scenario
    goal : array_like, shape (3,), optional
        Human goal p_H^r [m]; default ``scenario.reference.p_h`` (with waypoints, V refers to
        this one fixed goal).

    Returns
    -------
    float or numpy.ndarray, shape (n,)

    Examples
    --------
    >>> from aeroguide.analysis.theory import regulation_equilibrium
    >>> s = Scenario()
    >>> round(lyapunov_regulation(regulation_equilibrium(s), s), 12)
    0.0
    >>> x = regulation_equilibrium(s); x[3] = 1.0  # human moving at 1 m/s: ½ m_H
    >>> round(lyapunov_regulation(x, s), 9)
    35.0
    """
    xs, single = _states(x)
    g = _goal(scenario, goal)
    c, cable = scenario.controller, scenario.cable
    kin = 0.5 * (
        scenario.human.m_h * np.sum(xs[:, V_H] ** 2, axis=1) + _quad(xs[:, V_R], scenario.robot.M_A)
    )
    pot = position_potential(g[:2] - xs[:, 6:8], c.k_h, c.gamma_max)
    lc = xs[:, P_R] - xs[:, P_H]
    cab = cable_potential(np.linalg.norm(lc, axis=1), cable)
    v0 = c.f_z**2 / (2.0 * cable.k_c) + cable.l_c * c.f_z
    return _out(kin + pot + cab - c.f_z * lc[:, 2] + v0, single)


def lyapunov_saturated(
    x: ArrayLike, scenario: Scenario, gamma_xy: ArrayLike | None = None
) -> np.ndarray | float:
    """Lyapunov function of the saturated-input steady state [J]
    (``eqn:lyapunovFunction:posCtrlSat:error``).

    Uses the full steady cable force f* in the linear term (see the module notes on the
    paper's ``−lᵀ B_H v*``). V ≥ 0, zero exactly on the constant-velocity trajectory (any
    position along it: V depends on the velocities and on ``l = p_R − p_H`` only).

    Parameters
    ----------
    x : array_like, shape (12,) or (n, 12)
    scenario : Scenario
    gamma_xy : array_like, shape (2,), optional
        Constant planar guidance [N], as in
        :func:`~aeroguide.analysis.theory.saturated_steady_state`.

    Returns
    -------
    float or numpy.ndarray, shape (n,)

    Examples
    --------
    >>> from aeroguide.analysis.theory import saturated_steady_state
    >>> s = Scenario()
    >>> round(lyapunov_saturated(saturated_steady_state(s).state([4.0, 0.0, 0.0]), s), 12)
    0.0
    """
    xs, single = _states(x)
    ss = saturated_steady_state(scenario, gamma_xy)
    cable = scenario.cable
    v = ss.v_star
    kin = 0.5 * (
        scenario.human.m_h * np.sum((xs[:, V_H] - v) ** 2, axis=1)
        + _quad(xs[:, V_R] - v, scenario.robot.M_A)
    )
    lc = xs[:, P_R] - xs[:, P_H]
    cab = cable_potential(np.linalg.norm(lc, axis=1), cable)
    f = ss.tension
    v0 = f**2 / (2.0 * cable.k_c) + cable.l_c * f
    return _out(kin + cab - lc @ ss.f_c + v0, single)


def lyapunov_rate_closed_form(
    x: ArrayLike,
    scenario: Scenario,
    kind: Literal["regulation", "saturated"] = "regulation",
    gamma_xy: ArrayLike | None = None,
) -> np.ndarray | float:
    """The paper's closed-form V̇ [W] at states, for the scenario's law.

    ``"regulation"``: ``−wᵀ B w + v_H·u_H + v_R·δ`` with ``w = [v_H; v_R]`` and B from
    :func:`dissipation_matrix` (Theorems ``thm:stability``, ``thm:stability:velFeedback``;
    supply rate of ``thm:passivity:regulation``). It is the rate of
    :func:`lyapunov_regulation` along the closed loop with the saturated law, for any goal.

    ``"saturated"``: ``−w̃ᵀ B w̃`` with ``w̃ = [v_H − v*; v_R − v*]`` (Theorems
    ``thm:stability:posCtrlSat``, ``thm:stability:posCtrlSat:Hvel``), the rate of
    :func:`lyapunov_saturated` while the guidance equals the constant γ* (constant u_H, δ are
    part of the steady state, so no supply term).

    Parameters
    ----------
    x : array_like, shape (12,) or (n, 12)
        States with ``v_H,z = 0``.
    scenario : Scenario
    kind : {"regulation", "saturated"}
    gamma_xy : array_like, shape (2,), optional
        Constant planar guidance of the ``"saturated"`` kind [N].

    Returns
    -------
    float or numpy.ndarray, shape (n,)

    Raises
    ------
    ValueError
        For an unknown ``kind``.

    Examples
    --------
    >>> s = Scenario()
    >>> x = s.initial_state(); x[3] = 0.1  # v_H = 0.1 m/s, robot at rest: −b_H v²
    >>> round(lyapunov_rate_closed_form(x, s), 9)
    -0.3
    """
    xs, single = _states(x)
    B = dissipation_matrix(scenario)
    if kind == "regulation":
        w = np.concatenate([xs[:, V_H], xs[:, V_R]], axis=1)
        supply = xs[:, V_H] @ np.asarray(scenario.human.u_h, float) + xs[:, V_R] @ np.asarray(
            scenario.robot.delta, float
        )
        return _out(-_quad(w, B) + supply, single)
    if kind == "saturated":
        v = saturated_steady_state(scenario, gamma_xy).v_star
        w = np.concatenate([xs[:, V_H] - v, xs[:, V_R] - v], axis=1)
        return _out(-_quad(w, B), single)
    raise ValueError(f"kind must be 'regulation' or 'saturated', got {kind!r}")
