"""The numerics of the metrics table (:mod:`aeroguide.metrics_table`): running sums,
the one inlinable accumulator and the one finalisation.

:data:`SUMS` is the layout of the sums every simulator keeps (the first fields of each one's
sums array); :func:`sample_terms` gives one sample's terms in that order and is called by the
compiled loops (``sim.kernel``, ``sim.lanes``, ``sim.realistic_kernel``, ``sim.plant``);
:func:`sample_sums` gives the same sums from arrays of samples; :func:`finalise` turns sums,
floats or arrays of them (a batch), into metrics by each metric's ``kind`` in the table.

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
from collections.abc import Iterable, Mapping

import numpy as np

from aeroguide._jit import inner, unrolled_stores
from aeroguide.layout import Layout
from aeroguide.metrics_table import METRICS, Metric

__all__ = [
    "N_SUMS",
    "SUMS",
    "add_sums",
    "add_terms",
    "finalise",
    "sample_sums",
    "sample_terms",
    "store_sums",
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
the table and laid out by it."""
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


store_sums = unrolled_stores("store_sums", "acc, j, o, sums", "acc[j, o + {i}] = sums[{i}]", N_SUMS)
"""``acc[j, o:o + 7] = sums`` (a tuple of :data:`SUMS`), unrolled."""
add_sums = unrolled_stores("add_sums", "acc, j, o, terms", "acc[j, o + {i}] += terms[{i}]", N_SUMS)
"""``acc[j, o:o + 7] += terms`` (a tuple of :data:`SUMS`), unrolled."""


Sums = Mapping[str, "np.ndarray | float"]


def _finalise(m: Metric, a: Sums) -> np.ndarray:
    if m.kind == "events":
        raise KeyError(f"metric {m.name!r} is an event count, not finalised from running sums")
    n, x = (np.asarray(a[f], dtype=float) for f in m.sums[:2])
    with np.errstate(divide="ignore", invalid="ignore"):
        if m.kind == "mean":
            return x / n
        if m.kind == "std":
            mean = x / n
            return np.sqrt(np.maximum(np.asarray(a[m.sums[2]], dtype=float) / n - mean * mean, 0))
        if m.kind == "rms":
            return np.where(n > 0, np.sqrt(x / n), np.nan)
        if m.kind == "count":
            return x
    raise ValueError(f"metric {m.name!r}: unknown kind {m.kind!r}")


def finalise(sums: Sums, names: Iterable[str] | None = None) -> dict[str, float | np.ndarray]:
    """Metrics ``names`` of :data:`aeroguide.metrics_table.METRICS` (default: every one whose
    sums are given) from running sums, by each metric's ``kind``.

    Scalar sums give floats; arrays of sums (a batch) give arrays of the same shape.
    """
    if names is None:
        names = [k for k, m in METRICS.items() if m.sums and all(f in sums for f in m.sums)]
    out: dict[str, float | np.ndarray] = {}
    for name in names:
        v = _finalise(METRICS[name], sums)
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
