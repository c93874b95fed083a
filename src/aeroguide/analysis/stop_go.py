"""Stop-and-go under Γ (issue 10, item 6): the modes of the loop with a reactive subject.

For each point (a scenario and a reactive :class:`aeroguide.realism.Subject`),
:func:`subject_modes` either finds no steady walk — the felt planar force ``γ − (1 − w) b_A v̄``
is not above the subject's stop threshold, so it stops: stop-and-go from the **force level**,
:func:`aeroguide.analysis.subject_loop.walk_points` — or analyses the exact lifted node loop
with the subject's states (:mod:`aeroguide.analysis.subject_loop`) and reports its spectral
radius and its **least damped oscillatory mode**: the damping ratio
``ζ = −Re s / |s|`` of ``s = ln μ / T`` over the multipliers μ with ``Im s ≠ 0``, its
frequency and its lateral share. A point is (:func:`classify`):

- ``"unstable"``: spectral radius ≥ 1;
- ``"light"``: a lightly damped mode, ``ζ <`` :data:`ZETA_LIGHT` (0.1: an oscillation loses
  less than half of its amplitude per cycle, ``exp(−2π ζ/√(1 − ζ²)) > 0.53``) that also
  lingers, decay rate slower than :data:`RATE_LINGER` (1/s; a ringing at the control rate that
  is gone in a fraction of a second cannot make the subject stop and go);
- ``"damped"``: otherwise;
- ``"no walk"``: no steady walk (force level).

Examples
--------
>>> from aeroguide import Scenario
>>> from aeroguide.realism import Realism, Subject
>>> s = Scenario().with_updates({"sim.dt": 0.00125, "sim.control_dt": 0.01, "robot.b_a": 13.0})
>>> sub = Subject(m_h=75.0, b_h=30.0, v_target=0.1, reaction_delay=0.01)
>>> m = subject_modes([s, s.with_updates({"robot.b_a": 29.0})], Realism(), [sub, sub])
>>> classify(m), round(float(m["zeta"][0]), 3), round(float(m["omega"][0]), 1)
(['light', 'no walk'], 0.037, 10.6)
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from aeroguide.analysis.linearisation import LoopParams
from aeroguide.analysis.node_loop import node_spectrum
from aeroguide.analysis.subject_loop import reactive_subjects
from aeroguide.params import Scenario

__all__ = [
    "RATE_LINGER",
    "ZETA_LIGHT",
    "classify",
    "least_damped",
    "subject_modes",
    "walking_spectrum",
]

ZETA_LIGHT = 0.1
"""Damping ratio below which an oscillatory mode is *lightly damped* (module notes)."""
RATE_LINGER = -1.0
"""Decay rate [1/s] above which a lightly damped mode counts (time constant over 1 s)."""


def least_damped(
    eigenvalues: np.ndarray, period: np.ndarray, among: np.ndarray | None = None
) -> tuple[np.ndarray, ...]:
    """Index, damping ratio ζ, frequency [rad/s] and rate [1/s] of the least damped
    oscillatory mode of each row of multipliers (m, n) per ``period`` (m,) [s] that lingers
    (rate > :data:`RATE_LINGER`), among the modes ``among`` (bool (m, n); default all); ζ = NaN
    (index −1) when there is none."""
    mu = np.asarray(eigenvalues, complex)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.log(mu) / np.asarray(period, float)[:, None]
        zeta = -s.real / np.abs(s)
    osc = np.isfinite(s) & (np.abs(s.imag) > 1e-9) & (s.real > RATE_LINGER)
    if among is not None:
        osc &= among
    z = np.where(osc, zeta, np.inf)
    i = np.argmin(z, axis=1)
    has = osc.any(axis=1)
    pick = np.take_along_axis(s, i[:, None], axis=1)[:, 0]
    return (
        np.where(has, i, -1),
        np.where(has, np.take_along_axis(zeta, i[:, None], axis=1)[:, 0], np.nan),
        np.where(has, np.abs(pick.imag), np.nan),
        np.where(has, pick.real, np.nan),
    )


def subject_modes(
    scenarios: Sequence[Scenario], realism: Any, subjects: Sequence[Any], chunk: int = 8
) -> dict[str, Any]:
    """The modes of each point (module notes), in chunks of ``chunk`` scenarios.

    Returns
    -------
    dict
        ``walk`` (bool), ``why`` (str, "" where it walks), ``felt`` [N] (steady felt planar
        force, also where it does not walk), ``push`` [N] (``K*``), ``radius``, ``zeta``,
        ``omega`` [rad/s], ``rate`` [1/s] and ``lateral`` (share 0–1) of the least damped
        lingering oscillatory mode (:func:`least_damped`), ``lat_zeta``, ``lat_omega``,
        ``lat_rate`` of the least damped lateral one (share > 0.5: where the reaction delay
        acts), ``abscissa_rate`` [1/s] (the largest rate of all modes), arrays (m,); NaN where
        there is no walk (or no such mode).
    """
    from aeroguide.analysis.subject_loop import walk_points

    sc, rs = reactive_subjects(scenarios, subjects, scenarios[0].sim.dt)
    _, ok, push, felt, why = walk_points(
        LoopParams.of(sc), rs.v_bar, rs.k_keep, rs.oral, rs.f_perceive
    )
    m = len(sc)
    keys = ("radius", "zeta", "omega", "rate", "lateral", "lat_zeta", "lat_omega", "lat_rate")
    out = {k: np.full(m, np.nan) for k in keys}
    out["abscissa_rate"] = np.full(m, np.nan)
    idx = np.flatnonzero(ok)
    subjects = list(subjects)
    for a in range(0, len(idx), chunk):
        j = idx[a : a + chunk]
        sp = node_spectrum([scenarios[i] for i in j], realism, subjects=[subjects[i] for i in j])
        k, zeta, omega, rate = least_damped(sp.eigenvalues, sp.period)
        out["radius"][j] = sp.radius
        out["zeta"][j], out["omega"][j], out["rate"][j] = zeta, omega, rate
        lat = np.take_along_axis(sp.lateral, np.maximum(k, 0)[:, None], axis=1)[:, 0]
        out["lateral"][j] = np.where(k >= 0, lat, np.nan)
        _, out["lat_zeta"][j], out["lat_omega"][j], out["lat_rate"][j] = least_damped(
            sp.eigenvalues, sp.period, sp.lateral > 0.5
        )
        out["abscissa_rate"][j] = sp.rates.max(axis=1)
    out.update(walk=ok, why=why, felt=felt, push=push)
    return out


def classify(modes: dict[str, Any], zeta_light: float = ZETA_LIGHT) -> list[str]:
    """``"unstable"``, ``"light"``, ``"damped"`` or ``"no walk"`` per point (module notes)."""
    out = []
    for j, walk in enumerate(modes["walk"]):
        if not walk:
            out.append("no walk")
        elif modes["radius"][j] >= 1.0:
            out.append("unstable")
        elif modes["zeta"][j] < zeta_light:  # NaN (no lingering oscillation) is not
            out.append("light")
        else:
            out.append("damped")
    return out


def walking_spectrum(
    scenarios: Sequence[Scenario], realism: Any, subject: Any, vectors: bool = True, chunk: int = 8
):
    """The node loop's :class:`~aeroguide.analysis.linear_loop.Spectrum` with the reactive
    ``subject`` for each scenario; a scenario where it does not walk steadily gets NaN
    eigenvalues (not stable: the linear model does not apply, the subject stops).
    ``vectors``: as :func:`aeroguide.analysis.node_loop.node_spectrum`; ``chunk`` scenarios
    per lifted map."""
    from aeroguide.analysis.linear_loop import Spectrum
    from aeroguide.analysis.subject_loop import walk_points

    sc, rs = reactive_subjects(scenarios, [subject] * len(scenarios), scenarios[0].sim.dt)
    ok = walk_points(LoopParams.of(sc), rs.v_bar, rs.k_keep, rs.oral, rs.f_perceive)[1]
    j = np.flatnonzero(ok)
    period = np.full(len(scenarios), scenarios[0].sim.substeps * scenarios[0].sim.dt)
    lam = np.full((len(scenarios), 1), np.nan + 0j)
    lat = np.zeros(lam.shape)
    for a in range(0, len(j), chunk):  # chunks: the lifted maps are large with a long delay
        i = j[a : a + chunk]
        sp = node_spectrum([scenarios[k] for k in i], realism, vectors=vectors,
                           subjects=[subject] * len(i))  # fmt: skip
        if lam.shape[1] != sp.eigenvalues.shape[1]:
            lam = np.full((len(scenarios), sp.eigenvalues.shape[1]), np.nan + 0j)
            lat = np.zeros(lam.shape)
        lam[i], lat[i] = sp.eigenvalues, sp.lateral
    return Spectrum(lam, lat, True, period)
