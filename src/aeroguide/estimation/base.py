"""What the human-velocity estimators share: status codes, frequency responses, a base class.

The guidance law Γ_H (``eqn:controllerVelFeedback``) needs the human velocity v_H; in the
paper's experiment it is "numerically computed using a Savitzky-Golay filter" from motion
capture positions of the handle (section ``sec:experimental_validation``, 100 Hz). Every
estimator in :mod:`aeroguide.estimation` turns time-stamped 3-D positions ``z`` [m] into a
velocity estimate ``v`` [m/s] through the same calling convention::

    par = <name>_params(...)                          # validated, flat float64 array
    state = <name>_init(par)                          # flat float64 array, owned by the caller
    status = <name>_update(state, par, z, t, v_out)   # compiled; writes v_out[0:3]

``z`` is read at ``z[0:3]``; ``t`` is the sample's own time stamp [s]. The update functions
are compiled once each as functions (:data:`aeroguide._jit.leaf`), which the compiled loops
call (the node's :func:`~aeroguide.runtime.streams.ingest`; LLVM may inline them): inlined at
numba's IR level into every caller they made the node's ``ingest`` the slowest function of
the package to compile. They index element-wise and allocate nothing. The thin classes
(:class:`VelocityEstimator` subclasses) run the same functions through one compiled batch
loop, :func:`run_estimator`, specialised on the update function (``<name>_run``; one sample
at a time in :meth:`~VelocityEstimator.update`), so sample-by-sample and batch use give
bit-identical results. Compiled into another loop, the same source may round differently in
the last bits (LLVM may fuse a multiply and an add into one FMA instruction in one context
and not in another): agreement is then to a few ulps, not bit for bit.

Status codes returned by every ``*_update``:

============== ===== ==================================================================
name           value meaning
============== ===== ==================================================================
``OK``         0     estimate from the estimator's full design
``WARMUP``     1     estimate from fewer samples than the design (Savitzky–Golay only)
``NOT_READY``  2     no estimate yet (fewer than two usable samples); ``v_out`` is NaN
``REJECTED``   3     non-finite measurement: state unchanged, ``v_out`` = last estimate
``BAD_TIME``   4     time stamp non-finite or not after the last accepted one: as above
``GAP_RESET``  5     sampling interval off the nominal grid: restarted from this sample
                     (Savitzky–Golay only); ``v_out`` is NaN
============== ===== ==================================================================

"Last estimate" is NaN when there has been none. No estimator invents a velocity: before two
usable samples the output is NaN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aeroguide._jit import inner, kernel

OK = 0
WARMUP = 1
NOT_READY = 2
REJECTED = 3
BAD_TIME = 4
GAP_RESET = 5
STATUS_NAMES = {
    OK: "ok",
    WARMUP: "warmup",
    NOT_READY: "not_ready",
    REJECTED: "rejected",
    BAD_TIME: "bad_time",
    GAP_RESET: "gap_reset",
}
"""Name of each status code."""


@inner
def finite3(z):
    """Whether ``z[0:3]`` are all finite."""
    return math.isfinite(z[0]) and math.isfinite(z[1]) and math.isfinite(z[2])


@dataclass(frozen=True, eq=False)
class FrequencyResponse:
    """Response of a linear velocity estimator to a sinusoidal position, per axis.

    For a position ``p(t) = sin(ωt)`` sampled every ``dt``, the steady-state estimate is
    ``gain · ω · cos(ω t − phase_lag)``: the ideal derivative scaled by ``gain`` and delayed
    by ``phase_delay = phase_lag / ω``.

    Attributes
    ----------
    freqs : numpy.ndarray, shape (m,)
        Frequencies f [Hz], ``0 ≤ f ≤ 1/(2 dt)``.
    response : numpy.ndarray of complex, shape (m,)
        ``H(e^{iωdt})`` [1/s], the discrete transfer function from position to velocity.
    gain : numpy.ndarray, shape (m,)
        ``|H| / ω`` [-], relative to the ideal differentiator ``iω`` (1 is exact); the limit
        at f = 0.
    phase_lag : numpy.ndarray, shape (m,)
        ``π/2 − arg H`` [rad], the lag behind the ideal derivative, continuous from f = 0
        (it jumps by π where the gain crosses zero, and is meaningless there).
    phase_delay : numpy.ndarray, shape (m,)
        ``phase_lag / ω`` [s]; at f = 0 its limit, equal to the group delay there.
    group_delay : numpy.ndarray, shape (m,)
        ``−d arg H / dω`` [s] (``scipy.signal.group_delay``).
    dt : float
        Sampling period [s] the response was computed for.
    """

    freqs: np.ndarray
    response: np.ndarray
    gain: np.ndarray
    phase_lag: np.ndarray
    phase_delay: np.ndarray
    group_delay: np.ndarray
    dt: float


def derivative_response(b, a, dt: float, freqs) -> FrequencyResponse:
    """Frequency response of a discrete differentiator ``H(z) = B(z^-1) / A(z^-1)``.

    ``H`` must vanish at z = 1 (a constant position has zero velocity). It is factored as
    ``H = (1 − z^-1) G(z^-1)``, so that the ratio to the ideal derivative,
    ``H / (iω) = dt · sinc(ω dt / 2) · e^{−iω dt/2} · G``, is smooth through f = 0 and the
    group delay is ``dt/2 + dt · τ_G`` with ``τ_G`` from :func:`scipy.signal.group_delay`.

    Parameters
    ----------
    b, a : array_like
        Numerator and denominator in powers of ``z^-1`` (``b[m]`` multiplies ``p[n-m]``).
    dt : float
        Sampling period [s].
    freqs : array_like
        Frequencies [Hz] in ``[0, 1/(2 dt)]``.

    Returns
    -------
    FrequencyResponse

    Examples
    --------
    The backward difference ``(p[n] − p[n−1]) / dt`` lags by exactly half a sample:

    >>> r = derivative_response([100.0, -100.0], [1.0], 0.01, [0.0, 10.0])
    >>> r.group_delay.tolist(), r.gain.tolist()
    ([0.005, 0.005], [1.0, 0.98363...])
    """
    dt = check_positive("dt", dt)
    b = np.atleast_1d(np.asarray(b, dtype=float))
    a = np.atleast_1d(np.asarray(a, dtype=float))
    f = np.atleast_1d(np.asarray(freqs, dtype=float))
    nyquist = 0.5 / dt
    if f.ndim != 1 or not np.all(np.isfinite(f)) or np.any(f < 0) or np.any(f > nyquist):
        raise ValueError(f"freqs must be finite and within [0, {nyquist}] Hz, got {f}")
    if b.size < 2:
        raise ValueError(f"b must have at least 2 coefficients to differentiate, got {b}")
    import scipy.signal  # here, not at import: scipy.signal costs ~1 s to import

    g, rem = scipy.signal.deconvolve(b, [1.0, -1.0])
    if np.max(np.abs(rem)) > 1e-9 * np.sum(np.abs(b)):
        raise ValueError(
            f"H(z) = B/A does not vanish at z = 1 (sum(b) = {b.sum()}): not a differentiator"
        )

    def relative(freq):
        om = 2.0 * np.pi * freq * dt  # rad/sample
        _, G = scipy.signal.freqz(g, a, worN=om)
        return dt * np.sinc(om / (2.0 * np.pi)) * np.exp(-0.5j * om) * G

    rel = relative(f)
    _, tau_g = scipy.signal.group_delay((g, a), w=2.0 * np.pi * f * dt)
    group = dt * (0.5 + tau_g)
    # phase continuous from f = 0: unwrap along a fine grid that contains the freqs
    grid = np.union1d(np.linspace(0.0, f.max(), 4097), f)
    lag_grid = -np.unwrap(np.angle(relative(grid)))
    lag = lag_grid[np.searchsorted(grid, f)]
    omega = 2.0 * np.pi * f
    with np.errstate(divide="ignore", invalid="ignore"):
        phase_delay = np.where(omega > 0, lag / np.where(omega > 0, omega, 1.0), group)
    return FrequencyResponse(
        freqs=f,
        response=1j * omega * rel,
        gain=np.abs(rel),
        phase_lag=lag,
        phase_delay=phase_delay,
        group_delay=group,
        dt=dt,
    )


@dataclass(frozen=True, eq=False)
class VelocityTrace:
    """Estimates over a sequence of samples (:meth:`VelocityEstimator.batch_filter`).

    Attributes
    ----------
    t : numpy.ndarray, shape (n,)
        Sample time stamps [s].
    v : numpy.ndarray, shape (n, 3)
        Velocity estimates [m/s] (NaN where none).
    status : numpy.ndarray of int, shape (n,)
        Status code per sample (see :data:`STATUS_NAMES`).
    """

    t: np.ndarray
    v: np.ndarray
    status: np.ndarray

    @property
    def ready(self) -> np.ndarray:
        """Mask of samples with an estimate from the full design (status ``OK``)."""
        return self.status == OK


@kernel
def run_estimator(update, state, par, zs, ts, vs, status):
    """Run the compiled ``update`` (an estimator's ``*_update``) over samples ``zs`` (n, 3)
    stamped ``ts`` (n,), writing the estimates into ``vs`` (n, 3) and codes into ``status``.

    Specialised (and cached) per update function: the one batch loop of every estimator.
    """
    z = np.empty(3)
    v = np.empty(3)
    for k in range(ts.shape[0]):  # element copies, no row views in the loop
        for a in range(3):
            z[a] = zs[k, a]
        status[k] = update(state, par, z, ts[k], v)
        for a in range(3):
            vs[k, a] = v[a]


class VelocityEstimator:
    """Thin stateful wrapper around a compiled ``*_update`` (filterpy style).

    Subclasses set ``params`` and the compiled ``_init`` and ``_run`` functions.
    After each :meth:`update`, ``v`` holds the estimate [m/s] and ``status`` its code.
    """

    params: np.ndarray
    state: np.ndarray
    _checks_samples = False  # True when :meth:`_check` may raise

    def __init__(self) -> None:
        self.state = self._init(self.params)
        self.v = np.full(3, np.nan)
        self.status = NOT_READY
        # one-sample buffers: update() runs the batch kernel, the same machine code as
        # batch_filter()
        self._z1 = np.empty((1, 3))
        self._t1 = np.empty(1)
        self._v1 = np.empty((1, 3))
        self._s1 = np.empty(1, dtype=np.int64)

    @staticmethod
    def _init(par):  # pragma: no cover - overridden
        raise NotImplementedError

    @staticmethod
    def _run(state, par, zs, ts, vs, status):  # pragma: no cover - overridden
        raise NotImplementedError

    def _check(self, z: np.ndarray, t: float) -> None:
        """Hook to raise on a sample before it reaches the compiled update."""

    @property
    def ready(self) -> bool:
        """Whether the last update produced an estimate from the full design."""
        return self.status == OK

    def reset(self) -> None:
        """Forget all samples (as if newly constructed)."""
        self.state = self._init(self.params)
        self.v = np.full(3, np.nan)
        self.status = NOT_READY

    def update(self, z, t: float) -> int:
        """Take the position sample ``z`` [m] stamped ``t`` [s]; return the status code."""
        z = np.ascontiguousarray(z, dtype=float).reshape(3)
        t = float(t)
        self._check(z, t)
        self._z1[0] = z
        self._t1[0] = t
        self._run(self.state, self.params, self._z1, self._t1, self._v1, self._s1)
        self.v = self._v1[0].copy()
        self.status = int(self._s1[0])
        return self.status

    def transfer_function(self) -> tuple[np.ndarray, np.ndarray]:
        """``(b, a)`` in powers of ``z^-1`` from position to velocity at the nominal ``dt``
        (the linear filter, or its steady-state linearisation)."""
        raise NotImplementedError  # pragma: no cover - every estimator defines it

    def frequency_response(self, freqs) -> FrequencyResponse:
        """Gain, phase and group delay at ``freqs`` [Hz] of :meth:`transfer_function` for
        uniform sampling at ``dt``."""
        b, a = self.transfer_function()
        return derivative_response(b, a, self.dt, freqs)

    def delay(self, freq: float = 0.0) -> float:
        """Group delay [s] of :meth:`transfer_function` at ``freq`` [Hz] (default 0)."""
        return float(self.frequency_response([freq]).group_delay[0])

    def batch_filter(self, zs, ts) -> VelocityTrace:
        """Run :meth:`update` over samples ``zs`` (shape (n, 3)) stamped ``ts`` (shape (n,)).

        Continues from the current state (like filterpy's ``batch_filter``) and leaves the
        estimator after the last sample. Runs in one compiled loop.
        """
        zs = np.ascontiguousarray(zs, dtype=float)
        ts = np.ascontiguousarray(ts, dtype=float)
        if zs.ndim != 2 or zs.shape[1] != 3 or ts.shape != (zs.shape[0],):
            raise ValueError(
                f"zs must have shape (n, 3) and ts shape (n,), got {zs.shape} and {ts.shape}"
            )
        vs = np.empty((ts.shape[0], 3))
        status = np.empty(ts.shape[0], dtype=np.int64)
        if ts.shape[0] == 0:
            return VelocityTrace(t=ts, v=vs, status=status)
        if self._checks_samples:  # the hook may raise: go sample by sample
            for k in range(ts.shape[0]):
                status[k] = self.update(zs[k], ts[k])
                vs[k] = self.v
        else:
            self._run(self.state, self.params, zs, ts, vs, status)
        self.v = vs[-1].copy()
        self.status = int(status[-1])
        return VelocityTrace(t=ts, v=vs, status=status)


def check_positive(name: str, value, *, allow_zero: bool = False) -> float:
    """``value`` as a float, or a ``ValueError`` naming ``name`` unless finite and > 0."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a real number, got {value!r}") from None
    if isinstance(value, bool) or not math.isfinite(x) or x < 0 or (x == 0 and not allow_zero):
        rule = "finite and >= 0" if allow_zero else "finite and > 0"
        raise ValueError(f"{name} must be {rule}, got {value!r}")
    return x


def check_int(name: str, value, minimum: int) -> int:
    """``value`` as an int, or an error naming ``name`` unless an integer ≥ ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} must be an integer, got {value!r} ({type(value).__name__})")
    if value < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value}")
    return int(value)
