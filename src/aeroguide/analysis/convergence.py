"""Has a steady-state metric settled over its window? A drift test with a noise allowance.

Each metric of :data:`~aeroguide.state.METRIC_NAMES` is a mean (or standard deviation, or
share) over the final window of a signal: the speed ‖v_H,xy‖, the felt force ‖f_c,xy‖, the
force error ‖γ_xy − f_c,xy‖, the slack indicator. :func:`check_convergence` cuts the window
into :data:`BLOCKS` equal blocks of samples, computes the metric on each block and fits a
straight line to the block values against the block mid-times. The metric has **not
converged** when both

- the fitted change over the window, ``drift = slope · W``, exceeds the tolerance
  ``RTOL · scale`` (1 %; ``scale``: the mean speed for the speed metrics, the larger of the
  mean ‖γ_xy‖ and the mean ‖f_c,xy‖ for the force metrics, 1 for the slack share; floored at
  :data:`SPEED_FLOOR` / :data:`FORCE_FLOOR`), and
- the drift is significant against the scatter of the blocks about the line:
  ``|drift| > Z · SE(drift)`` with ``SE`` the standard error of the fitted slope times W
  (Z = 3), so that sensor noise, gait ripple and stop-and-go cycles do not read as drift.

Before the block means, the strongest periodic component of the signal (the gait ripple of
a reactive subject, a stop-and-go cycle) is removed by a centred moving average over one of
its periods, when it stands out as a spectral line (:func:`_deripple`): a block that holds a
fraction of a cycle keeps part of it, and when the block length is close to a multiple of the
period these remainders form a slow alias across the blocks (a 20 % ripple at 0.49 Hz in 8 s
blocks: ±1 % of the mean, the tolerance) that a straight line would read as drift. Standard
deviations are taken on the raw signal.

A standard deviation is also marked unsettled when its mean is (a drifting window inflates
it). At 1 % and with a window at least as long as the slowest time constant, the window mean
of an exponential approach is within 1 % of its limit once the test passes (the mean lags
the end value by about ``drift · τ / W``); a window much shorter than the slowest time
constant can pass while the mean is still off (``aeroguide analyze`` gives τ).

When the test fails, the time still needed comes from an exponential fit of the approach: the
metric on the three thirds of the window, ``m₁, m₂, m₃``, with ratio ``r = (m₃−m₂)/(m₂−m₁)``
in (0, 1) and a curvature ``m₃ − 2m₂ + m₁`` that stands out of the block scatter (Z standard
errors), gives ``τ = (W/3) / ln(1/r)`` (Aitken's extrapolation); failing that (noise, a linear
drift, an oscillation), a time constant given by the caller (e.g. the closed form of
:mod:`aeroguide.analysis.settling`). The drift over a window of fixed length decays like
``e^{−t/τ}``, so the test passes after about ``τ ln(|drift| / tolerance)`` more seconds.

Examples
--------
>>> import numpy as np
>>> t = np.linspace(0.0, 60.0, 6001)
>>> v = np.zeros((t.size, 3)); v[:, 0] = 0.1 * (1 - np.exp(-t / 25.0))
>>> f = np.zeros((t.size, 3)); f[:, 0] = 3.0 * (1 - np.exp(-t / 25.0)); f[:, 2] = 5.0
>>> g = np.tile([3.0, 0.0, 5.0], (t.size, 1))
>>> rep = check_convergence(t, v, f, g)
>>> rep.converged, rep["cable_force_planar_mean"].converged
(False, False)
>>> c = rep["cable_force_planar_mean"]
>>> round(c.drift, 2), round(c.rate, 3), c.tolerance, round(c.tau), round(c.time_needed)
(0.62, 0.021, 0.03, 25, 75)
>>> c.describe()[:64]
'cable_force_planar_mean drifts by +0.62 N over the 30 s window ('

"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from aeroguide.analysis.metrics import _times, _vectors
from aeroguide.state import METRIC_NAMES

__all__ = [
    "BLOCKS",
    "FORCE_FLOOR",
    "RTOL",
    "SPEED_FLOOR",
    "ConvergenceReport",
    "MetricConvergence",
    "Z",
    "check_convergence",
    "metric_scales",
]

BLOCKS = 10
"""Blocks of the window for the trend fit."""
RTOL = 0.01
"""Tolerated drift over the window, relative to the metric's scale."""
Z = 3.0
"""Significance of the drift against the block scatter (in standard errors)."""
SPEED_FLOOR = 0.01
"""Smallest speed scale [m/s] (tolerance ≥ 0.1 mm/s)."""
FORCE_FLOOR = 0.1
"""Smallest force scale [N] (tolerance ≥ 1 mN)."""
LINE = 10.0
"""A spectral line of a ripple stands this many times above the median amplitude."""

_UNITS = {
    "human_speed_mean": "m/s",
    "human_speed_std": "m/s",
    "cable_force_planar_mean": "N",
    "force_error_mean": "N",
    "force_error_std": "N",
    "slack_fraction": "",
}


@dataclass(frozen=True)
class MetricConvergence:
    """Verdict of the drift test on one metric (see the module notes).

    Attributes
    ----------
    metric : str
    converged : bool
    drift : float
        Change of the fitted line over the window [metric's unit].
    rate : float
        Its slope [unit/s].
    tolerance : float
        ``RTOL · scale`` [unit].
    noise : float
        ``Z · SE(drift)`` [unit].
    window : float
        Window length [s].
    unit : str
    tau : float or None
        Estimated time constant of the approach [s], when unsettled and estimable.
    time_needed : float or None
        Estimated further run time until the test passes [s].
    via_mean : bool
        A standard deviation marked unsettled because its mean drifts.
    """

    metric: str
    converged: bool
    drift: float
    rate: float
    tolerance: float
    noise: float
    window: float
    unit: str
    tau: float | None = None
    time_needed: float | None = None
    via_mean: bool = False

    def describe(self) -> str:
        """One line: what drifts, how fast, and the estimated time still needed."""
        u = f" {self.unit}" if self.unit else ""
        if self.converged:
            return f"{self.metric} settled (drift {self.drift:+.2g}{u} over {self.window:g} s)"
        if self.via_mean:
            mean = self.metric.replace("_std", "_mean")
            return f"{self.metric} is taken over a window in which {mean} still drifts"
        text = (
            f"{self.metric} drifts by {self.drift:+.2g}{u} over the {self.window:g} s window "
            f"({self.rate:+.2g}{u} per s, tolerance {self.tolerance:.2g}{u})"
        )
        if self.time_needed is not None:
            text += f"; about {self.time_needed:.0f} s more to settle (τ ≈ {self.tau:.2g} s)"
        else:
            text += "; time to settle unknown"
        return text


@dataclass(frozen=True)
class ConvergenceReport(Mapping[str, MetricConvergence]):
    """:class:`MetricConvergence` per metric name; ``report.converged`` for all of them."""

    checks: dict[str, MetricConvergence]

    def __getitem__(self, name: str) -> MetricConvergence:
        return self.checks[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self.checks)

    def __len__(self) -> int:
        return len(self.checks)

    @property
    def converged(self) -> bool:
        """Whether every metric passed."""
        return all(c.converged for c in self.checks.values())

    @property
    def flags(self) -> dict[str, bool]:
        """``{metric: converged}``."""
        return {k: c.converged for k, c in self.checks.items()}

    def warnings(self) -> list[str]:
        """``"unsettled: ..."`` lines, one per unsettled metric."""
        return [f"unsettled: {c.describe()}" for c in self.checks.values() if not c.converged]


def metric_scales(speed_mean, gamma_mean, felt_mean) -> dict[str, np.ndarray]:
    """The scale of each signal's tolerance ``RTOL · scale`` (see the module notes).

    Parameters
    ----------
    speed_mean, gamma_mean, felt_mean : float or array
        Window means of ‖v_H,xy‖ [m/s], ‖γ_xy‖ [N] and ‖f_c,xy‖ [N].

    Returns
    -------
    dict
        For ``human_speed``, ``cable_force_planar``, ``force_error`` and ``slack_fraction``
        (each metric uses the scale of its signal), elementwise for arrays.

    Examples
    --------
    >>> {k: float(v) for k, v in metric_scales(0.0, 3.0, 2.5).items()}
    {'human_speed': 0.01, 'cable_force_planar': 3.0, 'force_error': 3.0, 'slack_fraction': 1.0}
    """
    force = np.maximum(np.maximum(gamma_mean, felt_mean), FORCE_FLOOR)
    return {
        "human_speed": np.maximum(speed_mean, SPEED_FLOOR),
        "cable_force_planar": force,
        "force_error": force,
        "slack_fraction": np.ones_like(force),
    }


def _line(centers: np.ndarray, values: np.ndarray) -> tuple[float, float, float]:
    """Least-squares slope and its standard error; the blocks' scatter about a parabola
    (noise without the smooth trend, for the curvature test)."""
    c = centers - centers.mean()
    sxx = float(c @ c)
    slope = float(c @ (values - values.mean())) / sxx
    resid = values - values.mean() - slope * c
    se = math.sqrt(float(resid @ resid) / max(values.size - 2, 1) / sxx)
    quad = values - np.polyval(np.polyfit(c, values, 2), c)
    return slope, se, math.sqrt(float(quad @ quad) / max(values.size - 3, 1))


def _deripple(ts: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(times, x)`` with the strongest periodic component removed, if one stands out.

    Block means of a ripple (gait, stop-and-go) keep a fraction of a cycle each; when the
    block length is close to a multiple of the period, that remainder turns into a slow alias
    across the blocks that reads as drift. A centred moving average over one period of the
    strongest spectral line (a local maximum of the amplitude spectrum of the linearly
    detrended signal, at least :data:`LINE` times its median, with at least one period per
    block) cancels that line and its harmonics and leaves a linear trend unchanged; the
    filtered signal is half a period shorter at each end. Without such a line (or with
    non-uniform samples; a shorter last interval, as recorded at the end of a run, is fine)
    ``x`` is returned unchanged.
    """
    n = x.size
    steps = np.diff(ts)
    dt = float(np.median(steps))
    if not np.allclose(steps[:-1], dt, rtol=1e-6, atol=1e-9 * max(1.0, abs(ts[-1]))):
        return ts, x
    c = ts - ts.mean()
    amp = np.abs(np.fft.rfft(x - x.mean() - c * (float(c @ (x - x.mean())) / float(c @ c))))
    freq = np.fft.rfftfreq(n, dt)
    lo = int(np.searchsorted(freq, BLOCKS / (n * dt)))
    if lo < 1 or amp.size - lo < 3:
        return ts, x
    k = lo + int(np.argmax(amp[lo:]))
    if not (lo < k < amp.size - 1 and amp[k] > LINE * np.median(amp[lo:])):
        return ts, x
    a, b, g = amp[k - 1], amp[k], amp[k + 1]
    curv = a - 2.0 * b + g  # < 0 at a strict maximum: parabolic interpolation of the line
    peak = k + 0.5 * (a - g) / curv if curv < 0.0 else float(k)
    period = round(n / peak)
    if period < 2 or n - period + 1 < 2 * BLOCKS:
        return ts, x
    smooth = np.convolve(x, np.ones(period) / period, mode="valid")
    return ts[(period - 1) // 2 : (period - 1) // 2 + smooth.size], smooth


def _tau_from_thirds(thirds: list[float], w: float, scatter: float) -> float | None:
    """τ of a geometric sequence of third-means, if its curvature stands out of the block
    scatter about a parabola (a third averages BLOCKS/3 blocks; m₃ − 2m₂ + m₁ has √6 times
    its error)."""
    d1, d2 = thirds[1] - thirds[0], thirds[2] - thirds[1]
    if abs(d1 - d2) <= Z * math.sqrt(6.0 * 3.0 / BLOCKS) * scatter:
        return None
    r = d2 / d1
    return (w / 3.0) / math.log(1.0 / r) if 0.0 < r < 1.0 else None


def check_convergence(
    t: ArrayLike,
    v_h: ArrayLike,
    f_c: ArrayLike,
    gamma: ArrayLike,
    tension: ArrayLike | None = None,
    window: float | None = None,
    tau: float | None = None,
) -> ConvergenceReport:
    """Drift test of every steady-state metric over its window (see the module notes).

    Parameters
    ----------
    t, v_h, f_c, gamma, tension, window
        As in :func:`aeroguide.analysis.metrics.steady_metrics` (the same samples).
    tau : float, optional
        Fallback time constant [s] for the estimate of the time still needed.

    Returns
    -------
    ConvergenceReport

    Raises
    ------
    ValueError
        For inconsistent inputs, or fewer than ``2 · BLOCKS`` samples in the window.
    """
    tt = _times(t)
    n = tt.size
    v, f, g = _vectors("v_h", v_h, n), _vectors("f_c", f_c, n), _vectors("gamma", gamma, n)
    ten = np.linalg.norm(f, axis=1) if tension is None else np.asarray(tension, dtype=float)
    if ten.shape != (n,):
        raise ValueError(f"tension must have shape ({n},), got {ten.shape}")
    w = 0.5 * (tt[-1] - tt[0]) if window is None else float(window)
    sel = tt >= tt[-1] - w - 1e-9 * max(1.0, abs(tt[-1]))
    if np.count_nonzero(sel) < 2 * BLOCKS:
        raise ValueError(
            f"the window holds {np.count_nonzero(sel)} samples; the convergence check needs "
            f"at least {2 * BLOCKS}"
        )
    ts = tt[sel]
    felt = np.hypot(f[sel, 0], f[sel, 1])
    signals = {
        "human_speed": np.hypot(v[sel, 0], v[sel, 1]),
        "cable_force_planar": felt,
        "force_error": np.hypot(g[sel, 0] - f[sel, 0], g[sel, 1] - f[sel, 1]),
        "slack_fraction": (ten[sel] <= 0.0).astype(float),
    }
    scale_of = metric_scales(
        signals["human_speed"].mean(), np.hypot(g[sel, 0], g[sel, 1]).mean(), felt.mean()
    )
    scales = {k: float(v) for k, v in scale_of.items()}
    span = float(ts[-1] - ts[0])
    blocks = np.array_split(np.arange(ts.size), BLOCKS)
    thirds = np.array_split(np.arange(ts.size), 3)
    centers = np.array([ts[b].mean() for b in blocks])
    checks: dict[str, MetricConvergence] = {}
    for name in METRIC_NAMES:
        base = name.removesuffix("_mean").removesuffix("_std")
        x = signals[base]
        stat = np.std if name.endswith("_std") else np.mean
        if name.endswith("_std"):
            slope, se, scatter = _line(centers, np.array([stat(x[b]) for b in blocks]))
        else:
            tm, xm = _deripple(ts, x)
            bm = np.array_split(np.arange(tm.size), BLOCKS)
            slope, se, scatter = _line(np.array([tm[b].mean() for b in bm]),
                                       np.array([xm[b].mean() for b in bm]))  # fmt: skip
        drift, noise = slope * span, Z * se * span
        tol = RTOL * scales[base]
        ok = not (abs(drift) > tol and abs(drift) > noise)
        via_mean = False
        if ok and name.endswith("_std") and not checks[base + "_mean"].converged:
            ok, via_mean = False, True
        tau_m = time_needed = None
        if not ok and not via_mean:
            thirds_m = [float(stat(x[i])) for i in thirds]
            tau_m = _tau_from_thirds(thirds_m, span, scatter) or tau
            if tau_m is not None and math.isfinite(tau_m):
                time_needed = tau_m * math.log(abs(drift) / tol)
            else:
                tau_m = None
        checks[name] = MetricConvergence(
            name, ok, drift, slope, tol, noise, w, _UNITS[name], tau_m, time_needed, via_mean
        )
    return ConvergenceReport(checks)
