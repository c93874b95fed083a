"""Kalman filter for the human velocity from time-stamped handle positions.

Per axis, a kinematic chain driven by continuous white noise of spectral density ``q``:

- ``model="cv"`` (constant velocity): state ``[p, v]``, white *acceleration*, q in m²/s³;
- ``model="ca"`` (constant acceleration): state ``[p, v, a]``, white *jerk*, q in m²/s⁵.

Over an interval ``dt`` (taken from the time stamps, so irregular sampling is handled)
the exact discretisation is ``F_ij = dt^(j−i)/(j−i)!`` (j ≥ i) and
``Q_ij = q dt^(e)/(e · (n−1−i)! (n−1−j)!)``, ``e = 2n − 1 − i − j``; e.g. for CV
``F = [[1, dt], [0, 1]]``, ``Q = q [[dt³/3, dt²/2], [dt²/2, dt]]``. The measurement is the
position, ``H = [1, 0, (0)]``, with noise variance ``R = r`` [m²]. The three axes share
F, Q, H, R and the time stamps, hence one covariance ``P``; the state is held as ``x`` of
shape (n, 3), one column per axis (filterpy notation otherwise: x, P, F, Q, H, R, K).

The first sample initialises ``x = [z, 0, (0)]``, ``P = diag(r, v0_std², a0_std²)``
(status ``NOT_READY``, NaN output: one position says nothing about velocity). Each later one
is a predict to its time stamp followed by an update (Joseph form, symmetric ``P``). A
measurement with a non-finite entry is rejected as a whole: state unchanged, status
``REJECTED``. With ``steady_state=True`` the gain is the steady-state gain for the nominal
``dt`` (discrete algebraic Riccati equation, :func:`kalman_steady_state`), and ``P`` is not
propagated: cheaper, but optimal only for uniform sampling at ``dt``.

At the steady state the filter is linear time-invariant; its gain and delay from position to
velocity are in :meth:`KalmanVelocity.frequency_response` (CV: exact on ramps, lags on
accelerations; CA: exact on quadratics, zero delay at f = 0).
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
from aeroguide.estimation.kalman_model import (
    MODEL_CODES,
    SteadyState,
    _model_dim,
    kalman_steady_state,
    noise_entry,
    transition_entry,
)

# Layout of the parameter vector; 3x3 blocks are row-major with stride 3.
KF_N = 0  # state dimension per axis, 2 (CV) or 3 (CA)
KF_Q = 1  # white-noise spectral density q [m²/s³ (CV), m²/s⁵ (CA)]
KF_R = 2  # measurement noise variance r [m²]
KF_V0 = 3  # prior velocity variance [m²/s²]
KF_A0 = 4  # prior acceleration variance [m²/s⁴] (CA)
KF_STEADY = 5  # 1 to use the steady-state gain
KF_DT = 6  # nominal sampling period [s] (NaN if none)
KF_K0 = 7  # steady-state gain, 3 entries
KF_PP0 = 10  # steady-state prior covariance, 3x3
KF_PS0 = 19  # steady-state posterior covariance, 3x3
N_KF_PAR = 28

# Layout of the state vector; x blocks are (n, 3) with x[i, axis] at X0 + 3 i + axis.
KS_COUNT = 0  # accepted samples, saturating at 2
KS_T = 1  # time stamp of the last accepted sample [s]
KS_X0 = 2  # posterior state x
KS_P0 = 11  # posterior covariance P
KS_XP0 = 20  # prior state x⁻ (after the last predict)
KS_PP0 = 29  # prior covariance P⁻
KS_F0 = 38  # last transition matrix F
KS_Q0 = 47  # last process noise Q
KS_K0 = 56  # last gain K, 3 entries
KS_TMP0 = 59  # scratch, 3x3
N_KS = 68


def kalman_params(
    q: float,
    r: float,
    *,
    model: str = "cv",
    v0_std: float = 2.0,
    a0_std: float = 2.0,
    steady_state: bool = False,
    dt: float | None = None,
) -> np.ndarray:
    """Validated parameter vector for :func:`kalman_update`.

    Parameters
    ----------
    q : float
        White-noise spectral density > 0: acceleration [m²/s³] (CV) or jerk [m²/s⁵] (CA).
    r : float
        Position measurement noise variance > 0 [m²].
    model : {"cv", "ca"}
    v0_std, a0_std : float
        Prior standard deviations of velocity [m/s] and acceleration [m/s²] at the first
        sample (defaults generous for a walking human).
    steady_state : bool
        Use the steady-state gain for ``dt`` instead of propagating ``P``.
    dt : float, optional
        Nominal sampling period [s]; required with ``steady_state``.

    Examples
    --------
    >>> kalman_params(1.0, 1e-6)[:3].tolist()
    [2.0, 1.0, 1e-06]
    """
    n = _model_dim(model)
    par = np.zeros(N_KF_PAR)
    par[KF_N] = n
    par[KF_Q] = check_positive("q", q)
    par[KF_R] = check_positive("r", r)
    par[KF_V0] = check_positive("v0_std", v0_std) ** 2
    par[KF_A0] = check_positive("a0_std", a0_std) ** 2
    par[KF_DT] = np.nan if dt is None else check_positive("dt", dt)
    if not isinstance(steady_state, (bool, np.bool_)):
        raise TypeError(f"steady_state must be a bool, got {steady_state!r}")
    if steady_state:
        if dt is None:
            raise ValueError("steady_state=True needs the nominal sampling period dt, got None")
        ss = kalman_steady_state(model, q, r, dt)
        par[KF_STEADY] = 1.0
        par[KF_K0 : KF_K0 + n] = ss.K[:, 0]
        for i in range(n):
            par[KF_PP0 + 3 * i : KF_PP0 + 3 * i + n] = ss.P_prior[i]
            par[KF_PS0 + 3 * i : KF_PS0 + 3 * i + n] = ss.P_post[i]
    return par


@inner
def kalman_init(par):
    """A fresh state vector (allocates; call before a loop)."""
    state = np.empty(N_KS)
    kalman_reset(state)
    return state


@inner
def kalman_reset(state):
    """Forget all samples, in place."""
    for i in range(state.shape[0]):
        state[i] = 0.0
    state[KS_T] = np.nan


@leaf
def kalman_update(state, par, z, t, v_out):
    """Predict to ``t`` [s] and update with position ``z[0:3]`` [m]; velocity into ``v_out``.

    Same conventions as :func:`aeroguide.estimation.savgol.savgol_update`: ``state`` is
    untouched on ``REJECTED`` (any non-finite entry of ``z``) and ``BAD_TIME``; the first
    sample initialises the filter (``NOT_READY``, NaN). ``v_out[0:3]`` receives the
    posterior velocity ``x[1, :]`` [m/s].
    """
    n = int(par[KF_N])
    r = par[KF_R]
    count = int(state[KS_COUNT])
    status = OK
    if not finite3(z):
        status = REJECTED
    elif not math.isfinite(t) or (count > 0 and not t > state[KS_T]):
        status = BAD_TIME
    elif count == 0:
        for i in range(9):
            state[KS_X0 + i] = 0.0
            state[KS_P0 + i] = 0.0
        for a in range(3):
            state[KS_X0 + a] = z[a]
        state[KS_P0] = r
        state[KS_P0 + 4] = par[KF_V0]
        if n == 3:
            state[KS_P0 + 8] = par[KF_A0]
        for i in range(9):
            state[KS_XP0 + i] = state[KS_X0 + i]
            state[KS_PP0 + i] = state[KS_P0 + i]
        state[KS_COUNT] = 1.0
        state[KS_T] = t
        status = NOT_READY
    else:
        h = t - state[KS_T]
        q = par[KF_Q]
        for i in range(n):
            for j in range(n):
                state[KS_F0 + 3 * i + j] = transition_entry(i, j, h)
                state[KS_Q0 + 3 * i + j] = noise_entry(i, j, n, h, q)
        # predict: x⁻ = F x
        for i in range(n):
            for a in range(3):
                s = 0.0
                for k in range(n):
                    s += state[KS_F0 + 3 * i + k] * state[KS_X0 + 3 * k + a]
                state[KS_XP0 + 3 * i + a] = s
        if par[KF_STEADY] != 0.0:
            for i in range(9):
                state[KS_PP0 + i] = par[KF_PP0 + i]
                state[KS_P0 + i] = par[KF_PS0 + i]
            for i in range(3):
                state[KS_K0 + i] = par[KF_K0 + i]
        else:
            # P⁻ = F P Fᵀ + Q, via tmp = F P
            for i in range(n):
                for j in range(n):
                    s = 0.0
                    for k in range(n):
                        s += state[KS_F0 + 3 * i + k] * state[KS_P0 + 3 * k + j]
                    state[KS_TMP0 + 3 * i + j] = s
            for i in range(n):
                for j in range(i, n):
                    s = state[KS_Q0 + 3 * i + j]
                    for k in range(n):
                        s += state[KS_TMP0 + 3 * i + k] * state[KS_F0 + 3 * j + k]
                    state[KS_PP0 + 3 * i + j] = s
                    state[KS_PP0 + 3 * j + i] = s
            # K = P⁻ Hᵀ / (H P⁻ Hᵀ + r), H = e_0
            S = state[KS_PP0] + r
            for i in range(n):
                state[KS_K0 + i] = state[KS_PP0 + 3 * i] / S
            # Joseph form with L = I − K H: tmp = L P⁻, P = tmp Lᵀ + r K Kᵀ
            for i in range(n):
                for j in range(n):
                    state[KS_TMP0 + 3 * i + j] = (
                        state[KS_PP0 + 3 * i + j] - state[KS_K0 + i] * state[KS_PP0 + j]
                    )
            for i in range(n):
                for j in range(i, n):
                    s = (
                        state[KS_TMP0 + 3 * i + j]
                        - state[KS_TMP0 + 3 * i] * state[KS_K0 + j]
                        + r * state[KS_K0 + i] * state[KS_K0 + j]
                    )
                    state[KS_P0 + 3 * i + j] = s
                    state[KS_P0 + 3 * j + i] = s
        # x = x⁻ + K (z − H x⁻)
        for a in range(3):
            innovation = z[a] - state[KS_XP0 + a]
            for i in range(n):
                state[KS_X0 + 3 * i + a] = state[KS_XP0 + 3 * i + a] + state[KS_K0 + i] * innovation
        state[KS_COUNT] = 2.0
        state[KS_T] = t
    ready = state[KS_COUNT] > 1.0
    for a in range(3):
        v_out[a] = state[KS_X0 + 3 + a] if ready else np.nan
    return status


def kalman_run(state, par, zs, ts, vs, status) -> None:
    """:func:`kalman_update` over samples ``zs`` (n, 3) at ``ts`` (n,) into ``vs``, ``status``
    (:func:`~aeroguide.estimation.base.run_estimator`)."""
    run_estimator(kalman_update, state, par, zs, ts, vs, status)


class KalmanVelocity(VelocityEstimator):
    """Kalman velocity estimator (see the module docstring for the model).

    Parameters
    ----------
    q : float
        White-noise spectral density: acceleration [m²/s³] (CV) or jerk [m²/s⁵] (CA).
    r : float
        Position measurement noise variance [m²].
    model : {"cv", "ca"}
    v0_std, a0_std : float
        Prior standard deviations at the first sample [m/s], [m/s²].
    steady_state : bool
        Use the steady-state gain for ``dt``.
    dt : float, optional
        Nominal sampling period [s]; needed for ``steady_state``, :meth:`delay` and
        :meth:`frequency_response`.

    Attributes
    ----------
    x, P, x_prior, P_prior, F, Q, K, H, R : numpy.ndarray
        filterpy-named copies of the filter's matrices (``x`` of shape (n, 3)).

    Examples
    --------
    >>> import numpy as np
    >>> kf = KalmanVelocity(q=0.5, r=1e-6, dt=0.01)
    >>> t = np.arange(300) * 0.01
    >>> trace = kf.batch_filter(np.outer(t, [0.1, -0.2, 0.0]), t)
    >>> np.allclose(kf.v, [0.1, -0.2, 0.0], atol=1e-9)
    True
    """

    def __init__(
        self,
        q: float,
        r: float,
        *,
        model: str = "cv",
        v0_std: float = 2.0,
        a0_std: float = 2.0,
        steady_state: bool = False,
        dt: float | None = None,
    ) -> None:
        self.params = kalman_params(
            q, r, model=model, v0_std=v0_std, a0_std=a0_std, steady_state=steady_state, dt=dt
        )
        self.model, self.q, self.r = model, float(q), float(r)
        self.dim_x = MODEL_CODES[model]
        self.steady_state = bool(steady_state)
        self.dt = None if dt is None else float(dt)
        super().__init__()

    _init = staticmethod(kalman_init)
    _run = staticmethod(kalman_run)

    def _block(self, offset: int, cols: int) -> np.ndarray:
        n = self.dim_x
        return self.state[offset : offset + 9].reshape(3, 3)[:n, :cols].copy()

    @property
    def x(self) -> np.ndarray:
        """Posterior state, shape (n, 3): rows p [m], v [m/s] (, a [m/s²]); columns axes."""
        return self._block(KS_X0, 3)

    @property
    def P(self) -> np.ndarray:
        """Posterior covariance, shape (n, n), shared by the three axes."""
        return self._block(KS_P0, self.dim_x)

    @property
    def x_prior(self) -> np.ndarray:
        """State after the last predict, shape (n, 3)."""
        return self._block(KS_XP0, 3)

    @property
    def P_prior(self) -> np.ndarray:
        """Covariance after the last predict, shape (n, n)."""
        return self._block(KS_PP0, self.dim_x)

    @property
    def F(self) -> np.ndarray:
        """Transition matrix of the last predict, shape (n, n)."""
        return self._block(KS_F0, self.dim_x)

    @property
    def Q(self) -> np.ndarray:
        """Process noise of the last predict, shape (n, n)."""
        return self._block(KS_Q0, self.dim_x)

    @property
    def K(self) -> np.ndarray:
        """Gain of the last update, shape (n, 1)."""
        return self.state[KS_K0 : KS_K0 + self.dim_x].reshape(-1, 1).copy()

    @property
    def H(self) -> np.ndarray:
        """Measurement matrix, shape (1, n)."""
        H = np.zeros((1, self.dim_x))
        H[0, 0] = 1.0
        return H

    @property
    def R(self) -> np.ndarray:
        """Measurement noise covariance, shape (1, 1) [m²]."""
        return np.array([[self.r]])

    def steady(self) -> SteadyState:
        """Steady-state filter at the nominal ``dt``."""
        if self.dt is None:
            raise ValueError("dt is None: give the nominal sampling period for a steady state")
        return kalman_steady_state(self.model, self.q, self.r, self.dt)

    def transfer_function(self) -> tuple[np.ndarray, np.ndarray]:
        """``(b, a)`` in powers of ``z^-1`` from position to velocity, at the steady state.

        ``x_n = A x_{n−1} + K z_n`` with ``A = (I − K H) F``; the velocity is ``e_1ᵀ x_n``.
        """
        ss = self.steady()
        A = (np.eye(self.dim_x) - ss.K @ ss.H) @ ss.F
        c = np.zeros((1, self.dim_x))
        c[0, 1] = 1.0
        import scipy.signal  # here, not at import: scipy.signal costs ~1 s to import

        b, a = scipy.signal.ss2tf(A, ss.K, c @ A, c @ ss.K)
        return b[0], a
