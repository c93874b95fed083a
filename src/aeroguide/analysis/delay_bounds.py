"""Closed-form limits of b_A that the sampled, delayed loop has and the paper's ODE has not.

**Lower limit: the admittance against a delayed stiff cable.** At Theorem ``thm:stability``'s
equilibrium the cable hangs vertically and the human cannot move vertically, so the robot's
vertical motion is the 1-D loop ``M_A z̈ + b_A ż + k_c z(t − τ) = 0`` when the admittance sees
the cable force ``τ`` late (sensor latency, the hold of the control period, tracking lag).
Its characteristic quasi-polynomial ``M_A s² + b_A s + k_c e^{−sτ}`` has a root on the
imaginary axis ``s = iω`` iff ``|M_A ω² − i b_A ω| = k_c`` and ``ωτ = atan(b_A / (M_A ω))``,
i.e. ``M_A² ω⁴ + b_A² ω² = k_c²``. Along that curve ω falls as b_A grows, so ``ωτ`` falls and
``atan(b_A/(M_A ω))`` rises: they cross once, at b_A*, and the roots cross to the left as b_A
increases (at b_A → ∞ the loop is a stable first-order lag). Hence the loop is stable iff
``b_A > b_A*`` (for τ > 0), with b_A* the root of::

    ω(b)τ = atan(b / (M_A ω(b))),   ω(b)² = (√(b⁴ + 4 M_A² k_c²) − b²) / (2 M_A²)

— for small delays ``b_A* ≈ k_c τ`` (:func:`min_b_a_pure_delay`). No finite upper limit comes
from this loop; the paper's ``b_A < 4 b_H`` for Γ_H is a sufficient condition of a different
argument.

**Upper limit: the node's own integrator.** The node advances its admittance reference by one
classical RK4 step per control period T (:mod:`aeroguide.runtime.admittance`) with the force
held; its velocity mode ``v̇ = −(b_A/M_A) v`` is then multiplied per step by the RK4 stability
polynomial ``R(−h) = 1 − h + h²/2 − h³/6 + h⁴/24`` at ``h = T b_A / M_A``, which leaves the unit
disc at ``h = 2.7853`` (:data:`RK4_REAL_LIMIT`): ``b_A < 2.7853 M_A / T``
(:func:`rk4_max_b_a`, 1393 kg/s at 5 kg and 10 ms) however the rest of the loop behaves.

Examples
--------
>>> round(rk4_max_b_a(5.0, 0.01), 1)
1392.6
>>> round(min_b_a_pure_delay(5.0, 500.0, 0.01), 3)  # ≈ k_c τ = 5 kg/s
4.992
"""

from __future__ import annotations

import math

import scipy  # its submodules load on first use: a command that needs none skips ~1 s

__all__ = ["RK4_REAL_LIMIT", "min_b_a_pure_delay", "rk4_max_b_a"]

RK4_REAL_LIMIT = float(
    scipy.optimize.brentq(lambda h: abs(1 - h + h**2 / 2 - h**3 / 6 + h**4 / 24) - 1, 2.0, 3.0)
)
"""Where the classical RK4's stability region meets the negative real axis, ``h ≈ 2.7853``."""


def rk4_max_b_a(m_a: float, period: float) -> float:
    """Largest b_A [kg/s] for which the node's RK4 reference step is stable, ``2.7853 M_A/T``
    (``m_a`` [kg], ``period`` [s]; module notes)."""
    return RK4_REAL_LIMIT * m_a / period


def min_b_a_pure_delay(m_a: float, k: float, tau: float) -> float:
    """Smallest stable b_A [kg/s] of ``M_A z̈ + b_A ż + k z(t − τ) = 0`` (module notes).

    Parameters
    ----------
    m_a : float
        Robot virtual mass M_A [kg].
    k : float
        Stiffness the delayed force loop closes, k_c for the vertical cable [N/m].
    tau : float
        Pure delay τ [s], ≥ 0 (0 gives 0: stable for every b_A > 0).
    """
    if tau < 0 or not all(math.isfinite(v) and v > 0 for v in (m_a, k)):
        raise ValueError(f"need m_a, k > 0 and tau >= 0, got {m_a}, {k}, {tau}")
    if tau == 0:
        return 0.0

    def omega(b):
        return math.sqrt((math.sqrt(b**4 + 4 * m_a**2 * k**2) - b**2) / (2 * m_a**2))

    def gap(b):
        w = omega(b)
        return w * tau - math.atan2(b, m_a * w)

    hi = k * tau * 2.0 + 1e-9
    while gap(hi) > 0:
        hi *= 2.0
    return float(scipy.optimize.brentq(gap, 0.0, hi, xtol=1e-12 * max(1.0, hi)))
