"""How long the approach to the saturated steady state takes: a first estimate of the time to
settle (Theorems ``thm:stability:posCtrlSat`` and ``thm:stability:posCtrlSat:Hvel``).

Derivation (quasi-static, stiff cable)
--------------------------------------
Far from the goal γ is constant (:func:`~aeroguide.analysis.theory.saturated_guidance`). Write
``r = p_R − p_H`` for the cable vector in the vertical plane of the motion, with length
``L = ‖r‖`` and unit vector ``n = r / L``. The taut cable (``eqn:cableForce``) pulls the human
with ``f_c = k_c (L − l̄_c) n``, whose Jacobian is::

    ∂f_c/∂r = k_c n nᵀ + (‖f_c‖ / L) (I − n nᵀ)

— stiff along the cable, soft (``‖f_c‖/L`` ≈ 3.9 N/m at the defaults) across it: the cable
*angle* is the slow coordinate. Neglect the inertias (``M_A/B_A`` and ``m_H/B_H`` small
against the result; under Γ only the robot's, below): the robot moves with
``v_R = B_A⁻¹ (u_A − f_c)`` (``eqn:admittance``), the human with ``v_H,xy = B_H⁻¹ f_c,xy``
(``eqn:humanModel``). Then ``ṙ = v_R − v_H`` is

- under Γ_H (``u_A = γ + B_A v_H``): ``ṙ = B_A⁻¹ (γ − f_c)``, the human cancels. Across the
  cable the linearised rate is ``‖f_c‖ / (b_A L)``, hence::

      τ_H = b_A L / ‖f_c‖                       (Γ_H, f_c = γ at the steady state)

  With ``b_A = 100 kg/s``, ``L ≈ 1.51 m``, ``‖f_c‖ = ‖(3, 0, 5)‖ N``: τ_H ≈ 26 s — the
  "time constant proportional to b_A" of the issue;
- under Γ (``u_A = γ``) the human does not cancel, and its inertia is not negligible
  (``m_H/b_H`` ≈ 1.75 s against τ of a few seconds). Keep it, neglect only the robot's
  (``M_A/B_A``) and stretch the cable not at all: with the cable angle φ from the vertical,
  ``n = (sin φ, cos φ)``, the robot moving with ``v_R = B_A⁻¹ (γ − f_c)``, the length
  constraint ``nᵀ(δv_R − δv_H e_d) = 0`` gives ``δT = −b_A sin φ δv_H``, and the angle and the
  human speed obey::

      L δφ̇     = −(T / b_A) δφ − cos φ δv_H
      m_H δv̇_H =  T cos φ δφ − (b_H + b_A sin²φ) δv_H

  (T = ‖f_c‖). The slow root of ``s² − tr s + det`` with ``tr = −T/(b_A L) − (b_H + b_A
  sin²φ)/m_H`` and ``det = T (b_H + b_A)/(b_A L m_H)`` gives τ = −1/Re(s); for ``m_H → 0``
  it is the quasi-static::

      τ = (b_A L / ‖f_c‖) · (b_H + b_A sin²φ) / (b_H + b_A)     (Γ, m_H → 0)

  (the human walking along shortens it). Against the exact eigenvalues of the whole loop
  (:mod:`aeroguide.analysis.linear_loop`) the root is within 5 % for b_A ≥ 60 kg/s at b_H =
  20–80 kg/s (tested; 1–6 % at 13 kg/s; the quasi-static form was 20–30 % long there);
  below, the robot's inertia matters. The mode is complex (an oscillation of the felt
  force) when ``tr² < 4 det``: at low b_H, e.g. b_H = 20 kg/s, b_A ≥ 13 kg/s.

:func:`settling_estimate` returns this closed form (:attr:`Settling.tau_quasi_static`) and the
slowest mode of the same plane linearised *with* the inertias M_A and m_H and the finite k_c
(:attr:`Settling.tau`, 5 states: the cable vector, the human speed and the robot velocity),
which differs from the closed form where ``m_H/B_H`` is not small against it (Γ at low b_A).
The felt force approaches its steady value like ``e^{−t/τ}``, so from an initial felt force
``f₀`` it is within a fraction ε of the steady ``f*`` after about::

    t_ε ≈ τ ln(|f₀ − f*| / (ε f*))

(e.g. ``3 τ`` from rest, ε = 5 %: 46 s at b_A = 60, b_H = 40 kg/s under Γ_H, as measured).
The inclination is nonlinear (the rate across the cable is ``‖γ‖ sin(φ* − φ)`` rather than its
linearisation), and the fast modes add a short delay; the estimate is good to some 10 %
(tests/analysis/test_settling.py compares it with simulations). Non-scalar gains enter through
their values along the direction of motion and the vertical (cross-couplings are ignored).

Examples
--------
>>> from aeroguide import Scenario
>>> s = Scenario().with_updates({"controller.law": "gamma_h", "robot.b_a": 100.0})
>>> est = settling_estimate(s)
>>> round(est.tau_quasi_static, 1), round(est.tau, 1), round(est.time_to_within(0.05), 0)
(25.9, 26.0, 78.0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aeroguide.analysis.theory import v_h_weight
from aeroguide.model.cable import cable_force
from aeroguide.params import Scenario

__all__ = ["Settling", "settling_estimate"]


@dataclass(frozen=True)
class Settling:
    """Time scale of the approach to the saturated steady state.

    Attributes
    ----------
    tau : float
        Time constant of the slowest mode of the linearised loop (with inertias) [s].
    tau_quasi_static : float
        The closed form of the module notes (stiff cable, robot inertia neglected; under Γ_H
        the human's too) [s].
    felt_force_initial : float
        ‖f_c,xy‖ at the scenario's initial state [N].
    felt_force_steady : float
        ‖f_c,xy‖ at the steady state (``eqn:cableForce_posCtrlSat`` or
        ``eqn:cableForce_posCtrlHVelSat``) [N].
    """

    tau: float
    tau_quasi_static: float
    felt_force_initial: float
    felt_force_steady: float

    def time_to_within(self, rel: float) -> float:
        """Estimated time [s] from the initial state until the felt force stays within the
        fraction ``rel`` (> 0) of its steady value, ``τ ln(|f₀ − f*| / (rel f*))`` (0 if it
        already is)."""
        if not rel > 0:
            raise ValueError(f"rel must be > 0, got {rel}")
        gap = abs(self.felt_force_initial - self.felt_force_steady)
        tol = rel * self.felt_force_steady
        return 0.0 if gap <= tol else self.tau * math.log(gap / tol)


def _along(m: np.ndarray, d: np.ndarray) -> float:
    return float(d @ m @ d)


def settling_estimate(scenario: Scenario) -> Settling:
    """First estimate of the time to settle of a scenario (see the module notes).

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    Settling

    Raises
    ------
    ValueError
        When no saturated steady state exists
        (:func:`~aeroguide.analysis.theory.saturated_steady_state`).
    """
    from aeroguide.analysis.theory import saturated_steady_state

    ss = saturated_steady_state(scenario)
    f_xy, f_z = ss.felt_force_planar, float(ss.f_c[2])
    d3 = np.zeros(3)
    if f_xy > 0:
        d3[:2] = ss.f_c[:2] / f_xy
    else:
        d3[:2] = ss.gamma[:2] / max(float(np.hypot(*ss.gamma[:2])), 1e-300)
    z3 = np.array([0.0, 0.0, 1.0])
    b_h, m_h = _along(scenario.human.B_H, d3), scenario.human.m_h
    b_d, b_z = _along(scenario.robot.B_A, d3), _along(scenario.robot.B_A, z3)
    m_d, m_z = _along(scenario.robot.M_A, d3), _along(scenario.robot.M_A, z3)
    big_l, ten = ss.cable_length, ss.tension
    n = np.array([f_xy, f_z]) / ten
    jac = scenario.cable.k_c * np.outer(n, n) + (ten / big_l) * (np.eye(2) - np.outer(n, n))
    w = v_h_weight(scenario)
    if w not in (0.0, 1.0):
        raise ValueError(
            f"controller.law = {scenario.controller.law!r}: the closed-form settling time "
            "covers Γ and Γ_H only (aeroguide.analysis.settling)"
        )
    gamma_h = w == 1.0
    # Closed form (module notes), stiff-cable limit, robot inertia neglected.
    sin2 = (f_xy / ten) ** 2
    tau_qs = b_d * big_l / ten
    if not gamma_h:
        tr = -ten / (b_d * big_l) - (b_h + b_d * sin2) / m_h
        det = ten * (b_h + b_d) / (b_d * big_l * m_h)
        tau_qs = -2.0 / (tr + np.sqrt(complex(tr * tr - 4.0 * det))).real
    # Linearised plane with inertias: x = (r_d, r_z, v_H, v_Rd, v_Rz).
    a = np.zeros((5, 5))
    a[0, 3], a[0, 2], a[1, 4] = 1.0, -1.0, 1.0
    a[2, 0:2], a[2, 2] = jac[0] / m_h, -b_h / m_h
    a[3, 0:2], a[3, 3] = -jac[0] / m_d, -b_d / m_d
    a[3, 2] = b_d / m_d if gamma_h else 0.0
    a[4, 0:2], a[4, 4] = -jac[1] / m_z, -b_z / m_z
    rate = float(np.min(-np.linalg.eigvals(a).real))
    x0 = scenario.initial_state()
    f0, _ = cable_force(x0, scenario.cable)
    return Settling(
        tau=1.0 / rate if rate > 0 else math.inf,
        tau_quasi_static=float(tau_qs),
        felt_force_initial=float(np.hypot(f0[0], f0[1])),
        felt_force_steady=f_xy,
    )
