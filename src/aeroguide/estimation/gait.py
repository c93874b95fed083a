"""Gait-aware velocity estimator: an extended Kalman filter on a biased sinusoid.

A walking human's handle does not move at the walking speed: it ripples about it at the step
frequency (the gait model the paper cites, ``vyas2021``: mean speed plus a gait oscillation;
:mod:`aeroguide.realism.subject`). Γ_H (``eqn:controllerVelFeedback``) needs the *walking*
velocity v_H; a plain differentiator passes the ripple to the law, which then shakes the robot
at the step frequency. This filter separates the two. Per axis (x, y, z, each its own filter:
the ripple's amplitude, phase and frequency differ between axes, and a per-axis filter needs
no walking direction, which is unknown while standing), the state is::

    x = [p̄, v̄, c, s, ω]     z = p̄ + c + noise (variance r)

``p̄`` [m] the mean (walking) position, ``v̄`` [m/s] the mean velocity, ``(c, s)`` [m] the
in-phase and quadrature components of the position oscillation, ``ω`` [rad/s] the step angular
frequency. Over an interval ``h`` (from the time stamps): ``p̄ += h v̄``, ``(c, s)`` rotates by
``θ = ω h`` (``c' = c cos θ − s sin θ``, ``s' = c sin θ + s cos θ``), ``v̄`` and ``ω`` are
random walks. Process noise: white acceleration of density ``q`` [m²/s³] on ``(p̄, v̄)`` (the
constant-velocity block of :mod:`aeroguide.estimation.kalman`), diffusion ``q_osc`` [m²/s] on
each of ``c, s`` (the ripple's amplitude and phase drift), ``(2π)² q_freq`` [rad²/s³] on ω
(``q_freq`` in Hz²/s). The transition is nonlinear in ω only; its Jacobian has
``∂c'/∂ω = −h s'``, ``∂s'/∂ω = h c'``. Each sample is an EKF predict to its stamp and a linear
update (``H = [1, 0, 1, 0, 0]``, Joseph form).

**Frequency band** (part of the estimator's definition, not a clamp of user input): after each
update ω is *projected* onto ``[2π f_min, 2π f_max]`` (the estimate-projection method of
constrained Kalman filtering), and its variance is capped at that of a uniform distribution
over the band, ``(2π (f_max − f_min))² / 12``, by scaling ω's row and column of ``P`` (a
congruence, so ``P`` stays positive semi-definite). Without a ripple ω is unobservable; the cap
keeps its variance bounded there. Defaults 1.3–2.4 Hz (normal adult cadence, assumption), start
at ``f_init`` = 1.8 Hz.

**Output.** ``v_out`` is the mean velocity ``v̄``: the paper's v_H in Γ_H is the walking
velocity; the ripple (``−ω s``) is left out on purpose. The step frequency ``ω / 2π`` is a
diagnostic (:func:`gait_step_frequency`, :attr:`GaitVelocity.step_frequency`).

**Linearisation** (for the exact loop analysis, :mod:`aeroguide.analysis.node_loop`, and the
delay reported like the other estimators'): about a walk without ripple (``c = s = 0``) at
``ω = 2π f_init`` the ω row of the Jacobian vanishes and ω decouples; the filter of
``[p̄, v̄, c, s]`` is linear time-invariant, with the steady-state gain of its discrete algebraic
Riccati equation (:func:`gait_steady_state`). From position to ``v̄`` it is exact on ramps and
has a notch at ``f_init`` (the oscillation states absorb it): :meth:`GaitVelocity.
transfer_function`, :meth:`~GaitVelocity.frequency_response`, :meth:`~GaitVelocity.delay`.

**Defaults** (assumptions, tuned on the synthetic gait of the tests: mean speed 0.1–0.2 m/s,
ripple α = 0.2 of it, 1.5–2.2 Hz, 0.5 mm noise at 100 Hz): ``q`` = 2·10⁻⁴ m²/s³,
``q_osc`` = 10⁻⁷ m²/s, ``q_freq`` = 10⁻³ Hz²/s; prior std ``v0_std`` = 0.5 m/s,
``osc0_std`` = 5 mm, ``f_init_std`` = 0.3 Hz (at most the band's uniform std). The frequency
locks from ``f_init`` within about 3 s when the true step frequency is within about
±0.6 Hz of it (measured on the synthetic gait); farther off it may settle elsewhere in the
band (often at a bound), so set ``f_init`` and the band for the walker: the reproduction's
subjects (:class:`aeroguide.realism.SubjectPopulation`) step at only 0.4–0.7 Hz at the
paper's speeds (their cadence law), below the default band, where the filter then removes no
ripple (``f_min = 0.4, f_init = 0.6`` does). Status codes as every estimator
(:mod:`aeroguide.estimation.base`): ``NOT_READY`` at the first sample (NaN), then ``OK``;
``REJECTED``, ``BAD_TIME`` leave the state unchanged.
"""

from __future__ import annotations

import math

import numpy as np
import scipy  # its submodules load on first use: a command that needs none skips ~1 s

from aeroguide._jit import leaf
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
from aeroguide.estimation.kalman_model import SteadyState, kf_transition

__all__ = [
    "GAIT_DEFAULTS",
    "GaitVelocity",
    "gait_init",
    "gait_params",
    "gait_reset",
    "gait_run",
    "gait_steady_state",
    "gait_step_frequency",
    "gait_update",
]

GAIT_DEFAULTS = {
    "q": 2e-4,
    "q_osc": 1e-7,
    "q_freq": 1e-3,
    "f_min": 1.3,
    "f_max": 2.4,
    "f_init": 1.8,
    "v0_std": 0.5,
    "osc0_std": 0.005,
    "f_init_std": 0.3,
}
"""Default settings (units in the module docstring; assumptions)."""

# Layout of the parameter vector.
GP_WMIN = 0  # band lower bound 2π f_min [rad/s]
GP_WMAX = 1  # band upper bound 2π f_max [rad/s]
GP_W0 = 2  # initial ω = 2π f_init [rad/s]
GP_QV = 3  # mean-velocity white-acceleration density q [m²/s³]
GP_QO = 4  # oscillation diffusion q_osc [m²/s]
GP_QW = 5  # ω random-walk density (2π)² q_freq [rad²/s³]
GP_R = 6  # position noise variance r [m²]
GP_V0 = 7  # prior variance of v̄ [m²/s²]
GP_O0 = 8  # prior variance of c and s [m²]
GP_WCAP = 9  # variance cap of ω [rad²/s²]
GP_W0VAR = 10  # prior variance of ω, (2π f_init_std)², at most the cap [rad²/s²]
N_GP = 11

# Layout of the state vector: per axis a block of x (5) then P (5x5, row-major).
NX = 5
GS_COUNT = 0  # accepted samples, saturating at 2
GS_T = 1  # time stamp of the last accepted sample [s]
GS_AX0 = 2  # first axis block
GS_AXN = NX + NX * NX  # size of an axis block
GS_F0 = GS_AX0 + 3 * GS_AXN  # scratch: Jacobian F (5x5)
GS_TMP0 = GS_F0 + NX * NX  # scratch: 5x5
GS_K0 = GS_TMP0 + NX * NX  # scratch: gain (5)
N_GS = GS_K0 + NX


def gait_params(
    q: float = GAIT_DEFAULTS["q"],
    r: float = 0.0005**2,
    *,
    q_osc: float = GAIT_DEFAULTS["q_osc"],
    q_freq: float = GAIT_DEFAULTS["q_freq"],
    f_min: float = GAIT_DEFAULTS["f_min"],
    f_max: float = GAIT_DEFAULTS["f_max"],
    f_init: float = GAIT_DEFAULTS["f_init"],
    v0_std: float = GAIT_DEFAULTS["v0_std"],
    osc0_std: float = GAIT_DEFAULTS["osc0_std"],
    f_init_std: float = GAIT_DEFAULTS["f_init_std"],
    dt: float | None = None,
) -> np.ndarray:
    """Validated parameter vector for :func:`gait_update` (settings in the module docstring).

    ``dt`` [s], when given, is the nominal sampling period: ``f_max`` must then be below a
    quarter of the sampling rate (four samples per step period at least). Raises
    ``ValueError`` naming the setting.

    Examples
    --------
    >>> p = gait_params()
    >>> (p[GP_WMAX] / (2 * np.pi)).round(6), p[GP_R]
    (np.float64(2.4), np.float64(2.5e-07))
    """
    par = np.zeros(N_GP)
    f_min = check_positive("f_min", f_min)
    f_max = check_positive("f_max", f_max)
    f_init = check_positive("f_init", f_init)
    if not f_min < f_max:
        raise ValueError(f"f_min = {f_min} must be < f_max = {f_max} [Hz] (the step band)")
    if not f_min <= f_init <= f_max:
        raise ValueError(f"f_init = {f_init} must lie in the step band [{f_min}, {f_max}] Hz")
    if dt is not None and not f_max < 0.25 / check_positive("dt", dt):
        raise ValueError(
            f"f_max = {f_max} must be < a quarter of the sampling rate, {0.25 / dt:g} Hz "
            f"(dt = {dt} s)"
        )
    par[GP_WMIN] = 2.0 * math.pi * f_min
    par[GP_WMAX] = 2.0 * math.pi * f_max
    par[GP_W0] = 2.0 * math.pi * f_init
    par[GP_QV] = check_positive("q", q)
    par[GP_QO] = check_positive("q_osc", q_osc)
    par[GP_QW] = (2.0 * math.pi) ** 2 * check_positive("q_freq", q_freq)
    par[GP_R] = check_positive("r", r)
    par[GP_V0] = check_positive("v0_std", v0_std) ** 2
    par[GP_O0] = check_positive("osc0_std", osc0_std) ** 2
    par[GP_WCAP] = (par[GP_WMAX] - par[GP_WMIN]) ** 2 / 12.0
    par[GP_W0VAR] = min(
        (2.0 * math.pi * check_positive("f_init_std", f_init_std)) ** 2, par[GP_WCAP]
    )
    return par


def gait_init(par) -> np.ndarray:
    """A fresh state vector (allocates; call before a loop)."""
    state = np.empty(N_GS)
    gait_reset(state)
    return state


def gait_reset(state) -> None:
    """Forget all samples, in place."""
    state[:] = 0.0
    state[GS_T] = np.nan


@leaf
def _gait_axis(state, par, o, zi, h):
    """Predict axis block ``o`` over ``h`` [s] and update it with position ``zi`` [m]."""
    f0, t0, k0 = GS_F0, GS_TMP0, GS_K0
    p0 = o + NX
    r = par[GP_R]
    c, s, w = state[o + 2], state[o + 3], state[o + 4]
    th = w * h
    cs, sn = math.cos(th), math.sin(th)
    c1 = cs * c - sn * s
    s1 = sn * c + cs * s
    # predict the state
    state[o] += h * state[o + 1]
    state[o + 2] = c1
    state[o + 3] = s1
    # Jacobian F
    for i in range(NX * NX):
        state[f0 + i] = 0.0
    for i in range(NX):
        state[f0 + NX * i + i] = 1.0
    state[f0 + 1] = h
    state[f0 + 2 * NX + 2] = cs
    state[f0 + 2 * NX + 3] = -sn
    state[f0 + 3 * NX + 2] = sn
    state[f0 + 3 * NX + 3] = cs
    state[f0 + 2 * NX + 4] = -h * s1
    state[f0 + 3 * NX + 4] = h * c1
    # P⁻ = F P Fᵀ + Q, via tmp = F P
    for i in range(NX):
        for j in range(NX):
            acc = 0.0
            for k in range(NX):
                acc += state[f0 + NX * i + k] * state[p0 + NX * k + j]
            state[t0 + NX * i + j] = acc
    for i in range(NX):
        for j in range(i, NX):
            acc = 0.0
            for k in range(NX):
                acc += state[t0 + NX * i + k] * state[f0 + NX * j + k]
            state[p0 + NX * i + j] = acc
            state[p0 + NX * j + i] = acc
    qv = par[GP_QV]
    state[p0] += qv * h * h * h / 3.0
    state[p0 + 1] += qv * h * h / 2.0
    state[p0 + NX] += qv * h * h / 2.0
    state[p0 + NX + 1] += qv * h
    state[p0 + 2 * NX + 2] += par[GP_QO] * h
    state[p0 + 3 * NX + 3] += par[GP_QO] * h
    state[p0 + 4 * NX + 4] += par[GP_QW] * h
    # update, H = e_0 + e_2: K = P⁻Hᵀ / S
    for i in range(NX):
        state[k0 + i] = state[p0 + NX * i] + state[p0 + NX * i + 2]
    S = state[k0] + state[k0 + 2] + r
    for i in range(NX):
        state[k0 + i] /= S
    innovation = zi - state[o] - state[o + 2]
    for i in range(NX):
        state[o + i] += state[k0 + i] * innovation
    # Joseph form with L = I − K H: tmp = L P⁻, P = tmp Lᵀ + r K Kᵀ
    for i in range(NX):
        for j in range(NX):
            state[t0 + NX * i + j] = state[p0 + NX * i + j] - state[k0 + i] * (
                state[p0 + j] + state[p0 + 2 * NX + j]
            )
    for i in range(NX):
        for j in range(i, NX):
            acc = (
                state[t0 + NX * i + j]
                - (state[t0 + NX * i] + state[t0 + NX * i + 2]) * state[k0 + j]
                + r * state[k0 + i] * state[k0 + j]
            )
            state[p0 + NX * i + j] = acc
            state[p0 + NX * j + i] = acc
    # the band: project ω, cap its variance (congruence by diag(1, 1, 1, 1, g))
    state[o + 4] = min(max(state[o + 4], par[GP_WMIN]), par[GP_WMAX])
    pww = state[p0 + 4 * NX + 4]
    if pww > par[GP_WCAP]:
        g = math.sqrt(par[GP_WCAP] / pww)
        for i in range(4):
            state[p0 + NX * i + 4] *= g
            state[p0 + 4 * NX + i] *= g
        state[p0 + 4 * NX + 4] = par[GP_WCAP]


@leaf
def gait_update(state, par, z, t, v_out):
    """Predict to ``t`` [s] and update with position ``z[0:3]`` [m]; ``v̄`` into ``v_out``.

    Same conventions as every estimator (:mod:`aeroguide.estimation.base`): ``state`` is
    untouched on ``REJECTED`` (any non-finite entry of ``z``) and ``BAD_TIME``; the first
    sample initialises the filter (``NOT_READY``, NaN).
    """
    count = int(state[GS_COUNT])
    status = OK
    if not finite3(z):
        status = REJECTED
    elif not math.isfinite(t) or (count > 0 and not t > state[GS_T]):
        status = BAD_TIME
    elif count == 0:
        for a in range(3):
            o = GS_AX0 + a * GS_AXN
            for i in range(GS_AXN):
                state[o + i] = 0.0
            state[o] = z[a]
            state[o + 4] = par[GP_W0]
            p0 = o + NX
            state[p0] = par[GP_R]
            state[p0 + NX + 1] = par[GP_V0]
            state[p0 + 2 * NX + 2] = par[GP_O0]
            state[p0 + 3 * NX + 3] = par[GP_O0]
            state[p0 + 4 * NX + 4] = par[GP_W0VAR]
        state[GS_COUNT] = 1.0
        state[GS_T] = t
        status = NOT_READY
    else:
        h = t - state[GS_T]
        for a in range(3):
            _gait_axis(state, par, GS_AX0 + a * GS_AXN, z[a], h)
        state[GS_COUNT] = 2.0
        state[GS_T] = t
    ready = state[GS_COUNT] > 1.0
    for a in range(3):
        v_out[a] = state[GS_AX0 + a * GS_AXN + 1] if ready else np.nan
    return status


def gait_run(state, par, zs, ts, vs, status) -> None:
    """:func:`gait_update` over samples ``zs`` (n, 3) at ``ts`` (n,) into ``vs``, ``status``
    (:func:`~aeroguide.estimation.base.run_estimator`)."""
    run_estimator(gait_update, state, par, zs, ts, vs, status)


def _axis_states(state) -> np.ndarray:
    """The posterior states of the three axes, shape (3, 5)."""
    return np.stack([state[GS_AX0 + a * GS_AXN : GS_AX0 + a * GS_AXN + NX] for a in range(3)])


def gait_step_frequency(state) -> float:
    """The step-frequency diagnostic [Hz] of a :func:`gait_update` state vector: ``ω / 2π`` of
    the axis with the largest ripple ``√(c² + s²)``; NaN before the first sample.

    Usable on any holder of the state (the thin class, a node's estimator state)."""
    if state[GS_COUNT] < 1.0:
        return math.nan
    x = _axis_states(np.asarray(state))
    return float(x[np.argmax(np.hypot(x[:, 2], x[:, 3])), 4] / (2.0 * math.pi))


def gait_steady_state(par, dt: float) -> SteadyState:
    """Steady state of the filter linearised about a walk without ripple at ``ω = 2π f_init``
    (state ``[p̄, v̄, c, s]``; ω decouples there), sampled every ``dt`` [s]: the discrete
    algebraic Riccati equation by :func:`scipy.linalg.solve_discrete_are`.

    Examples
    --------
    >>> ss = gait_steady_state(gait_params(), 0.01)
    >>> ss.K.shape, bool(np.all(np.abs(np.linalg.eigvals((np.eye(4) - ss.K @ ss.H) @ ss.F)) < 1))
    ((4, 1), True)
    """
    dt = check_positive("dt", dt)
    F = np.zeros((4, 4))
    Q = np.zeros((4, 4))
    F[:2, :2], Q[:2, :2] = kf_transition("cv", dt, par[GP_QV])
    th = par[GP_W0] * dt
    F[2:, 2:] = [[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]]
    Q[2:, 2:] = par[GP_QO] * dt * np.eye(2)
    H = np.array([[1.0, 0.0, 1.0, 0.0]])
    R = np.array([[par[GP_R]]])
    P_prior = scipy.linalg.solve_discrete_are(F.T, H.T, Q, R)
    P_prior = 0.5 * (P_prior + P_prior.T)
    K = P_prior @ H.T / (H @ P_prior @ H.T + R)
    P_post = (np.eye(4) - K @ H) @ P_prior
    return SteadyState(F, Q, H, R, P_prior, 0.5 * (P_post + P_post.T), K)


class GaitVelocity(VelocityEstimator):
    """Gait-aware velocity estimator (see the module docstring for the model).

    Parameters
    ----------
    q, r, q_osc, q_freq, f_min, f_max, f_init, v0_std, osc0_std
        Settings of :func:`gait_params` (units in the module docstring).
    dt : float, optional
        Nominal sampling period [s]; needed for :meth:`delay` and :meth:`frequency_response`
        (the filter itself uses the time stamps).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(1000) * 0.01
    >>> ripple = 0.003 * np.sin(2 * np.pi * 1.7 * t)
    >>> g = GaitVelocity(dt=0.01)
    >>> _ = g.batch_filter(np.stack([0.15 * t + ripple, 0 * t, 0 * t], axis=1), t)
    >>> round(float(g.v[0]), 3), round(g.step_frequency, 2)
    (0.15, 1.7)
    """

    def __init__(
        self,
        q: float = GAIT_DEFAULTS["q"],
        r: float = 0.0005**2,
        *,
        dt: float | None = None,
        **settings: float,
    ) -> None:
        self.params = gait_params(q, r, dt=dt, **settings)
        self.dt = None if dt is None else float(dt)
        super().__init__()

    _init = staticmethod(gait_init)
    _run = staticmethod(gait_run)

    @property
    def x(self) -> np.ndarray:
        """Posterior state, shape (5, 3): rows p̄ [m], v̄ [m/s], c, s [m], ω [rad/s]."""
        return _axis_states(self.state).T.copy()

    @property
    def P(self) -> np.ndarray:
        """Posterior covariance of each axis, shape (3, 5, 5)."""
        o = [GS_AX0 + a * GS_AXN + NX for a in range(3)]
        return np.stack([self.state[i : i + NX * NX].reshape(NX, NX) for i in o]).copy()

    @property
    def step_frequency(self) -> float:
        """Step frequency [Hz] of the axis with the largest ripple (:func:`gait_step_frequency`)."""
        return gait_step_frequency(self.state)

    def steady(self) -> SteadyState:
        """The linearised steady-state filter at the nominal ``dt`` (:func:`gait_steady_state`)."""
        if self.dt is None:
            raise ValueError("dt is None: give the nominal sampling period for a steady state")
        return gait_steady_state(self.params, self.dt)

    def transfer_function(self) -> tuple[np.ndarray, np.ndarray]:
        """``(b, a)`` in powers of ``z^-1`` from position to ``v̄``, linearised (steady state)."""
        ss = self.steady()
        A = (np.eye(4) - ss.K @ ss.H) @ ss.F
        c = np.array([[0.0, 1.0, 0.0, 0.0]])
        b, a = scipy.signal.ss2tf(A, ss.K, c @ A, c @ ss.K)
        return b[0], a
