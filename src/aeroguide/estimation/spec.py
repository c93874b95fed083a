"""One estimator spec: which human-velocity estimate the law Γ_H reads, and its settings.

Γ_H (``eqn:controllerVelFeedback``) needs the human velocity v_H. In the paper's experiment
(``sec:experimental_validation``) it is "numerically computed using a Savitzky-Golay filter"
from the 100 Hz motion-capture positions of the handle; window and order are not given. The
same spec configures the node (:class:`aeroguide.runtime.NodeConfig` ``estimator``) and the
realistic simulation (:class:`aeroguide.realism.Realism` ``estimator``).

:data:`EstimatorSpec` is a pydantic union discriminated by ``method`` (code in brackets):

- ``"measured"`` (0), :class:`Measured`: v_H is measured: the node's ``handle_velocity``
  stream; in the realistic simulation the true handle velocity, without delay;
- ``"savgol"`` (1), :class:`SavitzkyGolay`: causal Savitzky–Golay differentiator;
- ``"finite_difference"`` (2), :class:`FiniteDifference`: backward difference, low-pass τ;
- ``"kalman"`` (3), :class:`Kalman`: constant-velocity (or -acceleration) Kalman filter;
- ``"gait_ekf"`` (4), :class:`GaitEKF`: gait-aware EKF on a biased sinusoid (mean velocity
  plus a ripple at the tracked step frequency, ``vyas2021``; :mod:`aeroguide.estimation.gait`).

:data:`ESTIMATOR_CODES` is the one code table of the compiled code (the runtime's
``ipar[IP_SOURCE]``, the realistic simulator's estimator code), :func:`estimator_update` the
one compiled dispatch on it. :meth:`EstimatorSpecBase.compile` turns a spec and the handle
sample period into the compiled parameter vector and initial state
(:class:`CompiledEstimator`); :meth:`~EstimatorSpecBase.delay` and
:meth:`~EstimatorSpecBase.frequency_response` give its delay and frequency response.

**Defaults** (one set, used by the node and the realism): Savitzky–Golay of 15 samples,
order 1 (0.15 s of 100 Hz data, a 70 ms delay; the calibration of the reproduction); τ = 50 ms;
Kalman q = 0.05 m²/s³ and r = the handle sensor's noise variance; the gait EKF's in
:data:`~aeroguide.estimation.gait.GAIT_DEFAULTS` (band 1.3–2.4 Hz). None of them is from the
paper (assumptions). A spec without ``method`` is a Savitzky–Golay spec.

**Renamed in 0.2** (rejected with a message naming the new spelling): ``method = "fd"`` is
``"finite_difference"``, ``"ideal"`` is ``"measured"``; the node's ``fd_tau``, ``kalman_q``,
``kalman_r``, ``kalman_model`` are ``tau``, ``q``, ``r``, ``model`` (``handle_rate_hz`` is a
key of the node config itself).

Examples
--------
>>> spec = parse_estimator({"method": "kalman", "q": 0.1})
>>> spec, spec.code
(Kalman(method='kalman', q=0.1, r=None, model='cv'), 3)
>>> c = SavitzkyGolay().compile(0.01)
>>> c.code, c.params.shape, round(SavitzkyGolay().delay(0.01), 6)
(1, (230,), 0.07)
>>> parse_estimator({"method": "fd"})
Traceback (most recent call last):
...
pydantic_core._pydantic_core.ValidationError: 1 validation error for ...
  Value error, method = 'fd' was renamed: use method = 'finite_difference' (after 0.1.0) ...
"""

from __future__ import annotations

from typing import Annotated, Any, Literal, NamedTuple

import numpy as np
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, TypeAdapter, model_validator

from aeroguide._jit import inner
from aeroguide.estimation.base import NOT_READY, FrequencyResponse, VelocityEstimator
from aeroguide.estimation.finite_difference import (
    FiniteDifferenceVelocity,
    fd_init,
    fd_params,
    fd_update,
)
from aeroguide.estimation.gait import (
    GAIT_DEFAULTS,
    GaitVelocity,
    gait_init,
    gait_params,
    gait_update,
)
from aeroguide.estimation.kalman import KalmanVelocity, kalman_init, kalman_params, kalman_update
from aeroguide.estimation.savgol import (
    SavitzkyGolayVelocity,
    savgol_init,
    savgol_params,
    savgol_update,
)
from aeroguide.params import NonNegative, Positive

__all__ = [
    "DEFAULT_KALMAN_R",
    "ESTIMATOR_CODES",
    "EST_FINITE_DIFFERENCE",
    "EST_GAIT_EKF",
    "EST_KALMAN",
    "EST_MEASURED",
    "EST_SAVGOL",
    "MAX_WINDOW",
    "CompiledEstimator",
    "EstimatorSpec",
    "EstimatorSpecBase",
    "FiniteDifference",
    "GaitEKF",
    "Kalman",
    "Measured",
    "SavitzkyGolay",
    "estimator_update",
    "initial_state",
    "parse_estimator",
]

EST_MEASURED = 0
EST_SAVGOL = 1
EST_FINITE_DIFFERENCE = 2
EST_KALMAN = 3
EST_GAIT_EKF = 4
ESTIMATOR_CODES = {
    "measured": EST_MEASURED,
    "savgol": EST_SAVGOL,
    "finite_difference": EST_FINITE_DIFFERENCE,
    "kalman": EST_KALMAN,
    "gait_ekf": EST_GAIT_EKF,
}
"""The one code table: ``method`` → integer code of the compiled loops."""

RENAMED_METHODS = {"fd": "finite_difference", "ideal": "measured"}
"""Spellings of ``method`` before 0.2 and their names now."""

RENAMED_KEYS = {
    "fd_tau": "tau",
    "kalman_q": "q",
    "kalman_r": "r",
    "kalman_model": "model",
    "handle_rate_hz": "handle_rate_hz of the node config (not of its estimator)",
}
"""Keys of the node's estimator section before 0.2 and their names now."""

MAX_WINDOW = 1001
"""Largest Savitzky–Golay window [samples] (10 s at 100 Hz); the estimator's table holds w²
numbers, so a larger w fails for memory (found by fuzzing: w = 10⁵ asked for 75 GiB)."""

DEFAULT_KALMAN_R = 0.0005**2
"""Kalman position noise variance [m²] used when ``r`` is not set and no sensor model says
otherwise (the node): (0.5 mm)², the realism's default handle noise (assumption)."""


_METHOD_DOC = (
    "v_H: savgol, finite_difference, kalman, gait_ekf (handle-pose estimators) or measured"
)


class CompiledEstimator(NamedTuple):
    """What the compiled loops take: ``code`` (:data:`ESTIMATOR_CODES`), the parameter vector
    and a fresh state vector (both float64; one-element placeholders for ``"measured"``)."""

    code: int
    params: np.ndarray
    state: np.ndarray


class EstimatorSpecBase(BaseModel):
    """What every estimator spec has: its code, compilation, thin class, delay, response."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    method: str

    @property
    def code(self) -> int:
        """Integer code of the compiled loops (:data:`ESTIMATOR_CODES`)."""
        return ESTIMATOR_CODES[self.method]

    def params(self, dt: float, r_default: float = DEFAULT_KALMAN_R) -> np.ndarray:
        """The compiled parameter vector alone (see :meth:`compile`; no numba call)."""
        return np.zeros(1)

    def compile(self, dt: float, r_default: float = DEFAULT_KALMAN_R) -> CompiledEstimator:
        """Parameter vector and initial state for handle samples every ``dt`` [s].

        ``r_default`` [m²]: the Kalman noise variance when ``r`` is not set (the realism
        passes its handle sensor's ``noise_std²``). Raises ``ValueError`` naming the setting
        when the estimator refuses it (e.g. a ``dt`` that gives no finite coefficients).
        """
        par = self.params(float(dt), float(r_default))
        return CompiledEstimator(self.code, par, initial_state(self.code, par))

    def estimator(self, dt: float, r_default: float = DEFAULT_KALMAN_R) -> VelocityEstimator | None:
        """The thin-class estimator of :mod:`aeroguide.estimation` with the same parameters
        (``None`` for ``"measured"``)."""
        return None

    def delay(self, dt: float, r_default: float = DEFAULT_KALMAN_R) -> float:
        """Group delay at 0 Hz of the estimate behind the true velocity [s] (sampling
        latency not included; 0 for ``"measured"``)."""
        est = self.estimator(dt, r_default)
        return 0.0 if est is None else float(est.delay())

    def frequency_response(
        self, dt: float, freqs, r_default: float = DEFAULT_KALMAN_R
    ) -> FrequencyResponse | None:
        """Frequency response at ``freqs`` [Hz] (:class:`~aeroguide.estimation.
        FrequencyResponse`; ``None`` for ``"measured"``, an exact measurement)."""
        est = self.estimator(dt, r_default)
        return None if est is None else est.frequency_response(freqs)

    def summary(self) -> str:
        """One line for reports, e.g. ``savgol (window 15, order 1)``."""
        return self.method

    def resolved(self, r_default: float = DEFAULT_KALMAN_R):
        """The same spec with the sensor-dependent default made explicit (Kalman ``r`` =
        ``r_default`` when not set), e.g. to give the node a realism's estimator:
        ``NodeConfig(estimator=rz.estimator.resolved(rz.kalman_r_default))``."""
        return self


class SavitzkyGolay(EstimatorSpecBase):
    """Causal Savitzky–Golay differentiator (:func:`aeroguide.estimation.savgol_update`),
    the paper's choice; window and order are assumptions (the paper gives neither)."""

    method: Literal["savgol"] = Field("savgol", description=_METHOD_DOC)
    window: Annotated[int, Field(ge=2, le=MAX_WINDOW)] = Field(
        15,
        description=f"window w [samples] (assumption: 0.15 s at 100 Hz; ≤ {MAX_WINDOW}: the "
        "estimator keeps w² coefficients)",
    )
    order: Annotated[int, Field(ge=1)] = Field(
        1, description="polynomial order p < window (assumption: 1, linear phase)"
    )
    gap_tol: Annotated[float, Field(gt=0, lt=1)] = Field(
        0.5, description="sampling-interval deviation, as a fraction of dt, that restarts"
    )

    @model_validator(mode="after")
    def _order_below_window(self):
        if self.order >= self.window:
            raise ValueError(
                f"order = {self.order} must be < window = {self.window} (Savitzky–Golay fit)"
            )
        return self

    def params(self, dt, r_default=DEFAULT_KALMAN_R):
        return savgol_params(self.window, self.order, dt, gap_tol=self.gap_tol, warmup="reduced")

    def estimator(self, dt, r_default=DEFAULT_KALMAN_R):
        return SavitzkyGolayVelocity(self.window, self.order, dt, gap_tol=self.gap_tol)

    def summary(self) -> str:
        return f"savgol (window {self.window}, order {self.order})"


class FiniteDifference(EstimatorSpecBase):
    """Backward difference with a first-order low-pass (:func:`~aeroguide.estimation.
    fd_update`)."""

    method: Literal["finite_difference"] = Field("finite_difference", description=_METHOD_DOC)
    tau: NonNegative = Field(0.05, description="low-pass time constant τ [s] (0: none)")

    def params(self, dt, r_default=DEFAULT_KALMAN_R):
        return fd_params(self.tau)

    def estimator(self, dt, r_default=DEFAULT_KALMAN_R):
        return FiniteDifferenceVelocity(self.tau, dt)

    def summary(self) -> str:
        return f"finite_difference (τ = {1000 * self.tau:g} ms)"


class Kalman(EstimatorSpecBase):
    """Kalman filter on the handle positions (:func:`~aeroguide.estimation.kalman_update`),
    covariance propagated at each sample."""

    method: Literal["kalman"] = Field("kalman", description=_METHOD_DOC)
    q: Positive = Field(
        0.05,
        description="white-noise density: acceleration (cv) [m²/s³] or jerk (ca) "
        "[m²/s⁵] (assumption)",
    )
    r: Positive | None = Field(
        None,
        description="position noise variance [m²]; not set: the handle sensor's noise_std² "
        f"in the realism, {DEFAULT_KALMAN_R:g} m² on the node",
    )
    model: Literal["cv", "ca"] = Field(
        "cv", description="motion model: constant velocity or constant acceleration"
    )

    def _r(self, r_default: float) -> float:
        return self.r if self.r is not None else r_default

    def params(self, dt, r_default=DEFAULT_KALMAN_R):
        return kalman_params(self.q, self._r(r_default), model=self.model, dt=dt)

    def estimator(self, dt, r_default=DEFAULT_KALMAN_R):
        return KalmanVelocity(self.q, self._r(r_default), model=self.model, dt=dt)

    def resolved(self, r_default: float = DEFAULT_KALMAN_R):
        return self if self.r is not None else Kalman(q=self.q, r=r_default, model=self.model)

    def summary(self) -> str:
        r = "handle noise²" if self.r is None else f"{self.r:g} m²"
        return f"kalman ({self.model}, q = {self.q:g}, r = {r})"


class GaitEKF(EstimatorSpecBase):
    """Gait-aware EKF on a biased sinusoid (:func:`~aeroguide.estimation.gait.gait_update`):
    Γ_H reads the mean (walking) velocity, the step frequency is tracked in a band."""

    method: Literal["gait_ekf"] = Field("gait_ekf", description=_METHOD_DOC)
    q: Positive = Field(
        GAIT_DEFAULTS["q"],
        description="white-acceleration density of the mean velocity [m²/s³] (assumption)",
    )
    q_osc: Positive = Field(
        GAIT_DEFAULTS["q_osc"],
        description="diffusion of the ripple's in-phase and quadrature parts [m²/s]",
    )
    q_freq: Positive = Field(
        GAIT_DEFAULTS["q_freq"], description="random-walk density of the step frequency [Hz²/s]"
    )
    r: Positive | None = Field(
        None,
        description="position noise variance [m²]; not set: the handle sensor's noise_std² "
        f"in the realism, {DEFAULT_KALMAN_R:g} m² on the node",
    )
    f_min: Positive = Field(
        GAIT_DEFAULTS["f_min"], description="step band, lower bound [Hz] (ω is projected on it)"
    )
    f_max: Positive = Field(
        GAIT_DEFAULTS["f_max"],
        description="step band, upper bound [Hz] (< a quarter of the handle rate)",
    )
    f_init: Positive = Field(
        GAIT_DEFAULTS["f_init"],
        description="initial step frequency, in the band [Hz]; the linearisation's frequency",
    )
    v0_std: Positive = Field(
        GAIT_DEFAULTS["v0_std"], description="prior std of the mean velocity [m/s]"
    )
    osc0_std: Positive = Field(
        GAIT_DEFAULTS["osc0_std"], description="prior std of each ripple component [m]"
    )
    f_init_std: Positive = Field(
        GAIT_DEFAULTS["f_init_std"],
        description="prior std of the step frequency [Hz] (at most the band's uniform std)",
    )

    @model_validator(mode="after")
    def _band(self):
        if not self.f_min < self.f_max:
            raise ValueError(f"f_min = {self.f_min} must be < f_max = {self.f_max} [Hz]")
        if not self.f_min <= self.f_init <= self.f_max:
            raise ValueError(
                f"f_init = {self.f_init} must lie in the step band [f_min, f_max] = "
                f"[{self.f_min}, {self.f_max}] Hz"
            )
        return self

    def _settings(self, r_default: float) -> dict:
        settings = self.model_dump(exclude={"method", "r"})
        return {**settings, "r": self.r if self.r is not None else r_default}

    def params(self, dt, r_default=DEFAULT_KALMAN_R):
        return gait_params(dt=dt, **self._settings(r_default))

    def estimator(self, dt, r_default=DEFAULT_KALMAN_R):
        return GaitVelocity(dt=dt, **self._settings(r_default))

    def resolved(self, r_default: float = DEFAULT_KALMAN_R):
        return self if self.r is not None else self.model_copy(update={"r": r_default})

    def summary(self) -> str:
        r = "handle noise²" if self.r is None else f"{self.r:g} m²"
        return f"gait_ekf (q = {self.q:g}, band {self.f_min:g}–{self.f_max:g} Hz, r = {r})"


class Measured(EstimatorSpecBase):
    """No estimator: v_H is measured (the node's ``handle_velocity`` stream) or, in the
    realistic simulation, the true handle velocity (no delay; for checks)."""

    method: Literal["measured"] = Field("measured", description=_METHOD_DOC)


def _check_spelling(data: Any) -> Any:
    """Default ``method`` (``"savgol"``) and the 0.2 renames, before the union picks a member."""
    if not isinstance(data, dict):
        return data
    method = data.get("method", "savgol")
    if not isinstance(method, str):  # found by fuzzing: method = [1, 2, 3] is unhashable
        raise ValueError(f"method = {method!r} must be one of {', '.join(ESTIMATOR_CODES)}")
    if method in RENAMED_METHODS:
        raise ValueError(
            f"method = {method!r} was renamed: use method = {RENAMED_METHODS[method]!r} "
            "(after 0.1.0)"
        )
    if method not in ESTIMATOR_CODES:
        raise ValueError(f"method = {method!r} must be one of {', '.join(ESTIMATOR_CODES)}")
    for old, new in RENAMED_KEYS.items():
        if old in data:
            raise ValueError(f"{old} = {data[old]!r} was renamed: use {new} (after 0.1.0)")
    return {**data, "method": method}


EstimatorSpec = Annotated[
    SavitzkyGolay | FiniteDifference | Kalman | GaitEKF | Measured,
    Field(discriminator="method"),
    BeforeValidator(_check_spelling),
]
"""The estimator spec: a pydantic union discriminated by ``method`` (see the module)."""

_ADAPTER: TypeAdapter = TypeAdapter(EstimatorSpec)


def parse_estimator(
    data: Any,
) -> SavitzkyGolay | FiniteDifference | Kalman | GaitEKF | Measured:
    """Validate a spec from a dict (a TOML table) or return a spec as is.

    Raises :class:`pydantic.ValidationError` naming the field, the value and the rule.
    """
    return _ADAPTER.validate_python(data)


def initial_state(code: int, params: np.ndarray) -> np.ndarray:
    """A fresh state vector for the estimator of ``code`` with ``params`` (placeholder for
    ``"measured"``)."""
    if code == EST_SAVGOL:
        return savgol_init(params)
    if code == EST_FINITE_DIFFERENCE:
        return fd_init(params)
    if code == EST_KALMAN:
        return kalman_init(params)
    if code == EST_GAIT_EKF:
        return gait_init(params)
    return np.zeros(1)


@inner
def estimator_update(code, state, params, z, t, v_out):
    """Feed the position ``z[0:3]`` [m] stamped ``t`` [s] to the estimator of ``code``;
    the estimate [m/s] into ``v_out[0:3]``; the status code (:mod:`aeroguide.estimation.
    base`). ``"measured"`` has no estimator: ``NOT_READY``, nothing written."""
    if code == EST_SAVGOL:
        return savgol_update(state, params, z, t, v_out)
    if code == EST_FINITE_DIFFERENCE:
        return fd_update(state, params, z, t, v_out)
    if code == EST_KALMAN:
        return kalman_update(state, params, z, t, v_out)
    if code == EST_GAIT_EKF:
        return gait_update(state, params, z, t, v_out)
    return NOT_READY
