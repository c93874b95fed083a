"""Causal state estimators (human velocity from handle positions).

Four estimators of v_H for Γ_H (``eqn:controllerVelFeedback``) from time-stamped handle
positions, each as compiled step functions on flat arrays (``*_params``, ``*_init``,
``*_update``, ``*_run``; see :mod:`aeroguide.estimation.base` for the convention and the
status codes) and as a thin class:

- :class:`SavitzkyGolayVelocity`: the causal Savitzky–Golay differentiator of the paper's
  experiment (``sec:experimental_validation``);
- :class:`FiniteDifferenceVelocity`: backward difference with optional low-pass;
- :class:`KalmanVelocity`: constant-velocity or constant-acceleration Kalman filter;
- :class:`GaitVelocity`: gait-aware EKF on a biased sinusoid (mean velocity plus a ripple at
  the tracked step frequency, :mod:`aeroguide.estimation.gait`).

Which one the node and the realistic simulation run, and its settings, is one spec
(:mod:`aeroguide.estimation.spec`: :data:`EstimatorSpec`, :data:`ESTIMATOR_CODES`).
"""

from aeroguide.estimation.base import (
    BAD_TIME,
    GAP_RESET,
    NOT_READY,
    OK,
    REJECTED,
    STATUS_NAMES,
    WARMUP,
    FrequencyResponse,
    VelocityEstimator,
    VelocityTrace,
    derivative_response,
)
from aeroguide.estimation.finite_difference import (
    FiniteDifferenceVelocity,
    fd_init,
    fd_params,
    fd_reset,
    fd_run,
    fd_update,
)
from aeroguide.estimation.gait import (
    GaitVelocity,
    gait_init,
    gait_params,
    gait_run,
    gait_steady_state,
    gait_step_frequency,
    gait_update,
)
from aeroguide.estimation.kalman import (
    KalmanVelocity,
    kalman_init,
    kalman_params,
    kalman_reset,
    kalman_run,
    kalman_update,
)
from aeroguide.estimation.kalman_model import (
    SteadyState,
    kalman_steady_state,
    kf_predict,
    kf_transition,
    kf_update,
)
from aeroguide.estimation.savgol import (
    SavitzkyGolayVelocity,
    savgol_coefficients,
    savgol_init,
    savgol_params,
    savgol_reset,
    savgol_run,
    savgol_update,
)
from aeroguide.estimation.spec import (
    DEFAULT_KALMAN_R,
    EST_FINITE_DIFFERENCE,
    EST_GAIT_EKF,
    EST_KALMAN,
    EST_MEASURED,
    EST_SAVGOL,
    ESTIMATOR_CODES,
    MAX_WINDOW,
    CompiledEstimator,
    EstimatorSpec,
    EstimatorSpecBase,
    FiniteDifference,
    GaitEKF,
    Kalman,
    Measured,
    SavitzkyGolay,
    estimator_update,
    initial_state,
    parse_estimator,
)

__all__ = [
    "BAD_TIME",
    "DEFAULT_KALMAN_R",
    "ESTIMATOR_CODES",
    "EST_FINITE_DIFFERENCE",
    "EST_GAIT_EKF",
    "EST_KALMAN",
    "EST_MEASURED",
    "EST_SAVGOL",
    "GAP_RESET",
    "MAX_WINDOW",
    "NOT_READY",
    "OK",
    "REJECTED",
    "STATUS_NAMES",
    "WARMUP",
    "CompiledEstimator",
    "EstimatorSpec",
    "EstimatorSpecBase",
    "FiniteDifference",
    "FiniteDifferenceVelocity",
    "FrequencyResponse",
    "GaitEKF",
    "GaitVelocity",
    "Kalman",
    "KalmanVelocity",
    "Measured",
    "SavitzkyGolay",
    "SavitzkyGolayVelocity",
    "SteadyState",
    "VelocityEstimator",
    "VelocityTrace",
    "derivative_response",
    "estimator_update",
    "fd_init",
    "fd_params",
    "fd_reset",
    "fd_run",
    "fd_update",
    "gait_init",
    "gait_params",
    "gait_run",
    "gait_steady_state",
    "gait_step_frequency",
    "gait_update",
    "initial_state",
    "kalman_init",
    "kalman_params",
    "kalman_reset",
    "kalman_run",
    "kalman_steady_state",
    "kalman_update",
    "kf_predict",
    "kf_transition",
    "kf_update",
    "parse_estimator",
    "savgol_coefficients",
    "savgol_init",
    "savgol_params",
    "savgol_reset",
    "savgol_run",
    "savgol_update",
]
