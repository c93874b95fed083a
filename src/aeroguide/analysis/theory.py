"""Closed forms of the paper's theorems: equilibria, saturated steady states, human damping.

Three results of sections PROBLEM FORMULATION AND ANALYSIS and CONTROL, written as functions of
a :class:`~aeroguide.params.Scenario`:

- the regulation equilibrium ``x̄ = [p_H^r, 0, p_R^r, 0]`` (Theorems ``thm:stability`` and
  ``thm:stability:velFeedback``), :func:`regulation_equilibrium`;
- the constant-velocity trajectory under a saturated (constant) guidance input and the cable
  force the human then feels (Theorems ``thm:stability:posCtrlSat`` and
  ``thm:stability:posCtrlSat:Hvel``), :func:`saturated_steady_state`;
- the human damping estimated from a walking speed, ``b_H ≈ ‖γ_xy‖ / v̄_H`` (section
  EXPERIMENTAL VALIDATION, Table ``tab:damping_summary``), :func:`damping_from_speed`.

Ground constraint and general matrices
--------------------------------------
The paper writes the steady velocity as ``v* = (B_A + B_H)^{-1} [γ_x, γ_y, 0]``
(``eqn:equilibria:positionControllerSat:velocity``) and ``v* = B_H^{-1} [γ_x, γ_y, 0]``
(``eqn:equilibria:positionControllerHvelSat:velocity``). Its proof sums the human and robot
balances "under the restriction that the human is constrained to the ground", i.e. with
``v*_z = 0`` and only the planar rows of the human balance (the ground reaction absorbs the
vertical one). Solving exactly that system gives the planar 2×2 blocks::

    Γ  : (B_H,xy + B_A,xy) v*_xy = γ_xy          f_c = γ − B_A v*
    Γ_H:  B_H,xy           v*_xy = γ_xy          f_c = γ

with ``v*_z = 0``. For diagonal matrices this is the paper's formula; for matrices that couple
the planar and vertical axes the paper's 3×3 inverse has a non-zero vertical row and is not an
equilibrium of the ground-constrained model (:func:`saturated_velocity_paper` returns it for
comparison). This module uses the planar blocks.

With constant human force u_H and robot model error δ (``eqn:closedLoopSystemDynPassivity``)
the same balances give ``γ_xy + δ_xy + u_H,xy`` on the right-hand side and ``f_c = γ + δ − B_A
v*`` (Γ) or ``f_c = γ + δ`` (Γ_H); the paper's statements are the nominal case u_H = δ = 0,
the default of every scenario.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from aeroguide.control.guidance import LAW_CODES, LAW_V_H_WEIGHT, robot_reference
from aeroguide.params import G, Scenario

__all__ = [
    "TAB_DAMPING_SUMMARY",
    "DampingRow",
    "SteadyState",
    "damping_from_speed",
    "regulation_equilibrium",
    "saturated_guidance",
    "saturated_steady_state",
    "saturated_velocity_paper",
]

_LABELS = {
    "gamma": (
        "thm:stability:posCtrlSat",
        ("eqn:equilibria:positionControllerSat:velocity", "eqn:cableForce_posCtrlSat"),
    ),
    "gamma_h": (
        "thm:stability:posCtrlSat:Hvel",
        ("eqn:equilibria:positionControllerHvelSat:velocity", "eqn:cableForce_posCtrlHVelSat"),
    ),
}


class DampingRow(NamedTuple):
    """One row of Table ``tab:damping_summary``."""

    v_mean: float
    """Average human walking speed v̄_H [m/s]."""
    b_h: float
    """Human damping b_H ≈ ‖γ_xy‖ / v̄_H [kg/s]."""
    b_a_limit: float
    """Theoretical limit 4 b_H of Theorem ``thm:stability:velFeedback:diagonalDamping`` [kg/s]."""
    b_a_used: float
    """Admittance damping b_A tuned by trial and error for Γ_H in the experiments [kg/s]."""


TAB_DAMPING_SUMMARY: tuple[DampingRow, ...] = (
    DampingRow(0.075, 40.0, 160.0, 180.0),
    DampingRow(0.1, 30.0, 120.0, 100.0),
    DampingRow(0.2, 15.0, 60.0, 60.0),
)
"""Table ``tab:damping_summary`` of the paper (‖γ_xy‖ = 3 N). The slow-walking value b_A = 180
exceeds 4 b_H = 160; the paper explains it by the human stiffening when the system starts to
become unstable, so that b_H is underestimated."""


def regulation_equilibrium(scenario: Scenario, goal: ArrayLike | None = None) -> np.ndarray:
    """Zero-velocity equilibrium ``x̄ = [p_H^r, 0, p_R^r, 0]`` of the regulation problem.

    Theorem ``thm:stability`` (law Γ, ``eqn:controller``) and Theorem
    ``thm:stability:velFeedback`` (law Γ_H, ``eqn:controllerVelFeedback``): the human stands at
    the goal and the robot hovers straight above it at the height where the taut cable holds
    ``f_c^r = f_z z_W`` (``eqn:regulation:pRRef``). It is the same point for both laws; its
    stability conditions are in :mod:`aeroguide.analysis.stability`. It is an equilibrium of
    the nominal system (u_H = δ = 0).

    Parameters
    ----------
    scenario : Scenario
    goal : array_like, shape (3,), optional
        Human goal p_H^r [m] on the ground (z = 0); default ``scenario.reference.p_h``.

    Returns
    -------
    numpy.ndarray, shape (12,)
        State ``[p_H, v_H, p_R, v_R]`` (:mod:`aeroguide.state`) [m, m/s].

    Raises
    ------
    ValueError
        If the goal is not a finite 3-vector on the ground.

    Examples
    --------
    >>> x = regulation_equilibrium(Scenario(), goal=[2.0, 1.0, 0.0])
    >>> x.reshape(4, 3).tolist()
    [[2.0, 1.0, 0.0], [0.0, 0.0, 0.0], [2.0, 1.0, 1.51], [0.0, 0.0, 0.0]]
    """
    g = _goal(scenario, goal)
    return np.concatenate([g, np.zeros(3), robot_reference(g, scenario), np.zeros(3)])


def saturated_guidance(scenario: Scenario, gamma_xy: ArrayLike | None = None) -> np.ndarray:
    """Constant saturated guidance ``γ = [γ_x, γ_y, f_z]`` [N] of the far-from-goal case.

    Far from the goal the planar error of Γ is saturated (``eqn:controller``): ``γ_xy`` has norm
    ``gamma_max`` and points from the robot towards the goal. By default its direction is taken
    from the initial human position to the final goal ``reference.p_h`` (the robot starts
    above the human, and along a straight walk towards a far goal the direction does not
    change). The vertical part is the force reference ``f_z`` (``eqn:regulation:cableForceRef``).

    Parameters
    ----------
    scenario : Scenario
    gamma_xy : array_like, shape (2,), optional
        Explicit planar guidance [N], used as given (any norm): the theorems hold for any
        constant input.

    Returns
    -------
    numpy.ndarray, shape (3,)

    Raises
    ------
    ValueError
        If ``gamma_xy`` is not a finite 2-vector, or if the default direction is undefined
        (initial human position equal to the goal in the plane).

    Examples
    --------
    >>> s = Scenario().with_updates({"reference.p_h": [0.0, 20.0, 0.0]})
    >>> saturated_guidance(s).tolist()
    [0.0, 3.0, 5.0]
    """
    if gamma_xy is None:
        d = np.asarray(scenario.reference.p_h[:2], float) - np.asarray(
            scenario.initial.p_h[:2], float
        )
        n = float(np.hypot(*d))
        if n == 0.0:
            raise ValueError(
                f"reference.p_h = {list(scenario.reference.p_h)} equals initial.p_h in the "
                "plane: the default direction of the saturated guidance is undefined; pass "
                "gamma_xy explicitly"
            )
        g_xy = scenario.controller.gamma_max * d / n
    else:
        g_xy = np.asarray(gamma_xy, dtype=float)
        if g_xy.shape != (2,) or not np.all(np.isfinite(g_xy)):
            raise ValueError(f"gamma_xy must be a finite planar vector of shape (2,), got {g_xy!r}")
    return np.array([g_xy[0], g_xy[1], scenario.controller.f_z])


@dataclass(frozen=True, eq=False)
class SteadyState:
    """Constant-velocity trajectory under a constant saturated guidance input.

    Attributes
    ----------
    law : str
        ``"gamma"`` (Γ) or ``"gamma_h"`` (Γ_H).
    theorem : str
        Label of the theorem it comes from.
    equations : tuple of str
        Labels of the velocity and cable-force equations.
    gamma : numpy.ndarray, shape (3,)
        Constant guidance γ = [γ_x, γ_y, f_z] [N] (:func:`saturated_guidance`).
    v_star : numpy.ndarray, shape (3,)
        Common velocity of human and robot v* [m/s], with ``v*_z = 0``.
    f_c : numpy.ndarray, shape (3,)
        Cable force on the human f_c [N].
    cable_vector : numpy.ndarray, shape (3,)
        Relative position ``l_c = p_R − p_H`` [m], along f_c.
    cable_length : float
        ``‖l_c‖ = l̄_c + ‖f_c‖ / k_c`` [m].
    tension : float
        ``‖f_c‖`` [N].
    human_speed : float
        ``‖v*_xy‖`` [m/s].
    felt_force_planar : float
        ``‖f_c,xy‖``, the planar force the human feels [N].
    force_error : float
        ``‖γ_xy − f_c,xy‖`` [N]: ``‖B_A,xy v*_xy‖`` under Γ, zero under Γ_H (nominal).
    ground_reaction : float
        Vertical ground reaction ``m_H g − f_c,z − u_H,z + (B_H v*)_z`` [N]; must be positive
        for the human to stay on the ground.
    """

    law: str
    theorem: str
    equations: tuple[str, ...]
    gamma: np.ndarray
    v_star: np.ndarray
    f_c: np.ndarray
    cable_vector: np.ndarray
    cable_length: float
    tension: float
    human_speed: float
    felt_force_planar: float
    force_error: float
    ground_reaction: float

    def state(self, p_h: ArrayLike = (0.0, 0.0, 0.0)) -> np.ndarray:
        """A state on the trajectory with the human at ``p_h`` [m], shape (12,).

        Examples
        --------
        >>> ss = saturated_steady_state(Scenario().with_updates({"controller.law": "gamma_h"}))
        >>> ss.state()[3:6].tolist()
        [0.1, 0.0, 0.0]
        """
        p = np.asarray(p_h, dtype=float).reshape(3)
        return np.concatenate([p, self.v_star, p + self.cable_vector, self.v_star])


def v_h_weight(scenario: Scenario) -> float:
    """The weight w of the scenario's law in the family ``u_A = Γ + w B_A v_H``
    (:data:`aeroguide.control.guidance.LAW_V_H_WEIGHT`): 0 for Γ, 1 for Γ_H.

    >>> v_h_weight(Scenario()), v_h_weight(Scenario().with_updates({"controller.law": "gamma_h"}))
    (0.0, 1.0)
    """
    return LAW_V_H_WEIGHT[LAW_CODES[scenario.controller.law]]


def saturated_steady_state(scenario: Scenario, gamma_xy: ArrayLike | None = None) -> SteadyState:
    """Steady state of Theorem ``thm:stability:posCtrlSat`` (Γ) or ``...:Hvel`` (Γ_H).

    Under a constant saturated guidance γ (:func:`saturated_guidance`) human and robot move
    with a common velocity v*, solved on the ground plane (see the module notes)::

        Γ  : (B_H,xy + B_A,xy) v*_xy = γ_xy + δ_xy + u_H,xy,   f_c = γ + δ − B_A v*
        Γ_H:  B_H,xy           v*_xy = γ_xy + δ_xy + u_H,xy,   f_c = γ + δ

    (``eqn:equilibria:positionControllerSat:velocity`` with ``eqn:cableForce_posCtrlSat``;
    ``eqn:equilibria:positionControllerHvelSat:velocity`` with
    ``eqn:cableForce_posCtrlHVelSat``; nominally u_H = δ = 0). The taut cable then points
    along f_c with length ``l̄_c + ‖f_c‖ / k_c`` (``eqn:cableForce``).

    Under Γ the human feels less than the desired force, ``f_c,xy = γ_xy − B_A,xy v*_xy``, and
    the shortfall grows with the walking speed; under Γ_H it feels exactly γ.

    Parameters
    ----------
    scenario : Scenario
        Law, dampings B_H and B_A (any SPD matrices), cable and ``controller.f_z``.
    gamma_xy : array_like, shape (2,), optional
        Explicit planar guidance [N]; default of norm ``gamma_max`` towards the goal.

    Returns
    -------
    SteadyState

    Raises
    ------
    ValueError
        For an invalid ``gamma_xy`` or a zero steady cable force (no taut cable exists).

    Examples
    --------
    Paper defaults (b_H = 30, b_A = 13 kg/s, ‖γ_xy‖ = 3 N):

    >>> ss = saturated_steady_state(Scenario())
    >>> round(ss.human_speed, 5), round(ss.felt_force_planar, 4), round(ss.force_error, 4)
    (0.06977, 2.093, 0.907)
    >>> ss = saturated_steady_state(Scenario().with_updates({"controller.law": "gamma_h"}))
    >>> round(ss.human_speed, 5), round(ss.felt_force_planar, 4), round(ss.force_error, 4)
    (0.1, 3.0, 0.0)
    """
    c = 1.0 - v_h_weight(scenario)  # the share of B_A v* the law does not compensate
    gamma = saturated_guidance(scenario, gamma_xy)
    B_H, B_A = scenario.human.B_H, scenario.robot.B_A
    u_h = np.asarray(scenario.human.u_h, dtype=float)
    delta = np.asarray(scenario.robot.delta, dtype=float)
    a = B_H[:2, :2] + c * B_A[:2, :2]
    v = np.zeros(3)
    v[:2] = np.linalg.solve(a, gamma[:2] + delta[:2] + u_h[:2])
    f_c = gamma + delta - c * (B_A @ v)
    tension = float(np.linalg.norm(f_c))
    if tension == 0.0:
        raise ValueError(
            f"the steady cable force is zero (gamma = {gamma.tolist()}, robot.delta = "
            f"{delta.tolist()}): no taut-cable steady state exists"
        )
    length = scenario.cable.l_c + tension / scenario.cable.k_c
    ground = scenario.human.m_h * G - f_c[2] - u_h[2] + float((B_H @ v)[2])
    theorem, equations = _LABELS.get(  # a law of the family the paper does not treat
        scenario.controller.law, ("(Γ + w B_A v_H, not in the paper)", ("", ""))
    )
    arrays = [gamma, v, f_c, f_c * (length / tension)]
    for arr in arrays:
        arr.flags.writeable = False
    return SteadyState(
        law=scenario.controller.law,
        theorem=theorem,
        equations=equations,
        gamma=arrays[0],
        v_star=arrays[1],
        f_c=arrays[2],
        cable_vector=arrays[3],
        cable_length=float(length),
        tension=tension,
        human_speed=float(np.hypot(v[0], v[1])),
        felt_force_planar=float(np.hypot(f_c[0], f_c[1])),
        force_error=float(np.hypot(gamma[0] - f_c[0], gamma[1] - f_c[1])),
        ground_reaction=float(ground),
    )


def saturated_velocity_paper(scenario: Scenario, gamma_xy: ArrayLike | None = None) -> np.ndarray:
    """The paper's literal 3×3 formula for v* [m/s], shape (3,), for comparison only.

    ``(B_A + B_H)^{-1} [γ_x, γ_y, 0]`` (``eqn:equilibria:positionControllerSat:velocity``) or
    ``B_H^{-1} [γ_x, γ_y, 0]`` (``eqn:equilibria:positionControllerHvelSat:velocity``). It
    equals :attr:`SteadyState.v_star` when the matrices do not couple the planar and vertical
    axes (e.g. diagonal); otherwise it has a vertical component that the ground forbids.

    Examples
    --------
    >>> s = Scenario().with_updates({"human.b_h": [[30, 0, 6], [0, 30, 0], [6, 0, 30]],
    ...                              "controller.law": "gamma_h"})
    >>> saturated_velocity_paper(s).round(4).tolist(), saturated_steady_state(s).v_star.tolist()
    ([0.1042, 0.0, -0.0208], [0.1, 0.0, 0.0])
    """
    gamma = saturated_guidance(scenario, gamma_xy)
    B = scenario.human.B_H + (1.0 - v_h_weight(scenario)) * scenario.robot.B_A
    return np.linalg.solve(B, np.array([gamma[0], gamma[1], 0.0]))


def damping_from_speed(gamma_xy_norm: ArrayLike, v_mean: ArrayLike) -> np.ndarray | float:
    """Human damping from the average walking speed, ``b_H ≈ ‖γ_xy‖ / v̄_H`` [kg/s].

    Section EXPERIMENTAL VALIDATION: the steady planar balance of ``eqn:humanModel`` with the
    felt force equal to the desired one (Γ_H, ``eqn:cableForce_posCtrlHVelSat``), as used for
    Table ``tab:damping_summary`` (:data:`TAB_DAMPING_SUMMARY`).

    Parameters
    ----------
    gamma_xy_norm : float or array_like
        Planar guidance force ‖γ_xy‖ [N], > 0.
    v_mean : float or array_like
        Average human speed v̄_H [m/s], > 0.

    Returns
    -------
    float or numpy.ndarray
        Broadcast shape of the inputs.

    Raises
    ------
    ValueError
        If an input is not finite and positive.

    Examples
    --------
    >>> damping_from_speed(3.0, [0.075, 0.1, 0.2]).round(9).tolist()
    [40.0, 30.0, 15.0]
    """
    g = np.asarray(gamma_xy_norm, dtype=float)
    v = np.asarray(v_mean, dtype=float)
    for name, a in (("gamma_xy_norm", g), ("v_mean", v)):
        if not np.all(np.isfinite(a) & (a > 0)):
            raise ValueError(f"{name} must be finite and > 0, got {a.tolist()}")
    b = g / v
    return float(b) if b.ndim == 0 else b


def _goal(scenario: Scenario, goal: ArrayLike | None) -> np.ndarray:
    g = np.array(scenario.reference.p_h if goal is None else goal, dtype=float)
    if g.shape != (3,) or not np.all(np.isfinite(g)):
        raise ValueError(f"goal must be a finite 3-vector [m], got {g!r}")
    if g[2] != 0.0:
        raise ValueError(
            f"goal must lie on the ground, z_W·p_H^r = 0 (Theorem thm:stability), got z = {g[2]}"
        )
    return g
