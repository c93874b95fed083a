"""Sufficient stability conditions of the paper's theorems, checked on a scenario.

=========================================== ================================================
condition                                   theorem
=========================================== ================================================
``0 < f_z < m_H g``                         ``thm:stability`` (taut cable, human on ground)
``k_H > 0``                                 ``thm:stability``
``B_H ≻ 0``, ``B_A ≻ 0``, ``M_A ≻ 0``       ``eqn:humanModel``, ``eqn:admittance``
``B_H − B_A/4 ≻ 0`` (Γ_H only)              ``thm:stability:velFeedback``,
                                            ``thm:stability:posCtrlSat:Hvel``
``0 < b_A < 4 b_H`` (Γ_H, diagonal)         ``thm:stability:velFeedback:diagonalDamping``
=========================================== ================================================

Ground constraint
-----------------
Under Γ_H the Lyapunov rate is ``−[v_H; v_R]ᵀ B [v_H; v_R]`` with
``B = [[B_H, −B_A/2], [−B_A/2, B_A]]`` (``eqn:dampingLyapunov:schurComplement``). The human is
on the ground, ``v_H,z = 0``, so only the rows and columns of B with planar human velocity
matter; their Schur complement is ``B_H,xy − B_A,xy / 4`` (the 2×2 planar blocks). That planar
condition is the one :func:`is_stable` requires. The paper's 3×3 condition implies it and is
reported too (``required=False``): the vertical row of B_H never enters the ground-constrained
dynamics, so the 3×3 test can fail for a stable system (e.g. a small vertical human damping).
For diagonal dampings the per-axis test ``b_A,i < 4 b_H,i`` over x and y is equivalent to the
planar condition.

Examples
--------
>>> from aeroguide.params import Scenario
>>> s = Scenario().with_updates({"controller.law": "gamma_h", "robot.b_a": 150.0})
>>> is_stable(s)
False
>>> print(unstable_reasons(s)[0])  # doctest: +ELLIPSIS
B_H,xy − B_A,xy/4 ≻ 0 fails: min eigenvalue of B_H,xy − B_A,xy/4 [kg/s] = -7.5 (thm:...
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aeroguide.analysis.theory import v_h_weight
from aeroguide.params import G, Scenario

__all__ = [
    "Condition",
    "gamma_h_damping_limit",
    "is_stable",
    "stability_conditions",
    "unstable_reasons",
]

_VEL_FEEDBACK = "thm:stability:velFeedback, thm:stability:posCtrlSat:Hvel"


@dataclass(frozen=True)
class Condition:
    """One hypothesis of a stability theorem, evaluated on a scenario.

    Attributes
    ----------
    name : str
        Short name, e.g. ``"B_H,xy − B_A,xy/4 ≻ 0"``.
    theorem : str
        Label(s) of the theorem(s) that need it.
    expression : str
        What ``value`` is.
    value : float
        The margin: positive if and only if the condition holds (unit in ``expression``).
    holds : bool
    required : bool
        Whether :func:`is_stable` requires it (``False`` for conservative or informational
        variants).
    note : str
    """

    name: str
    theorem: str
    expression: str
    value: float
    holds: bool
    required: bool = True
    note: str = ""

    def describe(self) -> str:
        """One line for a report or a CLI.

        Examples
        --------
        >>> Condition("k_H > 0", "thm:stability", "k_H [N/m]", 1.5, True).describe()
        'k_H > 0 holds: k_H [N/m] = 1.5 (thm:stability)'
        """
        verdict = "holds" if self.holds else "fails"
        return f"{self.name} {verdict}: {self.expression} = {self.value:.6g} ({self.theorem})"


def _min_eig(m: np.ndarray) -> float:
    return float(np.linalg.eigvalsh(0.5 * (m + m.T)).min())


def _is_diagonal(m: np.ndarray) -> bool:
    return bool(np.all(m == np.diag(np.diag(m))))


def stability_conditions(scenario: Scenario) -> list[Condition]:
    """The sufficient conditions of the theorems that apply to the scenario's law.

    For law Γ: Theorem ``thm:stability`` (regulation) and ``thm:stability:posCtrlSat``
    (saturated input) need only ``0 < f_z < m_H g``, ``k_H > 0`` and SPD matrices. Law Γ_H adds
    ``B_H − B_A/4 ≻ 0`` (``thm:stability:velFeedback``, ``thm:stability:posCtrlSat:Hvel``),
    checked on the planar blocks (required) and, as in the paper, in 3×3 (informational); for
    diagonal dampings also as ``0 < b_A < 4 b_H`` (``thm:stability:velFeedback:diagonalDamping``).
    An informational entry flags non-zero u_H or δ: the theorems are stated for the nominal
    system, and with them the closed loop is passive (``thm:passivity:regulation``) but the
    equilibrium moves.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    list of Condition

    Examples
    --------
    >>> from aeroguide.params import Scenario
    >>> [c.name for c in stability_conditions(Scenario())]  # doctest: +NORMALIZE_WHITESPACE
    ['0 < f_z < m_H g', 'k_H > 0', 'B_H ≻ 0', 'B_A ≻ 0', 'M_A ≻ 0', 'u_H = δ = 0']
    """
    c, h, r = scenario.controller, scenario.human, scenario.robot
    B_H, B_A, M_A = h.B_H, r.B_A, r.M_A
    lift = h.m_h * G
    margin_fz = min(c.f_z, lift - c.f_z)
    conds = [
        Condition(
            "0 < f_z < m_H g",
            "thm:stability",
            f"min(f_z, m_H g − f_z) [N] with m_H g = {lift:.6g} N",
            margin_fz,
            margin_fz > 0,
            note="f_z > 0 keeps the cable taut at the goal; f_z < m_H g keeps the human on "
            "the ground",
        ),
        Condition("k_H > 0", "thm:stability", "k_H [N/m]", c.k_h, c.k_h > 0),
    ]
    for name, label, m in (
        ("B_H", "eqn:humanModel", B_H),
        ("B_A", "eqn:admittance", B_A),
        ("M_A", "eqn:admittance", M_A),
    ):
        sym = bool(np.allclose(m, m.T))
        lam = _min_eig(m)
        unit = "kg" if name == "M_A" else "kg/s"
        conds.append(
            Condition(
                f"{name} ≻ 0",
                label,
                f"min eigenvalue of {name} [{unit}]",
                lam,
                sym and lam > 0,
                note="" if sym else f"{name} is not symmetric",
            )
        )
    w = v_h_weight(scenario)
    if w not in (0.0, 1.0):  # a law of the family Γ + w B_A v_H that the paper does not treat
        lam_w = _min_eig(B_H[:2, :2] - 0.25 * w * w * B_A[:2, :2])
        conds.append(
            Condition(
                f"B_H,xy − w² B_A,xy/4 ≻ 0 (w = {w:g})",
                _VEL_FEEDBACK,
                "min eigenvalue of B_H,xy − w² B_A,xy/4 [kg/s]",
                lam_w,
                lam_w > 0,
                required=False,
                note="not in the paper: its Lyapunov argument with the cross term scaled by w "
                "(aeroguide.analysis.lyapunov.dissipation_matrix); no theorem certifies it",
            )
        )
    if w == 1.0:
        lam_xy = _min_eig(B_H[:2, :2] - 0.25 * B_A[:2, :2])
        conds.append(
            Condition(
                "B_H,xy − B_A,xy/4 ≻ 0",
                _VEL_FEEDBACK,
                "min eigenvalue of B_H,xy − B_A,xy/4 [kg/s]",
                lam_xy,
                lam_xy > 0,
                note="planar blocks: with the human on the ground (v_H,z = 0) this is the "
                "Schur complement of the Lyapunov damping matrix B that matters",
            )
        )
        lam3 = _min_eig(B_H - 0.25 * B_A)
        conds.append(
            Condition(
                "B_H − B_A/4 ≻ 0",
                _VEL_FEEDBACK,
                "min eigenvalue of B_H − B_A/4 [kg/s]",
                lam3,
                lam3 > 0,
                required=False,
                note="the paper's 3×3 form; implies the planar one, conservative on the ground",
            )
        )
        if _is_diagonal(B_H) and _is_diagonal(B_A):
            b_h, b_a = np.diag(B_H)[:2], np.diag(B_A)[:2]
            margin = float(min(np.min(4.0 * b_h - b_a), np.min(b_a)))
            conds.append(
                Condition(
                    "0 < b_A < 4 b_H",
                    "thm:stability:velFeedback:diagonalDamping",
                    "min over x, y of min(b_A, 4 b_H − b_A) [kg/s]",
                    margin,
                    margin > 0,
                    note=f"b_H = {b_h.tolist()}, b_A = {b_a.tolist()} kg/s (x, y)",
                )
            )
    dist = float(max(np.abs(h.u_h).max(), np.abs(r.delta).max()))
    conds.append(
        Condition(
            "u_H = δ = 0",
            "ssec:robustness",
            "−max|u_H, δ| [N]",
            -dist,
            dist == 0.0,
            required=False,
            note="nominal system of the theorems; otherwise passivity "
            "(thm:passivity:regulation) and shifted equilibria",
        )
    )
    return conds


def is_stable(scenario: Scenario) -> bool:
    """Whether every required sufficient condition holds (:func:`stability_conditions`).

    Examples
    --------
    >>> from aeroguide.params import Scenario
    >>> is_stable(Scenario()), is_stable(Scenario().with_updates({"controller.law": "gamma_h"}))
    (True, True)
    """
    return all(c.holds for c in stability_conditions(scenario) if c.required)


def unstable_reasons(scenario: Scenario) -> list[str]:
    """Human-readable lines, one per failing required condition (empty if stable).

    Examples
    --------
    >>> from aeroguide.params import Scenario
    >>> unstable_reasons(Scenario())
    []
    """
    return [
        c.describe() + (f"; {c.note}" if c.note else "")
        for c in stability_conditions(scenario)
        if c.required and not c.holds
    ]


def gamma_h_damping_limit(scenario: Scenario) -> float:
    """Largest isotropic ``b_A`` [kg/s] with ``B_H,xy − b_A I/4 ≻ 0``: ``4 λ_min(B_H,xy)``.

    The theoretical limit column ``4 b_H`` of Table ``tab:damping_summary`` (Theorem
    ``thm:stability:velFeedback:diagonalDamping``); Γ_H is certified for ``b_A`` below it.

    Examples
    --------
    >>> from aeroguide.params import Scenario
    >>> gamma_h_damping_limit(Scenario().with_updates({"human.b_h": 15.0}))
    60.0
    """
    return 4.0 * _min_eig(scenario.human.B_H[:2, :2])
