"""Stability maps over two parameters: the exact linear region, the paper's bound, simulation.

:func:`stability_map` evaluates a grid of two axes (dotted scenario keys such as ``robot.b_a``,
``human.b_h``, ``controller.f_z``, and with a realism, keys ``realism.*`` of
:class:`~aeroguide.realism.settings.RealismSettings` such as ``realism.sensing.force.latency``)
for one or both guidance laws:

- **exact** (``exact_stable``, ``spectral``): the linear loop of
  :mod:`aeroguide.analysis.linear_report`'s model — the ideal loop sampled at the control period
  (``"zoh"``) or continuous, or with a realism the guidance node's lifted loop
  (:mod:`aeroguide.analysis.node_loop`) — about the saturated trajectory when the scenario
  starts saturated, else about the regulation equilibrium. All points that share one delay
  structure (one realism) are one vectorised call.
- **paper** (``paper_stable``): the paper's sufficient conditions
  (:func:`aeroguide.analysis.stability.is_stable`: for Γ_H ``B_H − B_A/4 ≻ 0``, for Γ the
  theorem's conditions), vectorised (:func:`paper_stable`).
- **settling** (``settling_time_s``): the linear model's time until the felt planar force stays
  within 5 % of its steady value, ``τ ln(|f₀ − f*| / (0.05 f*))`` with the dominant in-plane
  time constant τ, the initial felt force f₀ and the steady one f* (saturated point only, else
  NaN; 0 when f₀ is already in the band; NaN where unstable).
- **simulation** (``sim_status``, on a sub-grid): every ``stride``-th value of each axis
  (chosen so that at most ``sim_points`` values per axis are simulated; the stride is reported)
  simulated in one batch — :func:`aeroguide.sim.simulate_batch` (final states and window
  metrics), or with a realism :func:`aeroguide.sim.realistic.simulate_realistic_batch`
  recorded at the control period — with the paper's gating off (the point is to see what
  fails). The criterion, in this order: **diverged** (:data:`DIVERGED`) when a final state
  is not finite or the robot ends more than :data:`DIVERGE_FACTOR` cable lengths ``l̄_c``
  from the human, or (realistic runs) the guidance node rejected a message as out of its
  input limits
  (:class:`aeroguide.runtime.config.InputLimits`: a force above 200 N, a speed above 10 m/s):
  from then on it does not feed the law, the loop is open; **growing**
  (:data:`GROWING`) when the felt planar force's oscillation grows: its amplitude
  (:func:`force_envelope`: peak-to-peak in windows of :data:`ENVELOPE_WINDOW` s, a straight
  drift removed) in the last window exceeds :data:`GROWTH_FACTOR` times the smallest of the
  second half of the run before it and :data:`GROWTH_FLOOR` ``γ_max`` (noise);
  **oscillating** (:data:`OSCILLATING`) when the cable is slack more than :data:`SLACK_SHARE`
  of the scenario's final window ``sim.window`` (the unilateral cable clips a growing
  oscillation) or the last window's amplitude exceeds :data:`OSC_SHARE` ``γ_max`` (an
  unstable loop whose growth the node's output limits have turned into a sustained
  oscillation, e.g. Γ at 1.1× its exact b_A limit: newtons, no slack, no
  divergence); else **ok**. The two amplitude criteria need the realistic runs' record; the
  ideal simulator has no output limits, so there an unstable loop grows until the cable goes
  slack or the state diverges, which the final state and the window metrics catch. A slow
  drift is not a criterion: a stable loop that settles slowly (Γ_H at a high b_A, τ ∝ b_A)
  still drifts. Simulated runs last ``sim.duration``; a point whose verdict disagrees with
  the exact one is counted (``sim_disagrees``).
- **realism and subject axes** (``realism.*``, ``realism.subject.*``, with a realism): the
  points of one realism value share one delay structure and are one vectorised call; the
  simulations of all points are one batch. The linear model's human is a passive
  mass–damper: the scenario's, or a reactive ``[realism.subject]``'s m_H and b_H (which also
  replace the scenario's in its simulation and in the paper's bound); the reactive cues
  (speed keeping, stop/go) are simulated only, so there the two can answer different
  questions (a stop-and-go subject makes the force oscillate by design). With the default
  ``kind = "passive"`` the subject's other keys (speed, index, population) change nothing.

Examples
--------
>>> from aeroguide import Scenario
>>> base = Scenario().with_updates({"controller.law": "gamma_h", "sim.duration": 20.0})
>>> m = stability_map(base, {"human.b_h": [20.0, 40.0], "robot.b_a": [60.0, 150.0]})
>>> m.exact_stable["gamma_h"].tolist(), m.paper_stable["gamma_h"].tolist()
([[True, True], [True, True]], [[True, False], [True, True]])
>>> m.sim_status["gamma_h"].tolist()
[['ok', 'ok'], ['ok', 'ok']]
"""

from __future__ import annotations

import csv
import io
import json
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import IO, Any

import numpy as np

from aeroguide import __version__
from aeroguide.analysis.linear_loop import spectrum_of
from aeroguide.analysis.linear_report import _point
from aeroguide.analysis.linearisation import LoopParams
from aeroguide.io.output import to_json_safe, write_files
from aeroguide.params import G, Scenario, dotted_grid, with_dotted_updates

__all__ = [
    "DIVERGED",
    "DIVERGE_FACTOR",
    "ENVELOPE_WINDOW",
    "FILES",
    "FORMAT",
    "GROWING",
    "GROWTH_FACTOR",
    "GROWTH_FLOOR",
    "OK",
    "OSCILLATING",
    "OSC_SHARE",
    "SLACK_SHARE",
    "StabilityMap",
    "felt_planar",
    "force_envelope",
    "paper_stable",
    "sim_status",
    "stability_map",
    "write_map",
]

FORMAT = "aeroguide.stability_map/1"
"""Identifier and version of the ``map.json`` layout."""
FILES = ("map.csv", "map.png", "map.json")
"""What :func:`write_map` writes (``map.json`` last: its presence means the others are whole)."""
OK, OSCILLATING, GROWING, DIVERGED = "ok", "oscillating", "growing", "diverged"
"""Simulation verdicts (module notes); ``""`` for a point not simulated."""
DIVERGE_FACTOR = 10.0
"""A run diverged when the robot ends more than this many ``l̄_c`` from the human."""
SLACK_SHARE = 0.01
"""A run oscillates when the cable is slack more than this share of the window."""
ENVELOPE_WINDOW = 1.0
"""Length [s] of the windows of :func:`force_envelope`."""
OSC_SHARE = 0.1
"""A run oscillates when the felt planar force's amplitude (peak-to-peak, drift removed) in
the last window exceeds this share of ``γ_max`` (0.3 N of the default 3 N)."""
GROWTH_FACTOR = 3.0
"""A run grows when the last window's amplitude exceeds this many times the smallest one of
the second half of the run before it ..."""
GROWTH_FLOOR = 0.1
"""... and this share of ``γ_max`` (0.3 N of the default 3 N: the default realism's sensor
noise moves the felt force by up to 0.16 N peak-to-peak in a window of a stable run, and
that amplitude varies threefold between windows by chance)."""
SIM_METRICS = (
    "slack_fraction",
    "force_error_std",
    "stop_and_go_cycles",
    "force_amplitude",
    "node_rejected",
)
"""Per simulated point (``sim_*`` columns of ``map.csv``): three of the run's window metrics,
the felt planar force's amplitude in the last envelope window [N] and, realistic runs only,
the messages the guidance node rejected (out of its input limits)."""
MAX_POINTS = 250_000
"""Largest map accepted (each point is a validated scenario held in memory)."""


@dataclass(frozen=True, eq=False)
class StabilityMap:
    """A map over two axes (module notes); arrays have shape ``(len(axis 0), len(axis 1))``.

    Attributes
    ----------
    base : Scenario
    axes : dict of str to list
        The two dotted keys and their values (numbers).
    laws : tuple of str
    model : str
        ``"zoh"``, ``"continuous"`` or ``"node"`` (with a realism).
    operating_point : str
    exact_stable, paper_stable : dict law → bool array
    spectral : dict law → float array
        Spectral radius per control period (sampled models) or abscissa [1/s].
    time_constant_s, settling_time_s : dict law → float array [s]
    sim_status : dict law → str array
        :data:`OK`, :data:`OSCILLATING`, :data:`DIVERGED`, ``""`` (not simulated).
    sim_metrics : dict law → dict metric → float array (NaN where not simulated)
    stride : tuple of int
        Every ``stride[i]``-th value of axis i was simulated (0: no simulation).
    wall_linear_s, wall_sim_s : float
        Wall time of the linear pass and of the simulations [s].
    sim_runs : int
    """

    base: Scenario
    axes: dict[str, list[Any]]
    laws: tuple[str, ...]
    model: str
    operating_point: str
    exact_stable: dict[str, np.ndarray]
    paper_stable: dict[str, np.ndarray]
    spectral: dict[str, np.ndarray]
    time_constant_s: dict[str, np.ndarray]
    settling_time_s: dict[str, np.ndarray]
    sim_status: dict[str, np.ndarray]
    sim_metrics: dict[str, dict[str, np.ndarray]] = field(repr=False)
    stride: tuple[int, int]
    wall_linear_s: float
    wall_sim_s: float
    sim_runs: int

    @property
    def shape(self) -> tuple[int, int]:
        """Grid shape."""
        return tuple(len(v) for v in self.axes.values())  # type: ignore[return-value]

    def rows(self) -> list[dict[str, Any]]:
        """One row per point and law (``map.csv``)."""
        k0, k1 = self.axes
        out = []
        for law in self.laws:
            for i, a in enumerate(self.axes[k0]):
                for j, b in enumerate(self.axes[k1]):
                    row = {"law": law, k0: a, k1: b}
                    row["exact_stable"] = bool(self.exact_stable[law][i, j])
                    row["paper_stable"] = bool(self.paper_stable[law][i, j])
                    row["spectral"] = float(self.spectral[law][i, j])
                    row["time_constant_s"] = float(self.time_constant_s[law][i, j])
                    row["settling_time_s"] = float(self.settling_time_s[law][i, j])
                    row["sim_status"] = str(self.sim_status[law][i, j])
                    for name, v in self.sim_metrics[law].items():
                        row[f"sim_{name}"] = float(v[i, j])
                    out.append(row)
        return out

    def summary(self) -> dict[str, Any]:
        """Counts per law: points exactly stable, certified by the paper, simulated and failing."""
        out = {}
        for law in self.laws:
            st = self.sim_status[law]
            out[law] = {
                "points": int(st.size),
                "exact_stable": int(self.exact_stable[law].sum()),
                "paper_stable": int(self.paper_stable[law].sum()),
                "paper_stable_but_exact_unstable": int(
                    (self.paper_stable[law] & ~self.exact_stable[law]).sum()
                ),
                "simulated": int((st != "").sum()),
                "sim_oscillating": int((st == OSCILLATING).sum()),
                "sim_growing": int((st == GROWING).sum()),
                "sim_diverged": int((st == DIVERGED).sum()),
                "sim_disagrees": int(
                    ((st == OK) & ~self.exact_stable[law]).sum()
                    + ((st != OK) & (st != "") & self.exact_stable[law]).sum()
                ),
            }
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready content of ``map.json`` (NaN and inf as ``null``)."""
        return to_json_safe(
            {
                "format": FORMAT,
                "aeroguide_version": __version__,
                "axes": self.axes,
                "laws": list(self.laws),
                "model": self.model,
                "operating_point": self.operating_point,
                "criterion": {
                    "diverged": f"final state not finite, robot > {DIVERGE_FACTOR:g} l_c from "
                    "the human, or the node rejected a message (input limits)",
                    "growing": f"felt planar force amplitude in the last {ENVELOPE_WINDOW:g} s "
                    f"> {GROWTH_FACTOR:g} × the smallest of the second half and > "
                    f"{GROWTH_FLOOR:g} gamma_max",
                    "oscillating": f"cable slack > {SLACK_SHARE:g} of the window, or that "
                    f"amplitude > {OSC_SHARE:g} gamma_max",
                },
                "sim_stride": list(self.stride),
                "sim_runs": self.sim_runs,
                "wall_linear_s": self.wall_linear_s,
                "wall_sim_s": self.wall_sim_s,
                "summary": self.summary(),
                "base_scenario": self.base.model_dump(mode="json"),
                "maps": {
                    law: {
                        "exact_stable": self.exact_stable[law],
                        "paper_stable": self.paper_stable[law],
                        "spectral": self.spectral[law],
                        "time_constant_s": self.time_constant_s[law],
                        "settling_time_s": self.settling_time_s[law],
                        "sim_status": self.sim_status[law],
                    }
                    for law in self.laws
                },
            }
        )


def force_envelope(t: np.ndarray, f: np.ndarray, window: float = ENVELOPE_WINDOW) -> np.ndarray:
    """Oscillation amplitude (m, K) of signals ``f`` (m, n) sampled at the uniform times ``t``
    (n,): in each of the K whole windows of ``window`` s that end at ``t[-1]``, the
    peak-to-peak of the residual of a straight-line fit (a slow drift is not an oscillation).
    """
    f = np.asarray(f, dtype=float)
    h = float(t[1] - t[0]) if len(t) > 1 else window
    nw = max(2, round(window / h))
    k = f.shape[1] // nw
    if k == 0:
        return np.zeros((f.shape[0], 0))
    y = f[:, f.shape[1] - k * nw :].reshape(f.shape[0], k, nw)
    x = np.arange(nw) - (nw - 1) / 2
    y = y - y.mean(axis=2, keepdims=True)
    y = y - (y @ x / (x @ x))[:, :, None] * x
    return y.max(axis=2) - y.min(axis=2)


def sim_status(
    final_state: np.ndarray,
    metrics: Mapping[str, np.ndarray],
    scenarios,
    envelope: np.ndarray | None = None,
) -> np.ndarray:
    """The verdict (module notes) of each simulated run: final states (m, 12), window metrics
    and, optionally, the felt planar force's :func:`force_envelope` (m, K)."""
    x = np.asarray(final_state, dtype=float)
    l_c = np.array([s.cable.l_c for s in scenarios])
    with np.errstate(invalid="ignore"):
        far = np.linalg.norm(x[:, 6:9] - x[:, 0:3], axis=1) > DIVERGE_FACTOR * l_c
        div = ~np.isfinite(x).all(axis=1) | far
        div |= np.nan_to_num(metrics.get("node_rejected", np.zeros(len(x)))) > 0
        osc = np.nan_to_num(metrics["slack_fraction"], nan=1.0) > SLACK_SHARE
        grow = np.zeros(len(x), dtype=bool)
        if envelope is not None and envelope.shape[1] >= 1:
            ref = np.array([s.controller.gamma_max for s in scenarios])
            last = np.nan_to_num(envelope[:, -1], nan=np.inf)
            osc |= last > OSC_SHARE * ref
            if envelope.shape[1] >= 2:
                k = envelope.shape[1]
                before = envelope[:, min(k // 2, k - 2) : -1].min(axis=1)
                grow = (last > GROWTH_FLOOR * ref) & (last > GROWTH_FACTOR * before)
    return np.where(div, DIVERGED, np.where(grow, GROWING, np.where(osc, OSCILLATING, OK)))


def paper_stable(scenarios: Sequence[Scenario]) -> np.ndarray:
    """:func:`aeroguide.analysis.stability.is_stable` of m scenarios (m,) in one vectorised
    pass: its required conditions ``0 < f_z < m_H g``, ``k_H > 0``, symmetric ``B_H, B_A, M_A
    ≻ 0`` and, for Γ_H (w = 1), ``B_H,xy − B_A,xy/4 ≻ 0`` (checked against it in the tests)."""
    p = LoopParams.of(scenarios)
    ok = (p.f_z > 0) & (p.f_z < p.m_h * G) & (p.k_h > 0)
    for mat in (p.B_H, p.B_A, np.array([s.robot.M_A for s in scenarios])):
        sym = np.isclose(mat, np.swapaxes(mat, 1, 2)).all(axis=(1, 2))
        ok &= sym & (np.linalg.eigvalsh(0.5 * (mat + np.swapaxes(mat, 1, 2)))[:, 0] > 0)
    d = p.B_H[:, :2, :2] - 0.25 * p.B_A[:, :2, :2]
    vel = np.linalg.eigvalsh(0.5 * (d + np.swapaxes(d, 1, 2)))[:, 0] > 0
    return ok & np.where(p.w == 1.0, vel, True)


def felt_planar(x: np.ndarray, p: LoopParams) -> np.ndarray:
    """Planar felt force [N] (m,) of states x (m, 12) with the unilateral cable."""
    c = x[:, 6:9] - x[:, 0:3]
    n = np.linalg.norm(c, axis=1)
    ten = np.maximum(p.k_c * (n - p.l_c), 0.0)
    return ten * np.hypot(c[:, 0], c[:, 1]) / np.where(n > 0, n, 1.0)


def _linear(scenarios, realism, model: str, point: str):
    """Stable, spectral number, τ and settling time (m,) of one delay structure."""
    if realism is not None:
        from aeroguide.analysis.node_loop import node_spectrum

        sp = node_spectrum(scenarios, realism, point)
    else:
        sp = spectrum_of(scenarios, model, point)
    tau = sp.time_constant()
    spec = sp.radius if sp.discrete else sp.abscissa
    settle = np.full(len(scenarios), np.nan)
    if point == "saturated":
        p = LoopParams.of(scenarios)
        xs, _ = p.steady_points()
        f_s, f_0 = felt_planar(xs, p), felt_planar(p.x0, p)
        gap, tol = np.abs(f_0 - f_s), 0.05 * f_s
        with np.errstate(divide="ignore", invalid="ignore"):
            settle = np.where(gap <= tol, 0.0, tau * np.log(gap / tol))
        settle = np.where(sp.stable & np.isfinite(tau), settle, np.nan)
    return sp.stable, spec, tau, settle


def stability_map(
    base: Scenario,
    axes: Mapping[str, Sequence[Any]],
    settings: Any | None = None,
    *,
    laws: Sequence[str] | None = None,
    sim_points: int = 20,
) -> StabilityMap:
    """The map of ``base`` over two ``axes`` (module notes).

    Parameters
    ----------
    base : Scenario
    axes : mapping of two dotted keys to their numeric values
        ``realism.*`` keys need ``settings``.
    settings : aeroguide.realism.settings.RealismSettings or None
        The realism of the node loop and of the realistic simulations; ``None``: ideal model.
    laws : sequence of str, optional
        ``"gamma"`` and/or ``"gamma_h"``; default the base scenario's law.
    sim_points : int
        At most this many values per axis are simulated (every stride-th); 0: no simulation.

    Raises
    ------
    ValueError
        Not two axes, a non-numeric value, a ``realism.*`` key without ``settings``, too many
        points, an invalid point (pydantic's error names the field), a realism timing that
        does not fit the grid, no operating point.
    """
    axes = {k: list(v) for k, v in axes.items()}
    if len(axes) != 2:
        raise ValueError(f"a stability map needs exactly two axes, got {len(axes)}")
    for k, vals in axes.items():
        if k == "controller.law":
            raise ValueError("--axis controller.law: use --law both for both laws")
        if not vals or not all(
            isinstance(v, int | float) and v is not True and v is not False for v in vals
        ):
            raise ValueError(f"--axis {k}: the values must be numbers, got {vals!r}")
        if k.startswith("realism.") and settings is None:
            raise ValueError(f"--axis {k}: a realism key needs --realistic")
    n0, n1 = (len(v) for v in axes.values())
    if n0 * n1 > MAX_POINTS:
        raise ValueError(f"the map has {n0 * n1} points; at most {MAX_POINTS} are allowed")
    if not (isinstance(sim_points, int) and sim_points >= 0):
        raise ValueError(f"sim_points must be a whole number >= 0, got {sim_points!r}")
    laws = tuple(laws or (base.controller.law,))
    keys = list(axes)
    r_keys = [k for k in keys if k.startswith("realism.")]
    s_axes = {k: v for k, v in axes.items() if k not in r_keys}
    point = _point(base)
    model = (
        "node"
        if settings is not None
        else ("zoh" if base.sim.control_mode == "zoh" else "continuous")
    )

    # grid: realism groups (one delay structure each) × scenario points
    cache: dict[tuple, Any] = {}

    def realism_of(i: int, j: int):
        if settings is None:
            return None
        vals = tuple((k, axes[k][(i, j)[keys.index(k)]]) for k in r_keys)
        if vals not in cache:
            cache[vals] = _realism(settings, vals)
        return cache[vals]

    out: dict[str, dict[str, np.ndarray]] = {
        n: {} for n in ("exact", "paper", "spec", "tau", "settle")
    }
    t0 = time.perf_counter()
    grids = {}
    for law in laws:
        b = base.with_updates({"controller.law": law})
        sc = np.empty((n0, n1), dtype=object)
        if r_keys:
            # the scenario part varies along the non-realism axis only (or not at all)
            flat = dotted_grid(b, s_axes) if s_axes else [b]
            sax = [keys.index(k) for k in s_axes]
            for i in range(n0):
                for j in range(n1):
                    sc[i, j] = flat[(i, j)[sax[0]]] if sax else flat[0]
        else:
            sc[:, :] = np.array(dotted_grid(b, axes), dtype=object).reshape(n0, n1)
        grids[law] = sc
        ex = np.zeros((n0, n1), bool)
        spec, tau, settle = (np.full((n0, n1), np.nan) for _ in range(3))
        paper = np.zeros((n0, n1), bool)
        groups: dict[int, list[tuple[int, int]]] = {}
        rz: dict[int, Any] = {}
        for i in range(n0):
            for j in range(n1):
                r = realism_of(i, j)
                rz.setdefault(id(r), r)
                groups.setdefault(id(r), []).append((i, j))
        for key, idx in groups.items():
            r = rz[key]
            ii, jj = np.array(idx).T
            lin = [_subject_human(x, r) for x in sc[ii, jj]]
            res = _linear(lin, None if r is None else r.realism(), model, point)
            ex[ii, jj], spec[ii, jj], tau[ii, jj], settle[ii, jj] = res
            paper[ii, jj] = paper_stable(lin)
        out["exact"][law], out["spec"][law] = ex, spec
        out["tau"][law], out["settle"][law] = tau, settle
        out["paper"][law] = paper
    wall_lin = time.perf_counter() - t0

    # simulations on the sub-grid
    stride = (0, 0)
    status = {law: np.full((n0, n1), "", dtype=object) for law in laws}
    names = SIM_METRICS
    mets = {law: {n: np.full((n0, n1), np.nan) for n in names} for law in laws}
    t1 = time.perf_counter()
    runs = 0
    if sim_points:
        stride = (max(1, -(-n0 // sim_points)), max(1, -(-n1 // sim_points)))
        pts = [(i, j) for i in range(0, n0, stride[0]) for j in range(0, n1, stride[1])]
        for law in laws:
            scen = [grids[law][i, j] for i, j in pts]
            rs = [realism_of(i, j) for i, j in pts] if settings is not None else None
            xf, m, env = _simulate(scen, rs)
            st = sim_status(xf, m, scen, env)
            runs += len(pts)
            for k, (i, j) in enumerate(pts):
                status[law][i, j] = st[k]
                for n in names:
                    if n in m:
                        mets[law][n][i, j] = m[n][k]
    return StabilityMap(
        base=base,
        axes=axes,
        laws=laws,
        model=model,
        operating_point=point,
        exact_stable=out["exact"],
        paper_stable=out["paper"],
        spectral=out["spec"],
        time_constant_s=out["tau"],
        settling_time_s=out["settle"],
        sim_status={k: v.astype(str) for k, v in status.items()},
        sim_metrics=mets,
        stride=stride,
        wall_linear_s=wall_lin,
        wall_sim_s=time.perf_counter() - t1,
        sim_runs=runs,
    )


def _realism(settings: Any, vals: tuple[tuple[str, Any], ...]):
    """``settings`` with the realism axes' values ``((key, value), ...)``; a bad value is a
    ``ValueError`` naming the axis, the value and pydantic's rule."""
    from pydantic import ValidationError

    if not vals:
        return settings
    try:
        return with_dotted_updates(settings, {k[len("realism.") :]: v for k, v in vals})
    except ValidationError as exc:
        err, given = exc.errors()[0], dict(vals)
        key = "realism." + ".".join(map(str, err["loc"]))
        why = "not a setting" if err["type"] == "extra_forbidden" else err["msg"]
        if key not in given:  # a rule across fields: name every realism axis
            raise ValueError(f"--axis {', '.join(given)}: values {given}: {why}") from None
        raise ValueError(f"--axis {key}: value {given[key]!r}: {why}") from None


def _subject_human(scenario: Scenario, settings: Any) -> Scenario:
    """The scenario whose human the linear model takes: a reactive ``[realism.subject]``'s m_H
    and b_H replace the scenario's (as in its simulation); its cues are not in the model."""
    sub = None if settings is None else settings.subject.build(scenario)
    if sub is None:
        return scenario
    return scenario.with_updates({"human.m_h": sub.m_h, "human.b_h": sub.b_h})


def _simulate(scen: list[Scenario], rs: list[Any] | None):
    """Final states, window metrics and felt-force envelopes of the runs (module notes): one
    ideal batch (final states and metrics only, envelope ``None``), or one realistic batch
    recorded at the control period."""
    if rs is None:
        from aeroguide.sim import simulate_batch

        br = simulate_batch(scen, allow_unstable=True, allow_coarse_step=True)
        m = {n: np.asarray(br.metrics[n], float) for n in SIM_METRICS[:3] if n in br.metrics}
        return br.final_state, m, None
    from aeroguide.sim.realistic import simulate_realistic_batch
    from aeroguide.sim.realistic_result import RealisticRun

    batch = [
        RealisticRun(s, r.subject.build(s), r.realism()) for s, r in zip(scen, rs, strict=True)
    ]
    res = simulate_realistic_batch(
        batch, record_every=scen[0].sim.substeps, allow_unstable=True, allow_coarse_step=True
    )
    xf = np.array([np.asarray(r.final_state, float) for r in res])
    m = {n: np.array([float(r.metrics.get(n, np.nan)) for r in res]) for n in SIM_METRICS[:3]}
    n = min(len(r.t) for r in res)
    felt = np.array([np.hypot(*np.asarray(r.outputs["f_c"])[:n, :2].T) for r in res])
    env = force_envelope(res[0].t[:n], felt)
    m["force_amplitude"] = env[:, -1] if env.shape[1] else np.full(len(res), np.nan)
    m["node_rejected"] = np.array([float(r.node["rejected"]) for r in res])
    return xf, m, env


def _csv(smap: StabilityMap, f: IO[bytes]) -> None:
    rows = smap.rows()
    text = io.StringIO()
    w = csv.DictWriter(text, fieldnames=list(rows[0]), lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if isinstance(v, float) and math.isnan(v) else v) for k, v in r.items()})
    f.write(text.getvalue().encode())


def write_map(smap: StabilityMap, out_dir, *, overwrite: bool = False) -> dict[str, Any]:
    """Write :data:`FILES` into ``out_dir``, all or nothing (:func:`aeroguide.io.output.
    write_files`); name → path."""
    from aeroguide.plots.stability_map import plot_stability_map

    fig = plot_stability_map(smap)

    def png(f):
        fig.savefig(f, format="png", dpi=120)

    def js(f):
        f.write(json.dumps(smap.to_dict(), indent=1).encode())

    return write_files(
        out_dir,
        {"map.csv": lambda f: _csv(smap, f), "map.png": png, "map.json": js},
        overwrite=overwrite,
    )
