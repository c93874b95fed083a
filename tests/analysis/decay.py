"""Growth or decay rate of a simulated signal, for the linear-stability tests."""

from __future__ import annotations

import numpy as np


def envelope_rate(t: np.ndarray, e: np.ndarray, t1: float, t2: float, period: float) -> float:
    """Rate σ [1/s] of ``|e| ~ e^{σt}`` on ``[t1, t2]``: a line through the log of the maxima
    of ``|e|`` over consecutive windows of ``period`` [s] (one oscillation period, or a
    fraction of the time constant of a real mode)."""
    n = max(1, round(float(period / (t[1] - t[0]))))
    k = (t >= t1) & (t <= t2)
    tk, ek = t[k], np.abs(e[k])
    m = len(ek) // n
    env = ek[: m * n].reshape(m, n).max(axis=1)
    tc = tk[: m * n].reshape(m, n)[:, 0] + 0.5 * n * (t[1] - t[0])
    return float(np.polyfit(tc, np.log(env), 1)[0])


def shift_rate(t: np.ndarray, e: np.ndarray, t1: float, t2: float, period: float) -> float:
    """Rate σ [1/s] from ``e(t + P) ≈ e^{σP} e(t)`` on ``[t1, t2]`` (least squares), exact for
    one real mode (any P) or one complex pair (P its period)."""
    n = max(1, round(float(period / (t[1] - t[0]))))
    k = np.flatnonzero((t >= t1) & (t <= t2))
    a, b = e[k[:-n]], e[k[:-n] + n]
    return float(np.log(np.dot(a, b) / np.dot(a, a)) / (n * (t[1] - t[0])))
