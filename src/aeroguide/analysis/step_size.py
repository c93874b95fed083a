"""Step-size sanity: is ``sim.dt`` (and the control period) fine enough for the scenario?

A fixed-step Runge–Kutta method applied to ``ẋ = λ x`` multiplies the state by ``R(λ h)``
per step, with the stability polynomial of the method::

    euler: R(z) = 1 + z
    rk2:   R(z) = 1 + z + z²/2                  (explicit midpoint)
    rk4:   R(z) = 1 + z + z²/2 + z³/6 + z⁴/24

A damped mode (Re λ < 0) is reproduced only while ``|R(λ h)| ≤ 1``; beyond the boundary of
that stability region the step amplifies it, and the simulation turns into garbage (growth,
or a cable that goes slack and taut every step). This module finds the fastest modes of a
scenario and checks them against the region of ``sim.method``.

Linearisation
-------------
The loop (plant, cable taut, law; ideal model) is linearised analytically
(:mod:`aeroguide.analysis.linearisation`) about two points: the initial state, and the
saturated constant-velocity trajectory of Theorems ``thm:stability:posCtrlSat`` /
``thm:stability:posCtrlSat:Hvel`` with the human at its initial position (in the co-moving
frame the plant is the same at every point of that trajectory; velocities enter linearly).
The tests check the Jacobian against a numerical one of the package's compiled ``rhs`` and
``guidance``, and its cable mode against ``ω = sqrt(k_c (1/m_H + 1/M_A))``.

Rules (safety factor :data:`SAFETY` = 0.5)
------------------------------------------
1. **Integrator.** For every eigenvalue λ with Re λ < 0 of the matrices the integrator
   sees — the closed loop ``A + B K`` and, under ``control_mode = "zoh"``, also the plant
   ``A`` with the input held — let ``h*(λ)`` be the step at which ``λ h`` leaves the
   stability region along its ray. Required: ``dt ≤ SAFETY · min h*(λ)``, i.e. the fastest
   mode is still inside the region at twice the step. Modes with Re λ ≥ 0 (marginal
   translation modes, or an unstable loop, which :mod:`~aeroguide.analysis.stability` is
   about) set no limit.
2. **Control period** (``"zoh"`` with ``control_dt > dt``). The law is sampled every
   ``T = sim.control_dt`` and held; the exact discrete-time map of the linearised loop over
   one period is ``M(T) = Φ + Γ K`` with ``Φ = e^{A T}``, ``Γ = ∫₀ᵀ e^{A s} ds B``.
   Required: ``ρ(M(T/SAFETY)) ≤ max(1, e^{α T/SAFETY}) + 1e-8`` with α the largest real part
   of the continuous closed loop, i.e. holding the law over twice the period does not
   destabilise what the continuous law keeps stable. The exact map is not computed when the
   law's output, held, would have moved through the loop by less than :data:`ZOH_SCREEN` of
   itself within the period: ``ε(T) = Σ_{j=1..4} ‖K A^j B‖∞ T^{j+1}/(j+1)! ≤ ZOH_SCREEN``
   (``K B = 0``: the law reads no robot velocity). With ``control_dt = dt`` the hold is part
   of the one-step map and rule 1's closed-loop eigenvalues cover it (checked over a grid
   in the tests).
3. **Realistic loop** (:func:`aeroguide.sim.simulate_realistic`): the vehicle's tracking
   model adds the modes of ``s² + k_v s + k_v k_p`` per axis to rule 1. The velocity
   estimators are exact discrete-time filters at the handle-sensor rate (stable at any
   step); they do not depend on ``sim.dt``.

Vectorised for sweeps (:func:`coarse_step_reasons_many`): a member passes rule 1 without an
eigenvalue computation when ``dt · ν ≤ SAFETY · r_min``, with ν the ∞-norm of the Jacobian
after a diagonal scaling of the positions (a bound on every |λ|) and r_min the smallest
radius of the stability region over the left half-plane (2.51 for RK4; zero for Euler and
RK2, whose regions touch the imaginary axis only at 0, so they always get the eigenvalues).

Examples
--------
>>> from aeroguide.params import Scenario
>>> chk = step_size_check(Scenario())
>>> chk.ok, round(chk.fastest_mode, 2), round(chk.dt_limit, 3)
(True, 10.05, 0.147)
>>> coarse = step_size_check(Scenario().with_updates({"sim.dt": 0.5, "sim.duration": 20.0}))
>>> coarse.ok
False
>>> print(coarse.reasons[0])  # doctest: +ELLIPSIS
sim.dt = 0.5 s exceeds the largest safe step 0.147 s for rk4: ...
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cache

import numpy as np

from aeroguide.analysis.linearisation import LoopParams, jacobians
from aeroguide.params import Scenario

__all__ = [
    "SAFETY",
    "STABILITY_POLYNOMIALS",
    "ZOH_SCREEN",
    "StepCheck",
    "coarse_step_reasons",
    "coarse_step_reasons_many",
    "region_radius",
    "step_size_check",
]

SAFETY = 0.5
"""Safety factor: the step (and the control period) must be at most this share of the limit
at which the fastest linear mode leaves the stability region (or the held law destabilises)."""

ZOH_SCREEN = 0.01
"""``ε(T)`` below which the exact zero-order-hold map is not computed (rule 2)."""

STABILITY_POLYNOMIALS = {
    "euler": (1.0, 1.0),
    "rk2": (1.0, 1.0, 1.0 / 2.0),
    "rk4": (1.0, 1.0, 1.0 / 2.0, 1.0 / 6.0, 1.0 / 24.0),
}
"""Coefficients (increasing powers of z) of the stability polynomial R(z) of each
``sim.method`` (:func:`aeroguide.sim.kernel.tableau`)."""

_N_THETA = 513  # table of the region's radius over the angles π/2 .. π
_POS, _VEL = np.r_[0:2, 4:7], np.r_[2:4, 7:10]  # positions, velocities of the reduced state
_TOL_RHO = 1e-8


@cache
def _radius_table(method: str) -> np.ndarray:
    """Radius of the stability region along ``e^{iθ}`` for θ on ``linspace(π/2, π)``: the
    first r > 0 with ``|R(r e^{iθ})| > 1``, bracketed on a grid of r and then bisected."""
    c = np.asarray(STABILITY_POLYNOMIALS[method])

    def grows(z):
        return np.abs(np.polynomial.polynomial.polyval(z, c)) > 1.0 + 1e-12

    ray = np.exp(1j * np.linspace(0.5 * np.pi, np.pi, _N_THETA))[:, None]
    r = np.linspace(0.0, 4.0, 401)[1:]  # every region here lies within |z| < 4
    first = np.argmax(grows(ray * r), axis=1)  # index of the first r outside the region
    hi = r[first]
    lo = np.where(first > 0, r[np.maximum(first - 1, 0)], 0.0)
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        out = grows(ray[:, 0] * mid)
        lo, hi = np.where(out, lo, mid), np.where(out, mid, hi)
    return lo


def region_radius(method: str, angle: np.ndarray) -> np.ndarray:
    """Distance from 0 to the boundary of the stability region of ``method`` along the ray of
    angle ``angle`` (radians, in [π/2, π] by symmetry |angle| is used).

    Examples
    --------
    >>> round(float(region_radius("rk4", np.pi)), 4), round(float(region_radius("rk4",
    ...     np.pi / 2)), 4)  # the real-axis limit 2.7853 and sqrt(8) on the imaginary axis
    (2.7853, 2.8284)
    >>> float(region_radius("euler", np.pi))
    2.0
    """
    th = np.clip(np.abs(np.asarray(angle, dtype=float)), 0.5 * np.pi, np.pi)
    grid = np.linspace(0.5 * np.pi, np.pi, _N_THETA)
    return np.interp(th, grid, _radius_table(method))


@cache
def _r_min(method: str) -> float:
    return float(_radius_table(method).min())


def _scaled_norm(A: np.ndarray) -> np.ndarray:
    """A bound on the spectral radius of each A (m, 10, 10): the ∞-norm of D⁻¹AD with the
    positions scaled by 1/σ (D = diag(1/σ, 1) on positions, velocities), σ² the largest
    stiffness row sum of the velocity rows."""
    absA = np.abs(A)
    s_pos = absA[:, :, _POS].sum(axis=2)  # (m, 10): row sums over the position columns
    s_vel = absA[:, :, _VEL].sum(axis=2)
    sigma = np.sqrt(s_pos[:, _VEL].max(axis=1))
    sigma = np.where(sigma > 0, sigma, 1.0)[:, None]
    rows = s_pos / sigma + s_vel  # row i of A D
    rows[:, _POS] *= sigma  # times 1/d_i
    return rows.max(axis=1)


def _hold_drift(A, B, K, T) -> np.ndarray:
    """``ε(T) = Σ_{j=1..4} ‖K A^j B‖∞ T^{j+1}/(j+1)!`` per member (module notes, rule 2)."""
    out = np.zeros(len(T))
    ajb = B
    for j in range(1, 5):
        ajb = A @ ajb
        norm = np.abs(K @ ajb).sum(axis=2).max(axis=1)
        out += norm * T ** (j + 1) / math.factorial(j + 1)
    return out


def _h_star(method: str, lam: np.ndarray) -> np.ndarray:
    """Step at which each eigenvalue leaves the region along its ray (inf if Re λ ≥ 0)."""
    mag = np.abs(lam)
    damped = (lam.real < 0) & (mag > 1e-12)
    r = region_radius(method, np.angle(np.where(damped, lam, -1.0)))
    return np.where(damped, r / np.where(damped, mag, 1.0), np.inf)


def _zoh_map(A, B, K, T):
    """Exact map of ``ẋ = A x + B u`` over T with ``u = K x(0)`` held, batched."""
    from scipy.linalg import expm

    n = A.shape[-1]
    aug = np.zeros((*A.shape[:-2], n + 3, n + 3))
    aug[..., :n, :n] = A * T[:, None, None]
    aug[..., :n, n:] = B * T[:, None, None]
    e = expm(aug)
    return e[..., :n, :n] + e[..., :n, n:] @ K


def _zoh_fails(A, B, K, T) -> np.ndarray:
    """Rule 2 at the periods T (m,): the held law is less stable than the continuous one."""
    alpha = np.linalg.eigvals(A + B @ K).real.max(axis=-1)
    rho = np.abs(np.linalg.eigvals(_zoh_map(A, B, K, T))).max(axis=-1)
    return rho > np.maximum(1.0, np.exp(alpha * T)) + _TOL_RHO


@dataclass(frozen=True)
class StepCheck:
    """Outcome of :func:`step_size_check`.

    Attributes
    ----------
    ok : bool
        Whether ``sim.dt`` (and, under zero-order hold, ``sim.control_dt``) pass.
    method : str
    dt, control_dt : float
        The scenario's step and control period [s].
    fastest_mode : float
        Largest |λ| of the modes the integrator sees [rad/s].
    fastest_eigenvalue : complex
        That eigenvalue [1/s]; its time constant is ``1/|Re λ|``.
    dt_limit : float
        Largest safe ``sim.dt`` [s] (rule 1, with :data:`SAFETY`).
    control_dt_limit : float or None
        Largest safe ``sim.control_dt`` [s] (rule 2, found by a geometric scan and bisection;
        inf when holding the law never destabilises up to ``sim.duration``); ``None`` where
        rule 2 does not apply (``control_mode = "continuous"``, or ``control_dt = dt``).
    reasons : tuple of str
        One line per failed rule (empty if ok).
    """

    ok: bool
    method: str
    dt: float
    control_dt: float
    fastest_mode: float
    fastest_eigenvalue: complex
    dt_limit: float
    control_dt_limit: float | None
    reasons: tuple[str, ...] = field(default=())

    @property
    def time_constant(self) -> float:
        """``1/|Re λ|`` of the fastest mode [s]."""
        re = abs(self.fastest_eigenvalue.real)
        return 1.0 / re if re > 0 else math.inf

    def describe(self) -> str:
        """One line for a report or a CLI."""
        lam = self.fastest_eigenvalue
        head = (
            f"fastest mode |λ| = {self.fastest_mode:.4g} rad/s (λ = {lam.real:.4g}"
            f"{lam.imag:+.4g}i 1/s); largest safe sim.dt = {self.dt_limit:.3g} s for "
            f"{self.method}"
        )
        if self.control_dt_limit is not None:
            head += f", largest safe sim.control_dt = {self.control_dt_limit:.3g} s"
        return head + ("" if self.ok else " — " + "; ".join(self.reasons))


def _tracking_eigs(tracking: tuple[float, float] | None) -> np.ndarray:
    if tracking is None:
        return np.zeros(0, complex)
    k_p, k_v = tracking
    return np.roots([1.0, k_v, k_v * k_p]).astype(complex)


class _Loop:
    """The linearised loops of m scenarios at both points (module notes), with their grids."""

    def __init__(self, scenarios: Sequence[Scenario], tracking: tuple[float, float] | None):
        p = LoopParams.of(scenarios)
        sims = [s.sim for s in scenarios]
        self.dt = np.array([q.dt for q in sims])
        self.T = np.array([q.control_period for q in sims])
        self.duration = np.array([q.duration for q in sims])
        self.zoh = np.array([q.control_mode == "zoh" for q in sims])
        self.held = self.zoh & np.array([q.substeps > 1 for q in sims])  # rule 2 applies
        self.methods = [q.method for q in sims]
        self.trk = _tracking_eigs(tracking)
        x_ss, ok_ss = p.steady_points()
        self.points = []
        for x, ok in ((p.x0, np.ones(len(ok_ss), bool)), (x_ss, ok_ss)):
            A, B, K = jacobians(p, x)
            self.points.append((A, B, K, A + B @ K, ok))

    def integrator_matrices(self, A, Acl) -> list[np.ndarray]:
        """What the integrator sees: the closed loop, and the plant with the input held."""
        return [Acl, A] if self.zoh.any() else [Acl]

    def eigenvalues(self, idx: np.ndarray) -> np.ndarray:
        """Eigenvalues the step must resolve for members ``idx``, shape (len(idx), n)
        (NaN where a point does not exist or the plant matrix does not apply)."""
        cols = []
        for A, _, _, Acl, ok in self.points:
            for j, mat in enumerate(self.integrator_matrices(A, Acl)):
                lam = np.linalg.eigvals(mat[idx])
                use = ok[idx] & (self.zoh[idx] if j == 1 else True)
                cols.append(np.where(use[:, None], lam, np.nan))
        cols.append(np.broadcast_to(self.trk, (len(idx), self.trk.size)))
        return np.concatenate(cols, axis=1)

    def h_star(self, idx: np.ndarray, lam: np.ndarray) -> np.ndarray:
        out = np.empty(len(idx))
        for k, j in enumerate(idx):
            row = lam[k][~np.isnan(lam[k])]
            out[k] = _h_star(self.methods[j], row).min(initial=np.inf)
        return out

    def rule1_suspects(self) -> np.ndarray:
        """Members the cheap bound ``dt·ν ≤ SAFETY·r_min`` does not clear."""
        r_min = np.array([_r_min(mt) for mt in self.methods])
        bad = np.zeros(len(self.dt), bool)
        trk = np.abs(self.trk).max(initial=0.0)
        for A, _, _, Acl, ok in self.points:
            for j, mat in enumerate(self.integrator_matrices(A, Acl)):
                nu = np.maximum(_scaled_norm(mat), trk)
                bad |= ok & (self.zoh if j == 1 else True) & (self.dt * nu > SAFETY * r_min)
        return bad

    def rule2_fails(self, idx: np.ndarray, T: np.ndarray, screen: bool) -> np.ndarray:
        """Rule 2 at periods T for members ``idx`` (screened by ``ε(T) ≤ ZOH_SCREEN``)."""
        fails = np.zeros(len(idx), bool)
        for A, B, K, _, ok in self.points:
            sel = ok[idx] & self.held[idx]
            if screen:
                sel &= _hold_drift(A[idx], B[idx], K[idx], T) > ZOH_SCREEN
            if sel.any():
                j = idx[sel]
                fails[sel] |= _zoh_fails(A[j], B[j], K[j], T[sel] / SAFETY)
        return fails

    def control_limit(self, j: int) -> float:
        """Largest control period T that passes rule 2 (which tests the map at T/SAFETY),
        with every scanned T' ≤ T passing too (scan ×1.25, then bisection)."""
        one = np.array([j])
        lo, t = 0.0, float(self.dt[j])
        while t <= self.duration[j]:
            if self.rule2_fails(one, np.array([t]), screen=False)[0]:
                hi = t
                for _ in range(12):
                    mid = 0.5 * (lo + hi)
                    bad = self.rule2_fails(one, np.array([mid]), screen=False)[0]
                    lo, hi = (lo, mid) if bad else (mid, hi)
                return lo
            lo, t = t, t * 1.25
        return math.inf


def _dt_rule(method: str, dt: float, limit: float) -> str:
    return (
        f"sim.dt = {dt:g} s exceeds the largest safe step {limit:.3g} s for {method}: "
        f"the fastest mode must stay inside the stability region at {1 / SAFETY:g}× the step "
        "(|R(λ·dt)| ≤ 1)"
    )


def _control_rule(T: float, limit: float) -> str:
    return (
        f"sim.control_dt = {T:g} s exceeds the largest safe control period {limit:.3g} s: "
        f"holding the law over {1 / SAFETY:g}× the period destabilises the linearised loop "
        "(spectral radius of the zero-order-hold map > 1)"
    )


def _check(loop: _Loop, j: int, limits: bool) -> StepCheck:
    one = np.array([j])
    lam = loop.eigenvalues(one)[0]
    lam = lam[~np.isnan(lam)]
    h = float(loop.h_star(one, lam[None, :])[0])
    dt, T = float(loop.dt[j]), float(loop.T[j])
    reasons = []
    if dt > SAFETY * h:
        reasons.append(_dt_rule(loop.methods[j], dt, SAFETY * h))
    ctl = None
    if loop.held[j]:
        fails = bool(loop.rule2_fails(one, np.array([T]), screen=False)[0])
        ctl = loop.control_limit(j) if fails or limits else math.nan
        if fails:
            reasons.append(_control_rule(T, ctl))
    i = int(np.argmax(np.abs(lam)))
    return StepCheck(
        ok=not reasons,
        method=loop.methods[j],
        dt=dt,
        control_dt=T,
        fastest_mode=float(np.abs(lam[i])),
        fastest_eigenvalue=complex(lam[i]),
        dt_limit=SAFETY * h,
        control_dt_limit=ctl,
        reasons=tuple(reasons),
    )


def step_size_check(
    scenario: Scenario, tracking: tuple[float, float] | None = None, *, limits: bool = True
) -> StepCheck:
    """Check ``sim.dt`` and ``sim.control_dt`` of a scenario (module notes, rules 1–3).

    Parameters
    ----------
    scenario : Scenario
    tracking : (k_p, k_v), optional
        Gains of the realistic vehicle tracking model [1/s]
        (:class:`aeroguide.realism.Tracking`), whose modes the step must resolve too.
    limits : bool
        Also scan for ``control_dt_limit`` when the control period passes (else ``nan``).

    Returns
    -------
    StepCheck
    """
    return _check(_Loop([scenario], tracking), 0, limits)


def coarse_step_reasons(
    scenario: Scenario, tracking: tuple[float, float] | None = None
) -> list[str]:
    """Lines naming each failed step-size rule (empty if the step is fine).

    Examples
    --------
    >>> from aeroguide.params import Scenario
    >>> coarse_step_reasons(Scenario())
    []
    """
    return list(coarse_step_reasons_many([scenario], tracking)[0])


def coarse_step_reasons_many(
    scenarios: Sequence[Scenario], tracking: tuple[float, float] | None = None
) -> list[tuple[str, ...]]:
    """:func:`coarse_step_reasons` for many scenarios at once (vectorised, module notes).

    The verdicts equal those of :func:`step_size_check`: members the cheap bounds cannot
    clear get the exact eigenvalues (batched), failing ones the exact limits for the message.
    """
    scenarios = list(scenarios)
    if not scenarios:
        return []
    loop = _Loop(scenarios, tracking)
    idx = np.flatnonzero(loop.rule1_suspects())
    bad = np.zeros(len(scenarios), bool)
    if idx.size:
        h = loop.h_star(idx, loop.eigenvalues(idx))
        bad[idx] = loop.dt[idx] > SAFETY * h
    held = np.flatnonzero(loop.held)
    if held.size:
        bad[held] |= loop.rule2_fails(held, loop.T[held], screen=True)
    out: list[tuple[str, ...]] = [()] * len(scenarios)
    for j in np.flatnonzero(bad):
        out[j] = _check(loop, int(j), limits=False).reasons
    return out
