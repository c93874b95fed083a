"""Exact linear stability of one scenario, as ``aeroguide analyze`` reports it (``"linear"``).

:func:`linear_report` chooses the model the scenario runs with: the ideal loop sampled at its
control period (``sim.control_mode = "zoh"``, what ``aeroguide simulate`` integrates), the
paper's continuous ODE (``"continuous"``), or, with a :class:`~aeroguide.realism.Realism`, the
guidance node's sampled loop with sensors, estimator and tracking
(:mod:`aeroguide.analysis.node_loop`, what the realistic simulator runs). It linearises about
the saturated trajectory (Theorems ``thm:stability:posCtrlSat``,
``thm:stability:posCtrlSat:Hvel``) when the scenario starts saturated, else about Theorem
``thm:stability``'s regulation equilibrium, and always reports the continuous spectral abscissa
next to the model's own verdict.

``max_stable_b_a`` / ``min_stable_b_a``: the largest and smallest isotropic ``B_A = b_A I`` for
which the same model (everything else fixed) is stable, found on a log grid of
:data:`B_A_GRID` points in ``[B_A_FLOOR, B_A_CAP]`` in one vectorised pass, then refined on
the stability margin to a relative :data:`RTOL` (:func:`b_a_limits`). ``None`` when the loop
is still stable at the cap (the floor). The paper's sufficient bound ``4 λ_min(B_H,xy)`` of Γ_H
(``B_H − B_A/4 ≻ 0``, ``thm:stability:velFeedback:diagonalDamping``) is given next to it.

With a reactive subject (:class:`aeroguide.realism.Subject` with ``v_target``; realism
only) the loop is linearised about the subject's steady walk with its speed keeping, oral
feedback and reaction delay as states (:mod:`aeroguide.analysis.subject_loop`), and the
report adds ``subject`` and the least damped lingering oscillatory mode (``least_damping_ratio``,
``least_damped_frequency_rad_s``, :mod:`aeroguide.analysis.stop_go`; lightly damped below
ζ = 0.1) and ``walk = True``; the b_A limits are then those where the subject walks steadily
(felt planar force above its stop threshold) *and* the loop is stable. Where it does not walk
steadily at the scenario's b_A, :class:`NoSteadyWalkError` says why (a finding about a valid
scenario: ``aeroguide analyze`` exits 1 with ``"walk": false``).

``settling_time_s``: the dominant in-plane mode's estimate ``τ ln(|f₀ − f*| / (0.05 f*))`` of
the time until the felt force stays within 5 % of its steady value f*, from the scenario's
initial felt force f₀ (:class:`aeroguide.analysis.settling.Settling` with the exact τ).

Examples
--------
>>> from aeroguide import Scenario
>>> r = linear_report(Scenario().with_updates({"controller.law": "gamma_h", "robot.b_a": 60.0}))
>>> r.model, r.stable, round(r.dominant_time_constant_s, 1), r.max_stable_b_a
('zoh', True, 15.6, None)
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from aeroguide.analysis.linear_loop import Spectrum, spectrum_of
from aeroguide.params import Scenario

__all__ = [
    "B_A_CAP",
    "B_A_FLOOR",
    "B_A_GRID",
    "RTOL",
    "LinearReport",
    "NoSteadyWalkError",
    "b_a_limits",
    "linear_report",
]

B_A_CAP = 2000.0
"""Largest b_A [kg/s] searched by :func:`b_a_limits` (50× the paper's 4·b_H = 160 at 40 kg/s)."""
B_A_FLOOR = 0.1
"""Smallest b_A [kg/s] searched."""
B_A_GRID = 40
"""Points of the log grid of the first pass."""


class NoSteadyWalkError(ValueError):
    """The reactive subject has no steady walk in this scenario (the felt planar force is not
    above its stop threshold, or its oral correction is at the clamp): a finding about a valid
    scenario, not bad input; the message says why."""


@dataclass(frozen=True)
class LinearReport:
    """The ``"linear"`` block of ``aeroguide analyze`` (module notes); times in s, b_A in kg/s."""

    model: str
    operating_point: str
    stable: bool
    spectral_abscissa: float
    spectral_radius: float | None
    control_period_s: float | None
    dominant_time_constant_s: float
    dominant_frequency_rad_s: float
    settling_time_s: float | None
    max_stable_b_a: float | None
    min_stable_b_a: float | None
    b_a_search: tuple[float, float]
    paper_bound_b_a: float
    subject: str | None = None
    least_damping_ratio: float | None = None
    least_damped_frequency_rad_s: float | None = None
    walk: bool | None = None

    def as_dict(self) -> dict:
        """JSON-ready dictionary (``inf`` as given; the CLI maps it)."""
        return asdict(self)


def _point(scenario: Scenario) -> str:
    x0 = scenario.initial_state()
    c = scenario.controller
    d = float(np.hypot(*(scenario.reference.goals[0][:2] - x0[6:8])))
    return "saturated" if c.k_h * d > c.gamma_max else "regulation"


def _evaluator(
    model: str, point: str, realism: Any | None, subject: Any = None, vectors: bool = True
) -> Callable:
    def ev(scenarios) -> Spectrum:
        if subject is not None:
            from aeroguide.analysis.stop_go import walking_spectrum

            return walking_spectrum(scenarios, realism, subject, vectors)
        if realism is not None:
            from aeroguide.analysis.node_loop import node_spectrum

            return node_spectrum(scenarios, realism, point)
        return spectrum_of(scenarios, model, point)

    return ev


RTOL = 1e-4
"""Relative precision of :func:`b_a_limits`: the limit returned is on the stable side, within
this share of the true boundary."""


def _margin(sp: Spectrum) -> np.ndarray:
    """Stability margin, negative iff stable: ``ln`` spectral radius (sampled) or spectral
    abscissa (continuous); NaN where the model does not apply (no steady walk)."""
    if sp.discrete:
        with np.errstate(divide="ignore"):
            return np.log(sp.radius)
    return sp.abscissa


def b_a_limits(
    scenario: Scenario,
    evaluate: Callable,
    floor: float = B_A_FLOOR,
    cap: float = B_A_CAP,
    admissible: Callable | None = None,
) -> tuple[float | None, float | None]:
    """``(max, min)`` stable isotropic b_A [kg/s] of ``evaluate`` (list of scenarios →
    :class:`Spectrum`) with everything else fixed; ``None`` where still stable at the cap /
    floor (module notes).

    The boundary found on the grid is refined on the stability margin (:func:`_margin`,
    continuous in b_A): per round an estimate of the crossing and a point :data:`RTOL` / 2 on
    each side of it in one stacked call. The estimate is the zero of the secant through the two
    nearest samples on the unstable side, where the crossing mode is the largest (on the stable
    side another mode may be), else the geometric midpoint; the bracket always holds, so the
    result is that of a bisection to :data:`RTOL`. ``admissible`` (list of b_A →
    bool array, cheap; e.g. where the reactive subject walks) marks where the
    model applies at all: a boundary of that set is found on it alone, and the spectrum is
    evaluated only at its admissible end.
    """

    def margin(values) -> np.ndarray:
        sc = [scenario.with_updates({"robot.b_a": float(b)}) for b in values]
        return _margin(evaluate(sc))

    grid = np.geomspace(floor, cap, B_A_GRID)
    g = margin(grid)
    ok = g < 0
    if not ok.any():
        return None, None
    tol = math.log1p(RTOL)

    def refine(s, u, gu):  # s stable, u not (margin gu): log b_A; the limit on s's side
        if admissible is not None and not bool(admissible([math.exp(u)])[0]):
            a, na = s, u  # the admissible set's own boundary: cheap bisection
            while abs(na - a) > 1e-9:
                mid = 0.5 * (a + na)
                a, na = (mid, na) if bool(admissible([math.exp(mid)])[0]) else (a, mid)
            ga = float(margin([math.exp(a)])[0])
            if ga < 0:
                return math.exp(a)
            u, gu = a, ga
        seen = [(u, gu)]  # unstable-side samples: the crossing mode's margin
        last = "u"  # which side the last round moved: "u", "s" (both points stable: a pair)
        pair: list = []
        while abs(u - s) > tol:
            x = None
            (x1, g1), (x2, g2) = (sorted(seen, key=lambda p: abs(p[0] - s)) * 2)[:2]
            if last == "u" and len(seen) > 1 and g2 > g1 > 0:  # NaN compares False
                x = x1 - g1 * (x1 - x2) / (g1 - g2)  # where the crossing mode's margin is 0
            elif last == "s" and pair[1][1] > pair[0][1]:  # the stable side's own secant
                (x1, g1), (x2, g2) = pair
                x = x2 - g2 * (x2 - x1) / (g2 - g1)
            h = 0.5 * tol * math.copysign(1.0, u - s)
            lo_x, hi_x = min(s, u) + abs(h), max(s, u) - abs(h)
            if x is None or not lo_x <= x <= hi_x:
                x = 0.5 * (s + u)
            pts = [x - h, x + h] if abs(u - s) > 2 * tol else [x]
            gp = margin(np.exp(pts))
            k = next((i for i, gx in enumerate(gp) if not gx < 0), len(pts))  # first unstable
            if k:
                s = pts[k - 1]
            if k < len(pts):
                u = pts[k]
                seen += [(xp, float(gx)) for xp, gx in zip(pts[k:], gp[k:], strict=True)]
            last = "s" if k == len(pts) == 2 else "u"
            pair = list(zip(pts, map(float, gp), strict=True))
        return math.exp(s)

    lg = np.log(grid)
    i_hi, i_lo = int(np.flatnonzero(ok)[-1]), int(np.flatnonzero(ok)[0])
    b_max = None
    if i_hi < len(grid) - 1:
        b_max = refine(lg[i_hi], lg[i_hi + 1], g[i_hi + 1])
    b_min = None
    if i_lo > 0:
        b_min = refine(lg[i_lo], lg[i_lo - 1], g[i_lo - 1])
    return b_max, b_min


def sampled_loop_verdict(
    scenario: Scenario, realism: Any, subject: Any = None
) -> tuple[bool, float]:
    """Whether the node's sampled loop with ``realism`` is stable about the scenario's operating
    point (exact for the linearised loop, :func:`aeroguide.analysis.node_loop.node_spectrum`),
    and its spectral radius per control period; a reactive ``subject`` is in the loop (module
    notes).

    Raises
    ------
    ValueError
        A realism timing that does not fit the scenario's grid.
    """
    from aeroguide.analysis.node_loop import node_spectrum

    subjects = [subject] if _reactive(subject) else None
    sp = node_spectrum([scenario], realism, _point(scenario), subjects=subjects)
    return bool(sp.stable[0]), float(sp.radius[0])


def _reactive(subject: Any) -> bool:
    return subject is not None and subject.is_reactive


def linear_report(
    scenario: Scenario, realism: Any | None = None, subject: Any = None
) -> LinearReport:
    """The linear analysis of ``scenario`` (module notes); ``realism`` for the node's loop,
    with a reactive ``subject`` in it (``None`` or passive: the scenario's human).

    Raises
    ------
    NoSteadyWalkError
        A reactive subject that does not walk steadily (a finding, not bad input).
    ValueError
        No operating point (e.g. a slack steady cable), a realism timing that does not fit
        the scenario's grid (:func:`aeroguide.analysis.node_loop.timing`), or a reactive
        subject without realism.
    """
    from aeroguide.analysis.settling import settling_estimate
    from aeroguide.analysis.stability import gamma_h_damping_limit

    point = _point(scenario)
    reactive = _reactive(subject)
    if reactive:
        if realism is None:
            raise ValueError("a reactive subject needs the realism model (--realistic)")
        scenario = scenario.with_updates({"human.m_h": subject.m_h, "human.b_h": subject.b_h})
    if realism is not None:
        model = "node"
    else:
        sampled = scenario.sim.control_mode == "zoh"
        model = "zoh" if sampled else "continuous"
    ev = _evaluator(model, point, realism, subject if reactive else None)
    sp = ev([scenario])
    if not sp.stable[0] and not np.isfinite(sp.eigenvalues[0]).all():  # no steady walk
        from aeroguide.analysis.stop_go import subject_modes

        raise NoSteadyWalkError(subject_modes([scenario], realism, [subject])["why"][0])
    cont = spectrum_of([scenario], "continuous", point)
    tau = float(sp.time_constant()[0])
    settle = None
    try:  # the felt force's start and end; closed forms exist for Γ and Γ_H only
        est = settling_estimate(scenario) if point == "saturated" and math.isfinite(tau) else None
    except ValueError:
        est = None
    if est is not None:
        gap, tol = abs(est.felt_force_initial - est.felt_force_steady), 0.05 * est.felt_force_steady
        settle = 0.0 if gap <= tol else tau * math.log(gap / tol)
    if reactive:  # the stable set only: no eigenvectors
        ev = _evaluator(model, point, realism, subject, vectors=False)
    walks = _walks(scenario, subject) if reactive else None
    b_max, b_min = b_a_limits(scenario, ev, admissible=walks)
    return LinearReport(
        model=model,
        operating_point=point,
        stable=bool(sp.stable[0]),
        spectral_abscissa=float(cont.abscissa[0]),
        spectral_radius=float(sp.radius[0]) if sp.discrete else None,
        control_period_s=float(sp.period[0]) if sp.discrete else None,
        dominant_time_constant_s=tau,
        dominant_frequency_rad_s=float(sp.frequency()[0]),
        settling_time_s=settle,
        max_stable_b_a=b_max,
        min_stable_b_a=b_min,
        b_a_search=(B_A_FLOOR, B_A_CAP),
        paper_bound_b_a=gamma_h_damping_limit(scenario),
        **(_subject_fields(scenario, realism, subject, sp) if reactive else {}),
    )


def _walks(scenario: Scenario, subject: Any) -> Callable:
    """b_A values → whether the reactive ``subject`` walks steadily (cheap: no spectrum)."""
    from aeroguide.analysis.linearisation import LoopParams
    from aeroguide.analysis.subject_loop import reactive_subjects

    def ok(values) -> np.ndarray:
        sc = [scenario.with_updates({"robot.b_a": float(b)}) for b in values]
        sc, rs = reactive_subjects(sc, [subject] * len(sc), scenario.sim.dt)
        return rs.points(LoopParams.of(sc))[1]

    return ok


def _subject_fields(scenario: Scenario, realism: Any, subject: Any, sp: Spectrum) -> dict:
    from aeroguide.analysis.stop_go import least_damped
    from aeroguide.analysis.subject_loop import reaction_steps

    _, zeta, omega, _ = least_damped(sp.eigenvalues, sp.period)
    d = reaction_steps(subject, scenario.sim.dt)
    oral = "oral pace feedback, " if subject.oral_gain > 0 else ""
    return {
        "subject": f"reactive: speed keeping, {oral}reaction delay {d} physics steps "
        f"({d * scenario.sim.dt:.4g} s) as states, about its walk at {subject.v_target:g} m/s",
        "least_damping_ratio": None if np.isnan(zeta[0]) else float(zeta[0]),
        "least_damped_frequency_rad_s": None if np.isnan(omega[0]) else float(omega[0]),
        "walk": True,
    }
