"""The one table of steady-state metrics: name, unit, definition, sums, finalisation.

Every metric a simulator, the SIL plant or the bag evaluator reports is declared once in
:data:`METRICS`: its name (a public JSON key), unit, definition, the running sums over the
metrics window it needs (fields of :data:`SUMS` or of a simulator's extra sums) and its
finalisation from those sums. A metric is computed in two steps everywhere:

1. **accumulation**, once per physics-step sample of the window: the compiled loops (single
   run ``sim.kernel``, SIMD batch ``sim.lanes``, realistic ``sim.realistic_kernel``) call the
   inlinable :func:`sample_terms` (one sample's terms in :data:`SUMS` order) and add them to
   their running sums (:func:`add_terms`); arrays of samples (a recorded trajectory, the SIL
   plant's log, a bag) give the same sums through :func:`sample_sums`;
2. **finalisation**, once: :func:`finalise` turns sums into metrics, for floats or arrays of
   sums (a batch).

So a simulation recorded every physics step and scored from its arrays
(:func:`aeroguide.analysis.metrics.steady_metrics`) gives its own metrics to round-off.
``stop_and_go_cycles`` is an event count on the recorded speed, not a running sum
(:func:`aeroguide.analysis.metrics.stop_and_go_cycles`); it is listed here for its unit and
definition, with ``sums = ()``.

Examples
--------
>>> import numpy as np
>>> speed = np.array([0.1, 0.3]); force = np.array([2.0, 2.0]); err = np.array([1.0, 0.0])
>>> m = finalise(sample_sums(speed=speed, force=force, err=err, tension=np.array([5.0, 0.0])))
>>> round(m["human_speed_mean"], 12), round(m["human_speed_std"], 12), m["slack_fraction"]
(0.2, 0.1, 0.5)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from aeroguide._jit import inner
from aeroguide.layout import Layout

__all__ = [
    "METRICS",
    "SUMS",
    "Metric",
    "add_terms",
    "finalise",
    "info",
    "markdown_table",
    "sample_sums",
    "sample_terms",
    "sums_of",
]

SUMS = Layout(
    "metric_sums",
    [
        ("n", 1),  # samples in the window
        ("speed", 1),  # Σ ‖v_H,xy‖
        ("speed2", 1),  # Σ ‖v_H,xy‖²
        ("force", 1),  # Σ ‖f_c,xy‖
        ("err", 1),  # Σ ‖γ_xy − f_c,xy‖
        ("err2", 1),  # Σ ‖γ_xy − f_c,xy‖²
        ("slack", 1),  # samples with zero tension
    ],
)
"""The running sums every simulator keeps, in this order (the first fields of each
simulator's sums layout); :func:`sample_terms` returns one sample's terms in this order.
Sums only the realistic simulator keeps (``near``, ``track``, ``verr2``, ``nve``) are named in
:data:`METRICS` and laid out by it."""
N_SUMS = SUMS.size


@inner
def sample_terms(vx, vy, fx, fy, gx, gy, tension):
    """One sample's terms of :data:`SUMS`: ``(1, ‖v‖, ‖v‖², ‖f‖, ‖γ−f‖, ‖γ−f‖², slack)``.

    ``vx, vy`` human velocity [m/s], ``fx, fy`` cable force on the human [N], ``gx, gy`` the
    desired (saturated) guidance force γ [N], all planar; ``tension`` [N], slack when zero.
    """
    speed2 = vx * vx + vy * vy
    ex = gx - fx
    ey = gy - fy
    err2 = ex * ex + ey * ey
    force = math.sqrt(fx * fx + fy * fy)
    slack = 1.0 if tension == 0.0 else 0.0
    return (1.0, math.sqrt(speed2), speed2, force, math.sqrt(err2), err2, slack)


@inner
def add_terms(sums, terms):
    """``sums + terms`` field by field (7-tuples in :data:`SUMS` order)."""
    return (
        sums[0] + terms[0],
        sums[1] + terms[1],
        sums[2] + terms[2],
        sums[3] + terms[3],
        sums[4] + terms[4],
        sums[5] + terms[5],
        sums[6] + terms[6],
    )


Sums = Mapping[str, "np.ndarray | float"]


def _mean(s: str) -> Callable[[Sums], np.ndarray]:
    return lambda a: np.asarray(a[s], dtype=float) / a["n"]


def _std(s: str, s2: str) -> Callable[[Sums], np.ndarray]:
    def f(a: Sums) -> np.ndarray:
        m = np.asarray(a[s], dtype=float) / a["n"]
        return np.sqrt(np.maximum(np.asarray(a[s2], dtype=float) / a["n"] - m * m, 0.0))

    return f


def _rms(a: Sums) -> np.ndarray:
    nve = np.asarray(a["nve"], dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(nve > 0, np.sqrt(np.asarray(a["verr2"], dtype=float) / nve), np.nan)


@dataclass(frozen=True)
class Metric:
    """One steady-state metric over the final window ``sim.window``.

    Attributes
    ----------
    name : str
        Key in every metrics dict and JSON output.
    unit : str
        SI unit (``1`` for shares and counts).
    short : str
        A few words, for tables (``--help``, CLI output).
    definition : str
        The definition over the window's physics-step samples ``t_k ≥ T − window``.
    sums : tuple of str
        Running sums it is finalised from (empty: not a running sum).
    finalise : callable or None
        ``finalise(sums)`` from a mapping of sums (floats or arrays) to the metric.
    """

    name: str
    unit: str
    short: str
    definition: str
    sums: tuple[str, ...]
    finalise: Callable[[Sums], np.ndarray] | None


METRICS: dict[str, Metric] = {
    m.name: m
    for m in (
        Metric("human_speed_mean", "m/s", "mean ‖v_H,xy‖",
               "mean of the human's planar speed ‖v_H,xy‖",
               ("n", "speed"), _mean("speed")),
        Metric("human_speed_std", "m/s", "std ‖v_H,xy‖",
               "population standard deviation of ‖v_H,xy‖",
               ("n", "speed", "speed2"), _std("speed", "speed2")),
        Metric("cable_force_planar_mean", "N", "mean ‖f_c,xy‖",
               "mean planar cable force the human feels, ‖f_c,xy‖ (eqn:cable)",
               ("n", "force"), _mean("force")),
        Metric("force_error_mean", "N", "mean ‖γ_xy−f_c,xy‖",
               "mean gap between the desired (saturated) guidance force γ and the felt one, "
               "‖γ_xy − f_c,xy‖",
               ("n", "err"), _mean("err")),
        Metric("force_error_std", "N", "std ‖γ_xy−f_c,xy‖",
               "population standard deviation of ‖γ_xy − f_c,xy‖",
               ("n", "err", "err2"), _std("err", "err2")),
        Metric("slack_fraction", "1", "slack time share",
               "share of samples with zero cable tension (‖l_c‖ ≤ l̄_c)",
               ("n", "slack"), _mean("slack")),
        Metric("near_zero_force_fraction", "1", "share ‖f_c,xy‖ < f_near",
               "share of samples with ‖f_c,xy‖ < f_near (realism.f_near, default 0.3 N)",
               ("n", "near"), _mean("near")),
        Metric("stop_and_go_cycles", "1", "stop-and-go cycles",
               "walking → stopped → walking cycles of the human's planar speed (hysteresis "
               "0.02 / 0.05 m/s, stops ≥ 0.3 s; analysis.metrics.stop_and_go_cycles)",
               (), None),
        Metric("tracking_error_mean", "m", "mean ‖p_V − p_ref‖",
               "mean distance of the vehicle from its target p_ref (set-point plus the δ "
               "rendering error)",
               ("n", "track"), _mean("track")),
        Metric("velocity_estimate_rmse", "m/s", "RMS error of v̂_H,xy",
               "RMS of the planar error of the v_H the law reads, over the samples at which "
               "the node had an estimate (NaN without one)",
               ("nve", "verr2"), _rms),
    )
}  # fmt: skip
"""Every metric, by name, in report order."""

STEADY = tuple(METRICS)[:6]
"""The six metrics of every simulator (``aeroguide.state.METRIC_NAMES``)."""


def finalise(sums: Sums, names: Iterable[str] | None = None) -> dict[str, float | np.ndarray]:
    """Metrics ``names`` (default: every one whose sums are given) from running sums.

    Scalar sums give floats; arrays of sums (a batch) give arrays of the same shape.
    Metrics without a running sum (``stop_and_go_cycles``) are not produced here.
    """
    if names is None:
        names = [n for n, m in METRICS.items() if m.sums and all(s in sums for s in m.sums)]
    out: dict[str, float | np.ndarray] = {}
    for name in names:
        m = METRICS[name]
        if m.finalise is None:
            raise KeyError(f"metric {name!r} is not finalised from running sums")
        v = m.finalise(sums)
        out[name] = float(v) if np.ndim(v) == 0 else v
    return out


def sums_of(acc: np.ndarray, offsets: Mapping[str, int] | Layout) -> dict[str, np.ndarray]:
    """The named sums of an array of sums (last axis), from a layout or ``{name: offset}``."""
    acc = np.asarray(acc, dtype=float)
    if isinstance(offsets, Layout):
        offsets = {f: offsets.offset(f) for f, _ in offsets.fields}
    return {f: acc[..., o] for f, o in offsets.items()}


def sample_sums(
    *,
    speed: np.ndarray | None = None,
    force: np.ndarray | None = None,
    err: np.ndarray | None = None,
    tension: np.ndarray | None = None,
    slack: np.ndarray | None = None,
    near: np.ndarray | None = None,
) -> dict[str, float]:
    """Running sums of arrays of samples (the array form of :func:`sample_terms`).

    ``speed`` ‖v_H,xy‖ [m/s], ``force`` ‖f_c,xy‖ [N], ``err`` ‖γ_xy − f_c,xy‖ [N] and either
    ``tension`` [N] (slack where zero) or a boolean ``slack``; ``near`` a boolean per sample.
    All given arrays have one length, the sample count ``n``; sums of missing ones are absent.
    """
    given = {"speed": speed, "force": force, "err": err, "tension": tension, "slack": slack}
    given["near"] = near
    arrays = {k: np.asarray(v, dtype=float) for k, v in given.items() if v is not None}
    sizes = {a.shape for a in arrays.values()}
    if len(sizes) != 1 or len(next(iter(sizes))) != 1:
        raise ValueError(f"samples must be 1-D arrays of one length, got shapes {sizes}")
    out = {"n": float(next(iter(arrays.values())).size)}
    for k in ("speed", "err"):
        if k in arrays:
            out[k], out[k + "2"] = float(arrays[k].sum()), float((arrays[k] ** 2).sum())
    if "force" in arrays:
        out["force"] = float(arrays["force"].sum())
    if "tension" in arrays:
        out["slack"] = float(np.count_nonzero(arrays["tension"] == 0.0))
    if "slack" in arrays:
        out["slack"] = float(np.count_nonzero(arrays["slack"]))
    if "near" in arrays:
        out["near"] = float(np.count_nonzero(arrays["near"]))
    return out


def info(names: Iterable[str] | None = None) -> dict[str, tuple[str, str]]:
    """``{name: (unit, short meaning)}`` for the CLI's tables."""
    return {n: (METRICS[n].unit, METRICS[n].short) for n in (names or METRICS)}


def markdown_table() -> str:
    """The metrics table as markdown (rendered in ``docs/conventions.md``, "Metrics").

    A test checks that the docs hold this exact text.
    """
    rows = ["| metric | unit | definition | running sums |", "|---|---|---|---|"]
    for m in METRICS.values():
        sums = ", ".join(m.sums) if m.sums else "— (event count)"
        rows.append(f"| `{m.name}` | {m.unit} | {m.definition} | {sums} |")
    return "\n".join(rows) + "\n"
