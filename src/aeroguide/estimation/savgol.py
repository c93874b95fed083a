"""Causal Savitzky–Golay differentiator: the paper's human-velocity estimate.

Section ``sec:experimental_validation``: the velocity v_H fed to Γ_H
(``eqn:controllerVelFeedback``) "is numerically computed using a Savitzky-Golay filter" from
motion-capture positions of the handle (100 Hz). The paper gives no window or order, so both
are parameters here. Over the newest ``w`` samples a polynomial of order ``p`` is fitted by
least squares and its slope at the newest sample is the estimate::

    v[n] = Σ_j c[j] z[n−w+1+j],   c = savgol_coeffs(w, p, deriv=1, delta=dt, pos=w−1, use="dot")

**Uniform sampling.** The coefficients assume samples exactly ``dt`` apart. Each interval
``Δt`` between accepted samples is checked: if ``|Δt − dt| > gap_tol · dt`` (default 0.5:
the sample is nearer another grid point than the next one) the window is restarted from
that sample, status ``GAP_RESET``. Re-gridding was rejected because filling a missing
sample means inventing a position. The class can raise instead (``on_gap="raise"``).

**Warm-up** (fewer than ``w`` samples since a (re)start, ``k`` of them): with
``warmup="reduced"`` (default) the same fit is made on the ``k`` samples with order
``min(p, k − 1)`` (status ``WARMUP``; for k = 2 the backward difference); with
``warmup="nan"`` the output is NaN (status ``NOT_READY``). One sample gives NaN either way.

**Delay.** "The delay" of this filter means one of three precisely defined things:

1. *Group delay* ``τ_g(f) = −d arg H / dω`` of the FIR differentiator ``H``
   (:meth:`SavitzkyGolayVelocity.frequency_response`, :meth:`~SavitzkyGolayVelocity.delay`).
   Its value at f = 0 is the lag of the estimate behind the true velocity for slowly varying
   motion: on ``z = ½ a t²`` the estimate is ``a (t − τ_g(0))``. The fit is exact on
   polynomials of order ≤ p, so for p ≥ 2 ``τ_g(0) = 0`` (no delay in the polynomial sense)
   and gain and phase only depart from the ideal derivative as ``(ω dt)^p`` grows. For p = 1
   the fitted slope does not depend on where it is evaluated, ``c`` is antisymmetric about
   the window centre and the filter has linear phase: ``τ_g(f) = (w − 1)/2 · dt`` at every
   frequency (a ramp is still exact, its velocity being constant).
2. *Window-centre delay* ``(w − 1)/2 · dt`` (:attr:`SavitzkyGolayVelocity.window_centre_delay`):
   the pure delay of the conventional centred Savitzky–Golay filter (smoothing, deriv = 0, or
   derivative) made causal by applying it to the newest window, whose result belongs to the
   window centre. The causal end-point fit used here trades this delay for extrapolation:
   more noise (:attr:`~SavitzkyGolayVelocity.noise_gain`) and a frequency-dependent phase.
3. *Phase delay* ``phase_lag / ω`` at a frequency: by how much a sinusoid's estimate lags.
"""

from __future__ import annotations

import math

import numpy as np

from aeroguide._jit import inner, leaf
from aeroguide.estimation.base import (
    BAD_TIME,
    GAP_RESET,
    NOT_READY,
    OK,
    REJECTED,
    WARMUP,
    VelocityEstimator,
    check_int,
    check_positive,
    finite3,
    run_estimator,
)

# Layout of the parameter vector.
SG_W = 0  # window length w
SG_P = 1  # polynomial order p
SG_DT = 2  # nominal sampling period [s]
SG_TOL = 3  # gap tolerance, relative to dt
SG_WARMUP = 4  # warm-up mode code
SG_C0 = 5  # coefficient table, w rows of w: row k-1 for the k newest samples, oldest first

WARMUP_NAN = 0
WARMUP_REDUCED = 1
WARMUP_CODES = {"nan": WARMUP_NAN, "reduced": WARMUP_REDUCED}

# Layout of the state vector.
ST_COUNT = 0  # samples in the window since the last (re)start, 0..w
ST_HEAD = 1  # ring-buffer slot of the newest sample
ST_T = 2  # time stamp of the newest accepted sample [s]
ST_V0 = 3  # last estimate [m/s], 3 entries
ST_BUF = 6  # ring buffer, w slots of 3: slot j axis a at ST_BUF + 3 j + a
N_ST_HEAD = 6


def savgol_coefficients(window: int, order: int, dt: float) -> np.ndarray:
    """Causal derivative coefficients ``c`` [1/s], oldest sample first.

    ``v[n] = c @ z[n−w+1 : n+1]`` is the slope at the newest sample of the order-``order``
    least-squares polynomial through the last ``window`` samples.

    Examples
    --------
    >>> savgol_coefficients(2, 1, 0.01).tolist()  # the backward difference
    [-100.0, 100.0]
    """
    w = check_int("window", window, 2)
    p = check_int("order", order, 0)
    if p >= w:
        raise ValueError(f"order must be < window, got order={p}, window={w}")
    if p < 1:
        raise ValueError(f"order must be >= 1 for a derivative fit, got order={p}")
    dt = check_positive("dt", dt)
    import scipy.signal  # here, not at import: scipy.signal costs ~1 s to import

    return scipy.signal.savgol_coeffs(w, p, deriv=1, delta=dt, pos=w - 1, use="dot")


def savgol_params(
    window: int, order: int, dt: float, gap_tol: float = 0.5, warmup: str = "reduced"
) -> np.ndarray:
    """Validated parameter vector for :func:`savgol_update`.

    Parameters
    ----------
    window : int
        Window length w ≥ 2 [samples].
    order : int
        Polynomial order p, 1 ≤ p < w.
    dt : float
        Nominal sampling period [s] (0.01 for the paper's 100 Hz motion capture).
    gap_tol : float
        Accepted deviation of a sampling interval from ``dt``, as a fraction of ``dt``,
        in (0, 1).
    warmup : {"reduced", "nan"}
        Behaviour before ``window`` samples (see the module docstring).

    Returns
    -------
    numpy.ndarray, shape (5 + w²,)

    Examples
    --------
    >>> savgol_params(5, 2, 0.01).shape
    (30,)
    """
    c = savgol_coefficients(window, order, dt)
    w, p = int(window), int(order)
    tol = check_positive("gap_tol", gap_tol)
    if tol >= 1.0:
        raise ValueError(f"gap_tol must be < 1 (a fraction of dt), got {gap_tol!r}")
    if warmup not in WARMUP_CODES:
        raise ValueError(f"warmup must be one of {sorted(WARMUP_CODES)}, got {warmup!r}")
    par = np.zeros(SG_C0 + w * w)
    par[SG_W], par[SG_P], par[SG_DT], par[SG_TOL] = w, p, float(dt), tol
    par[SG_WARMUP] = WARMUP_CODES[warmup]
    par[SG_C0 : SG_C0 + w] = np.nan  # one sample: no slope
    import scipy.signal  # here, not at import: scipy.signal costs ~1 s to import

    for k in range(2, w):
        ck = scipy.signal.savgol_coeffs(
            k, min(p, k - 1), deriv=1, delta=float(dt), pos=k - 1, use="dot"
        )
        par[SG_C0 + (k - 1) * w : SG_C0 + (k - 1) * w + k] = ck
    par[SG_C0 + (w - 1) * w : SG_C0 + w * w] = c
    return par


@inner
def savgol_init(par):
    """A fresh state vector for parameters ``par`` (allocates; call before a loop)."""
    state = np.empty(N_ST_HEAD + 3 * int(par[SG_W]))
    savgol_reset(state)
    return state


@inner
def savgol_reset(state):
    """Forget all samples, in place."""
    for i in range(state.shape[0]):
        state[i] = 0.0
    state[ST_T] = np.nan
    for a in range(3):
        state[ST_V0 + a] = np.nan


@leaf
def savgol_update(state, par, z, t, v_out):
    """Take position ``z[0:3]`` [m] stamped ``t`` [s]; write the velocity into ``v_out[0:3]``.

    Parameters
    ----------
    state : array, shape (6 + 3w,)
        From :func:`savgol_init`; updated in place (untouched on ``REJECTED``/``BAD_TIME``).
    par : array
        From :func:`savgol_params`.
    z : array, shape (≥ 3,)
        Measured handle position [m].
    t : float
        Its time stamp [s].
    v_out : array, shape (≥ 3,)
        Output: velocity estimate [m/s], NaN if none (see :mod:`aeroguide.estimation.base`).

    Returns
    -------
    int
        Status code (``OK``, ``WARMUP``, ``NOT_READY``, ``REJECTED``, ``BAD_TIME``,
        ``GAP_RESET``).
    """
    w = int(par[SG_W])
    count = int(state[ST_COUNT])
    status = OK
    if not finite3(z):
        status = REJECTED
    elif not math.isfinite(t) or (count > 0 and not t > state[ST_T]):
        status = BAD_TIME
    else:
        dt = par[SG_DT]
        if count > 0 and abs(t - state[ST_T] - dt) > par[SG_TOL] * dt:
            count = 0
            status = GAP_RESET
        head = int(state[ST_HEAD]) + 1
        if head >= w:
            head = 0
        for a in range(3):
            state[ST_BUF + 3 * head + a] = z[a]
        if count < w:
            count += 1
        state[ST_HEAD] = head
        state[ST_COUNT] = count
        state[ST_T] = t
        if count >= 2 and (count == w or par[SG_WARMUP] == WARMUP_REDUCED):
            row = SG_C0 + (count - 1) * w
            vx = 0.0
            vy = 0.0
            vz = 0.0
            for j in range(count):  # j = 0 is the oldest of the `count` newest samples
                slot = head - (count - 1 - j)
                if slot < 0:
                    slot += w
                c = par[row + j]
                vx += c * state[ST_BUF + 3 * slot]
                vy += c * state[ST_BUF + 3 * slot + 1]
                vz += c * state[ST_BUF + 3 * slot + 2]
            state[ST_V0] = vx
            state[ST_V0 + 1] = vy
            state[ST_V0 + 2] = vz
            if count < w:
                status = WARMUP
        else:
            for a in range(3):
                state[ST_V0 + a] = np.nan
            if status != GAP_RESET:
                status = NOT_READY
    for a in range(3):
        v_out[a] = state[ST_V0 + a]
    return status


def savgol_run(state, par, zs, ts, vs, status) -> None:
    """:func:`savgol_update` over samples ``zs`` (n, 3) at ``ts`` (n,) into ``vs``, ``status``
    (:func:`~aeroguide.estimation.base.run_estimator`)."""
    run_estimator(savgol_update, state, par, zs, ts, vs, status)


class SavitzkyGolayVelocity(VelocityEstimator):
    """Causal Savitzky–Golay velocity estimator (see the module docstring for the maths).

    Parameters
    ----------
    window : int
        Window length w ≥ 2 [samples].
    order : int
        Polynomial order p, 1 ≤ p < w.
    dt : float
        Nominal sampling period [s].
    gap_tol : float
        Accepted relative deviation of a sampling interval from ``dt``, in (0, 1).
    warmup : {"reduced", "nan"}
        Estimate before ``window`` samples by a lower-order fit, or report NaN.
    on_gap : {"reset", "raise"}
        On an interval off the grid, restart the window (status ``GAP_RESET``) or raise
        ``ValueError`` (the sample is then not taken).

    Attributes
    ----------
    v : numpy.ndarray, shape (3,)
        Last estimate [m/s].
    status : int
        Last status code.
    coefficients : numpy.ndarray, shape (w,)
        ``c`` [1/s], oldest sample first.

    Examples
    --------
    A ramp at 0.2 m/s along x, sampled at 100 Hz, is differentiated exactly:

    >>> import numpy as np
    >>> sg = SavitzkyGolayVelocity(window=9, order=2, dt=0.01)
    >>> for k in range(9):
    ...     status = sg.update([0.2 * 0.01 * k, 0.0, 1.0], 0.01 * k)
    >>> status == OK, np.allclose(sg.v, [0.2, 0.0, 0.0])
    (True, True)
    >>> abs(sg.delay()) < 1e-12, sg.window_centre_delay  # p = 2: no delay at f = 0
    (True, 0.04)
    """

    def __init__(
        self,
        window: int,
        order: int,
        dt: float,
        *,
        gap_tol: float = 0.5,
        warmup: str = "reduced",
        on_gap: str = "reset",
    ) -> None:
        if on_gap not in ("reset", "raise"):
            raise ValueError(f"on_gap must be 'reset' or 'raise', got {on_gap!r}")
        self.params = savgol_params(window, order, dt, gap_tol, warmup)
        self.window, self.order, self.dt = int(window), int(order), float(dt)
        self.gap_tol, self.warmup, self.on_gap = float(gap_tol), warmup, on_gap
        self._checks_samples = on_gap == "raise"
        super().__init__()

    _init = staticmethod(savgol_init)
    _run = staticmethod(savgol_run)

    def _check(self, z: np.ndarray, t: float) -> None:
        if not self._checks_samples or self.state[ST_COUNT] == 0:
            return
        t_last = self.state[ST_T]
        if finite3(z) and math.isfinite(t) and t > t_last:
            if abs(t - t_last - self.dt) > self.gap_tol * self.dt:
                raise ValueError(
                    f"sampling interval {t - t_last!r} s (from t={t_last!r} to t={t!r}) is "
                    f"off the nominal dt={self.dt!r} s by more than gap_tol={self.gap_tol!r}"
                )

    @property
    def coefficients(self) -> np.ndarray:
        """Derivative coefficients ``c`` [1/s], oldest sample first."""
        w = self.window
        return self.params[SG_C0 + (w - 1) * w : SG_C0 + w * w].copy()

    @property
    def window_centre_delay(self) -> float:
        """``(w − 1)/2 · dt`` [s]: delay of a centred Savitzky–Golay filter applied causally."""
        return 0.5 * (self.window - 1) * self.dt

    @property
    def noise_gain(self) -> float:
        """``‖c‖₂`` [1/s]: std of the estimate per unit std of white position noise."""
        return float(np.linalg.norm(self.coefficients))

    def transfer_function(self) -> tuple[np.ndarray, np.ndarray]:
        """``(b, a)`` of the full-window differentiator: the FIR ``c`` reversed, ``a = 1``."""
        return self.coefficients[::-1], np.array([1.0])
