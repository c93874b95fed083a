"""The linear-Gaussian model behind :mod:`aeroguide.estimation.kalman`, in textbook form.

Exact discretisation of a per-axis kinematic chain driven by continuous white noise
(``F``, ``Q``; elementwise functions usable from compiled code), the plain NumPy
``kf_predict``/``kf_update`` in filterpy notation (x, P, F, Q, H, R, K), and the steady state
from the discrete algebraic Riccati equation. These are the reference the compiled filter in
:mod:`aeroguide.estimation.kalman` is tested against.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy  # its submodules load on first use: a command that needs none skips ~1 s

from aeroguide._jit import inner
from aeroguide.estimation.base import check_positive

MODEL_CODES = {"cv": 2, "ca": 3}
"""State dimension per axis of each model."""


def _model_dim(model: str) -> int:
    if model not in MODEL_CODES:
        raise ValueError(f"model must be one of {sorted(MODEL_CODES)}, got {model!r}")
    return MODEL_CODES[model]


@inner
def _factorial(k):
    f = 1.0
    for i in range(2, k + 1):
        f *= i
    return f


@inner
def transition_entry(i, j, dt):
    """``F[i, j]`` of the kinematic chain over ``dt`` [s]."""
    return dt ** (j - i) / _factorial(j - i) if j >= i else 0.0


@inner
def noise_entry(i, j, n, dt, q):
    """``Q[i, j]`` for white noise of density ``q`` on the n-th derivative over ``dt`` [s]."""
    a = n - 1 - i
    b = n - 1 - j
    e = a + b + 1
    return q * dt**e / (e * _factorial(a) * _factorial(b))


def kf_transition(model: str, dt: float, q: float) -> tuple[np.ndarray, np.ndarray]:
    """``(F, Q)`` of one axis over ``dt`` [s] for white-noise density ``q``.

    Examples
    --------
    >>> F, Q = kf_transition("cv", 0.1, 2.0)
    >>> F.tolist(), Q.round(6).tolist()
    ([[1.0, 0.1], [0.0, 1.0]], [[0.000667, 0.01], [0.01, 0.2]])
    """
    n = _model_dim(model)
    dt = check_positive("dt", dt)
    F = np.array([[transition_entry(i, j, dt) for j in range(n)] for i in range(n)])
    Q = np.array([[noise_entry(i, j, n, dt, float(q)) for j in range(n)] for i in range(n)])
    return F, Q


def kf_predict(x, P, F, Q) -> tuple[np.ndarray, np.ndarray]:
    """Textbook predict ``x⁻ = F x``, ``P⁻ = F P Fᵀ + Q`` (NumPy reference, filterpy names).

    ``x`` has shape (n,) or (n, m) (one column per independent axis sharing ``P``).
    """
    F = np.asarray(F, dtype=float)
    return F @ np.asarray(x, dtype=float), F @ np.asarray(P, dtype=float) @ F.T + Q


def kf_update(x, P, z, H, R) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Textbook update (Joseph form); returns ``(x⁺, P⁺, K)`` (NumPy reference).

    ``S = H P Hᵀ + R``, ``K = P Hᵀ S⁻¹``, ``x⁺ = x + K (z − H x)``,
    ``P⁺ = (I − K H) P (I − K H)ᵀ + K R Kᵀ``. ``z`` has shape (k,) or (k, m) like ``x``.
    """
    x, P = np.asarray(x, dtype=float), np.asarray(P, dtype=float)
    H, R = np.atleast_2d(np.asarray(H, dtype=float)), np.atleast_2d(np.asarray(R, dtype=float))
    S = H @ P @ H.T + R
    K = np.linalg.solve(S.T, (P @ H.T).T).T
    L = np.eye(P.shape[0]) - K @ H
    return x + K @ (np.asarray(z, dtype=float) - H @ x), L @ P @ L.T + K @ R @ K.T, K


@dataclass(frozen=True, eq=False)
class SteadyState:
    """Steady-state Kalman filter of one axis at a nominal period ``dt``.

    Attributes
    ----------
    F, Q : numpy.ndarray, shape (n, n)
    H : numpy.ndarray, shape (1, n)
    R : numpy.ndarray, shape (1, 1)
    P_prior : numpy.ndarray, shape (n, n)
        Solution of the discrete algebraic Riccati equation (the predicted covariance).
    P_post : numpy.ndarray, shape (n, n)
        ``(I − K H) P_prior``, the covariance after an update.
    K : numpy.ndarray, shape (n, 1)
        Steady-state gain ``P_prior Hᵀ (H P_prior Hᵀ + R)⁻¹``.
    """

    F: np.ndarray
    Q: np.ndarray
    H: np.ndarray
    R: np.ndarray
    P_prior: np.ndarray
    P_post: np.ndarray
    K: np.ndarray


def kalman_steady_state(model: str, q: float, r: float, dt: float) -> SteadyState:
    """Steady-state covariance and gain by :func:`scipy.linalg.solve_discrete_are`.

    Examples
    --------
    >>> ss = kalman_steady_state("cv", q=1.0, r=1e-6, dt=0.01)
    >>> ss.K.ravel().round(3).tolist()
    [0.757, 49.322]
    """
    n = _model_dim(model)
    q = check_positive("q", q)
    r = check_positive("r", r)
    F, Q = kf_transition(model, dt, q)
    H = np.zeros((1, n))
    H[0, 0] = 1.0
    R = np.array([[r]])
    P_prior = scipy.linalg.solve_discrete_are(F.T, H.T, Q, R)
    P_prior = 0.5 * (P_prior + P_prior.T)
    K = P_prior @ H.T / (P_prior[0, 0] + r)
    P_post = (np.eye(n) - K @ H) @ P_prior
    return SteadyState(F, Q, H, R, P_prior, 0.5 * (P_post + P_post.T), K)
