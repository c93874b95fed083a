"""Guidance metrics on any sampled arrays: simulations, sensor logs, bags.

:func:`steady_metrics` computes :data:`METRIC_NAMES` (those of :mod:`aeroguide.sim.result`)
with the same definitions as the compiled simulator (means over the samples of the final
window), so that a simulation, a recorded experiment and a bag are scored alike.
:func:`stop_and_go_cycles` counts the walking → stopped → walking cycles that the paper
describes under Γ at high speed (section EXPERIMENTAL VALIDATION: the cable goes slack and the
human waits for tension), and :func:`near_zero_force_fraction` the share of samples with almost
no planar guidance force.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from aeroguide.analysis.metric_sums import finalise, sample_sums
from aeroguide.state import METRIC_NAMES

__all__ = [
    "GO_ABOVE",
    "METRIC_NAMES",
    "MIN_STOP_DURATION",
    "STOP_BELOW",
    "near_zero_force_fraction",
    "steady_metrics",
    "stop_and_go_cycles",
    "stop_intervals",
]


STOP_BELOW = 0.02
"""Default speed below which the human counts as stopped [m/s]."""
GO_ABOVE = 0.05
"""Default speed above which the human counts as walking again [m/s] (hysteresis; below the
slowest average speed of the experiments, 0.075 m/s, Table ``tab:damping_summary``)."""
MIN_STOP_DURATION = 0.3
"""Default shortest stop [s]: from the first to the last sample below ``STOP_BELOW``."""


def _vectors(name: str, a: ArrayLike, n: int) -> np.ndarray:
    arr = np.asarray(a, dtype=float)
    if arr.ndim != 2 or arr.shape[0] != n or arr.shape[1] not in (2, 3):
        raise ValueError(f"{name} must have shape ({n}, 2) or ({n}, 3), got {arr.shape}")
    return arr


def _times(t: ArrayLike) -> np.ndarray:
    tt = np.asarray(t, dtype=float)
    if tt.ndim != 1 or tt.size == 0:
        raise ValueError(f"t must be a non-empty 1-D array of times [s], got shape {tt.shape}")
    if not np.all(np.isfinite(tt)) or np.any(np.diff(tt) < 0):
        raise ValueError("t must be finite and non-decreasing")
    return tt


def steady_metrics(
    t: ArrayLike,
    v_h: ArrayLike,
    f_c: ArrayLike,
    gamma: ArrayLike,
    tension: ArrayLike | None = None,
    window: float | None = None,
) -> dict[str, float]:
    """Steady-state metrics :data:`METRIC_NAMES` over a final window.

    Means and (population) standard deviations over the samples with
    ``t ≥ t_end − window`` (``t_end = t[-1]``) of:

    - ``human_speed_mean`` / ``_std``: ‖v_H,xy‖ [m/s];
    - ``cable_force_planar_mean``: ‖f_c,xy‖, the planar force the human feels [N];
    - ``force_error_mean`` / ``_std``: ‖γ_xy − f_c,xy‖ [N];
    - ``slack_fraction``: share of samples with zero tension.

    The sums of these samples are finalised by the metrics table
    (:mod:`aeroguide.analysis.metric_sums`), as in every simulator: for a simulation recorded
    every physics step (``sim.record_every = 1``) these equal ``SimResult.metrics`` to
    round-off. Means are over samples: for unevenly sampled logs, resample first
    if time means are wanted.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times [s], non-decreasing.
    v_h : array_like, shape (n, 2) or (n, 3)
        Human velocity [m/s]; only x, y are used.
    f_c : array_like, shape (n, 2) or (n, 3)
        Cable force on the human [N] (a force sensor's reading in the world frame).
    gamma : array_like, shape (n, 2) or (n, 3)
        Desired (saturated) guidance force γ [N].
    tension : array_like, shape (n,), optional
        Cable tension [N]; slack where it is ≤ 0. Default: ‖f_c‖ (needs 3-D f_c).
    window : float, optional
        Length of the final window [s], > 0; default half the time span.

    Returns
    -------
    dict of str to float

    Raises
    ------
    ValueError
        For inconsistent shapes, a non-monotonic ``t`` or a non-positive window.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 1.0, 11)
    >>> v = np.tile([0.1, 0.0, 0.0], (11, 1)); f = np.tile([2.0, 0.0, 5.0], (11, 1))
    >>> g = np.tile([3.0, 0.0, 5.0], (11, 1))
    >>> m = steady_metrics(t, v, f, g, window=0.5)
    >>> m["human_speed_mean"], m["force_error_mean"], m["slack_fraction"]
    (0.1, 1.0, 0.0)
    """
    tt = _times(t)
    n = tt.size
    v = _vectors("v_h", v_h, n)
    f = _vectors("f_c", f_c, n)
    g = _vectors("gamma", gamma, n)
    if tension is None:
        if f.shape[1] != 3:
            raise ValueError("tension is needed when f_c is planar (shape (n, 2))")
        ten = np.linalg.norm(f, axis=1)
    else:
        ten = np.asarray(tension, dtype=float)
        if ten.shape != (n,):
            raise ValueError(f"tension must have shape ({n},), got {ten.shape}")
    span = tt[-1] - tt[0]
    w = 0.5 * span if window is None else float(window)
    if not (np.isfinite(w) and (w > 0 or (window is None and span == 0))):
        raise ValueError(f"window must be finite and > 0 [s], got {window}")
    tol = 1e-9 * max(1.0, abs(tt[-1]))
    sel = tt >= tt[-1] - w - tol
    sums = sample_sums(
        speed=np.hypot(v[sel, 0], v[sel, 1]),
        force=np.hypot(f[sel, 0], f[sel, 1]),
        err=np.hypot(g[sel, 0] - f[sel, 0], g[sel, 1] - f[sel, 1]),
        slack=ten[sel] <= 0.0,
    )
    return finalise(sums, METRIC_NAMES)


def _stop_episodes(
    t: np.ndarray, speed: np.ndarray, stop_below: float, go_above: float, min_duration: float
) -> list[tuple[int, int, bool]]:
    """Stops as (first index below, last index below, bracketed by walking)."""
    # Hysteresis mode: 1 walking (> go_above), 0 stopped (< stop_below), else keep the last.
    raw = np.where(speed > go_above, 1, np.where(speed < stop_below, 0, -1))
    known = raw >= 0
    idx = np.where(known, np.arange(raw.size), -1)
    np.maximum.accumulate(idx, out=idx)
    mode = np.where(idx >= 0, raw[np.maximum(idx, 0)], -1)
    stopped = (mode == 0).astype(np.int8)
    edges = np.diff(np.concatenate([[0], stopped, [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)  # ends exclusive
    out = []
    below = speed < stop_below
    for a, b in zip(starts, ends, strict=True):
        inside = np.flatnonzero(below[a:b])
        first, last = a + inside[0], a + inside[-1]
        if t[last] - t[first] < min_duration:
            continue
        walked_before = a > 0 and mode[a - 1] == 1
        walks_after = b < speed.size and mode[b] == 1
        out.append((int(first), int(last), bool(walked_before and walks_after)))
    return out


def _check_speed(t: ArrayLike, speed: ArrayLike, stop_below, go_above, min_stop_duration):
    tt = _times(t)
    s = np.asarray(speed, dtype=float)
    if s.shape != tt.shape:
        raise ValueError(
            f"speed must be a 1-D array like t, shape {tt.shape}, got {s.shape} "
            "(pass a speed, e.g. numpy.hypot(v[:, 0], v[:, 1]), not a velocity)"
        )
    if not 0.0 < stop_below < go_above:
        raise ValueError(
            f"thresholds must satisfy 0 < stop_below < go_above, got stop_below = "
            f"{stop_below}, go_above = {go_above} [m/s]"
        )
    if not min_stop_duration >= 0.0:
        raise ValueError(f"min_stop_duration must be ≥ 0 [s], got {min_stop_duration}")
    return tt, s


def stop_intervals(
    t: ArrayLike,
    speed: ArrayLike,
    stop_below: float = STOP_BELOW,
    go_above: float = GO_ABOVE,
    min_stop_duration: float = MIN_STOP_DURATION,
) -> np.ndarray:
    """Stops of a walk, as ``[t_first, t_last]`` rows [s], shape (k, 2).

    With hysteresis, the human switches to *stopped* when the speed falls below
    ``stop_below`` and back to *walking* when it exceeds ``go_above``; in between the mode is
    kept. A stopped episode counts as a stop when the time from its first to its last sample
    below ``stop_below`` is at least ``min_stop_duration``.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times [s], non-decreasing.
    speed : array_like, shape (n,)
        Planar human speed ‖v_H,xy‖ [m/s].
    stop_below, go_above : float
        Hysteresis thresholds [m/s], ``0 < stop_below < go_above``.
    min_stop_duration : float
        Shortest stop [s].

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(0.0, 3.0, 0.1)
    >>> v = np.where((t > 1.0) & (t < 2.0), 0.0, 0.1)
    >>> stop_intervals(t, v).round(6).tolist()
    [[1.1, 1.9]]
    """
    tt, s = _check_speed(t, speed, stop_below, go_above, min_stop_duration)
    eps = _stop_episodes(tt, s, stop_below, go_above, min_stop_duration)
    return np.array([[tt[a], tt[b]] for a, b, _ in eps], dtype=float).reshape(-1, 2)


def stop_and_go_cycles(
    t: ArrayLike,
    speed: ArrayLike,
    stop_below: float = STOP_BELOW,
    go_above: float = GO_ABOVE,
    min_stop_duration: float = MIN_STOP_DURATION,
) -> int:
    """Number of walking → stopped → walking cycles (stops of :func:`stop_intervals` that are
    preceded and followed by walking).

    A stop at the start (before the first walk) or at the end (the human never walks again)
    is not a cycle.

    Parameters
    ----------
    t, speed, stop_below, go_above, min_stop_duration
        As in :func:`stop_intervals`.

    Returns
    -------
    int

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(0.0, 10.0, 0.01)
    >>> v = np.full(t.size, 0.1)
    >>> v[(t < 1.0) | ((t > 3.0) & (t < 4.0)) | ((t > 6.0) & (t < 6.1)) | (t > 9.0)] = 0.0
    >>> stop_and_go_cycles(t, v), len(stop_intervals(t, v))  # the 0.1 s dip is no stop
    (1, 3)
    """
    tt, s = _check_speed(t, speed, stop_below, go_above, min_stop_duration)
    eps = _stop_episodes(tt, s, stop_below, go_above, min_stop_duration)
    return sum(1 for _, _, cycle in eps if cycle)


def near_zero_force_fraction(f_c_xy_norm: ArrayLike, threshold: float) -> float:
    """Share of samples whose planar cable force ``‖f_c,xy‖`` is below ``threshold`` [N].

    The extreme case of the paper's remark on Γ: the felt force gets close to zero and the
    human stops until tension is re-established (section PROBLEM FORMULATION AND ANALYSIS).

    Parameters
    ----------
    f_c_xy_norm : array_like, shape (n,)
        ‖f_c,xy‖ per sample [N], ≥ 0.
    threshold : float
        Force [N], > 0; samples with ``‖f_c,xy‖ < threshold`` count.

    Examples
    --------
    >>> near_zero_force_fraction([0.0, 0.05, 1.0, 2.0], threshold=0.1)
    0.5
    """
    f = np.asarray(f_c_xy_norm, dtype=float)
    if f.ndim != 1 or f.size == 0:
        raise ValueError(
            f"f_c_xy_norm must be a non-empty 1-D array of norms [N], got shape {f.shape}"
        )
    if not (np.isfinite(threshold) and threshold > 0):
        raise ValueError(f"threshold must be finite and > 0 [N], got {threshold}")
    return float(np.mean(f < threshold))
