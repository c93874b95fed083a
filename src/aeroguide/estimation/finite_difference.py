"""Backward finite difference with an optional first-order low-pass.

The simplest estimate of the human velocity v_H for Γ_H (``eqn:controllerVelFeedback``)
from handle positions ``z_n`` stamped ``t_n``::

    d_n = (z_n − z_{n−1}) / (t_n − t_{n−1})           backward difference
    v_n = β_n v_{n−1} + (1 − β_n) d_n,  β_n = exp(−(t_n − t_{n−1}) / τ)   if τ > 0
    v_n = d_n                                                            if τ = 0

The low-pass is the exact response of ``τ v̇ + v = d`` to a ``d`` held over each interval and
ending at ``d_n``, so irregular time stamps need no nominal period. It starts at the first
difference (``v_1 = d_1``), without a transient from zero; one sample gives NaN.

**Delay.** ``d_n`` is exact on ramps, and is the exact velocity at the interval midpoint for
a quadratic: it lags by ``Δt/2`` at every frequency (group delay of ``(1 − z^-1)/dt``).
With uniform sampling ``dt`` the low-pass adds the group delay at f = 0 of
``(1 − β)/(1 − β z^-1)``, ``dt β/(1 − β)`` with ``β = e^{−dt/τ}``; it equals
``τ − dt/2 + dt²/(12 τ) + O(dt⁴/τ³)``, so the total low-frequency delay is
``dt/2 + dt β/(1 − β) ≈ τ`` (not ``τ + dt/2``: the filter uses the newest difference at
once, as a causal real-time filter can). :meth:`FiniteDifferenceVelocity.delay` gives the
exact value, :meth:`~FiniteDifferenceVelocity.frequency_response` the rest.
"""

from __future__ import annotations

import math

import numpy as np

from aeroguide._jit import inner, leaf
from aeroguide.estimation.base import (
    BAD_TIME,
    NOT_READY,
    OK,
    REJECTED,
    VelocityEstimator,
    check_positive,
    finite3,
    run_estimator,
)

# Layout of the parameter vector.
FD_TAU = 0  # low-pass time constant τ [s], 0 for none
N_FD_PAR = 1

# Layout of the state vector.
FS_COUNT = 0  # accepted samples, saturating at 2
FS_T = 1  # time stamp of the last accepted sample [s]
FS_Z0 = 2  # last accepted position [m], 3 entries
FS_V0 = 5  # last estimate [m/s], 3 entries
N_FD_STATE = 8


def fd_params(tau: float = 0.0) -> np.ndarray:
    """Validated parameter vector for :func:`fd_update`; ``tau`` [s] ≥ 0 (0: no low-pass).

    Examples
    --------
    >>> fd_params(0.05).tolist()
    [0.05]
    """
    par = np.empty(N_FD_PAR)
    par[FD_TAU] = check_positive("tau", tau, allow_zero=True)
    return par


@inner
def fd_init(par):
    """A fresh state vector (allocates; call before a loop)."""
    state = np.empty(N_FD_STATE)
    fd_reset(state)
    return state


@inner
def fd_reset(state):
    """Forget all samples, in place."""
    state[FS_COUNT] = 0.0
    state[FS_T] = np.nan
    for a in range(3):
        state[FS_Z0 + a] = np.nan
        state[FS_V0 + a] = np.nan


@leaf
def fd_update(state, par, z, t, v_out):
    """Take position ``z[0:3]`` [m] stamped ``t`` [s]; write the velocity into ``v_out[0:3]``.

    Same conventions as :func:`aeroguide.estimation.savgol.savgol_update`: ``state`` is
    untouched on ``REJECTED`` (non-finite ``z``) and ``BAD_TIME`` (``t`` not after the last
    accepted stamp); the first sample gives ``NOT_READY`` and NaN.
    """
    count = int(state[FS_COUNT])
    status = OK
    if not finite3(z):
        status = REJECTED
    elif not math.isfinite(t) or (count > 0 and not t > state[FS_T]):
        status = BAD_TIME
    elif count == 0:
        status = NOT_READY
        state[FS_COUNT] = 1.0
    else:
        h = t - state[FS_T]
        tau = par[FD_TAU]
        filtered = tau > 0.0 and count > 1  # the first difference initialises the filter
        beta = math.exp(-h / tau) if filtered else 0.0
        for a in range(3):
            d = (z[a] - state[FS_Z0 + a]) / h
            if filtered:
                state[FS_V0 + a] = beta * state[FS_V0 + a] + (1.0 - beta) * d
            else:
                state[FS_V0 + a] = d
        state[FS_COUNT] = 2.0
    if status == OK or status == NOT_READY:
        state[FS_T] = t
        for a in range(3):
            state[FS_Z0 + a] = z[a]
    for a in range(3):
        v_out[a] = state[FS_V0 + a]
    return status


def fd_run(state, par, zs, ts, vs, status) -> None:
    """:func:`fd_update` over samples ``zs`` (n, 3) at ``ts`` (n,) into ``vs``, ``status``
    (:func:`~aeroguide.estimation.base.run_estimator`)."""
    run_estimator(fd_update, state, par, zs, ts, vs, status)


class FiniteDifferenceVelocity(VelocityEstimator):
    """Backward difference with optional low-pass (see the module docstring for the maths).

    Parameters
    ----------
    tau : float
        Low-pass time constant τ ≥ 0 [s]; 0 for the raw difference.
    dt : float, optional
        Nominal sampling period [s], needed only by :meth:`delay` and
        :meth:`frequency_response` (the estimator itself uses the time stamps).

    Examples
    --------
    >>> import numpy as np
    >>> fd = FiniteDifferenceVelocity(tau=0.05, dt=0.01)
    >>> trace = fd.batch_filter(np.outer(np.arange(5) * 0.01, [0.3, 0.0, 0.0]),
    ...                         np.arange(5) * 0.01)
    >>> trace.status.tolist(), np.allclose(fd.v, [0.3, 0, 0])  # exact on ramps
    ([2, 0, 0, 0, 0], True)
    >>> round(fd.delay(), 6)  # ≈ τ
    0.050167
    """

    def __init__(self, tau: float = 0.0, dt: float | None = None) -> None:
        self.params = fd_params(tau)
        self.tau = float(tau)
        self.dt = None if dt is None else check_positive("dt", dt)
        super().__init__()

    _init = staticmethod(fd_init)
    _run = staticmethod(fd_run)

    def transfer_function(self) -> tuple[np.ndarray, np.ndarray]:
        """``(b, a)`` in powers of ``z^-1`` from position to velocity at the nominal ``dt``
        (group delay at 0 Hz: ``dt/2 + dt β/(1 − β)``)."""
        if self.dt is None:
            raise ValueError("dt is None: give the nominal sampling period to analyse delay")
        beta = math.exp(-self.dt / self.tau) if self.tau > 0 else 0.0
        b = (1.0 - beta) * np.array([1.0, -1.0]) / self.dt
        return b, np.array([1.0, -beta])
