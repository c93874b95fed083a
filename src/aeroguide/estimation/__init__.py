"""Causal state estimators (human velocity from handle positions).

Three estimators of v_H for Γ_H (``eqn:controllerVelFeedback``) from time-stamped handle
positions, each as compiled step functions on flat arrays (``*_params``, ``*_init``,
``*_update``, ``*_run``; see :mod:`aeroguide.estimation.base` for the convention and the
status codes) and as a thin class:

- :class:`SavitzkyGolayVelocity`: the causal Savitzky–Golay differentiator of the paper's
  experiment (``sec:experimental_validation``);
- :class:`FiniteDifferenceVelocity`: backward difference with optional low-pass;
- :class:`KalmanVelocity`: constant-velocity or constant-acceleration Kalman filter.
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

__all__ = [
    "BAD_TIME",
    "GAP_RESET",
    "NOT_READY",
    "OK",
    "REJECTED",
    "STATUS_NAMES",
    "WARMUP",
    "FiniteDifferenceVelocity",
    "FrequencyResponse",
    "KalmanVelocity",
    "SavitzkyGolayVelocity",
    "SteadyState",
    "VelocityEstimator",
    "VelocityTrace",
    "derivative_response",
    "fd_init",
    "fd_params",
    "fd_reset",
    "fd_run",
    "fd_update",
    "kalman_init",
    "kalman_params",
    "kalman_reset",
    "kalman_run",
    "kalman_steady_state",
    "kalman_update",
    "kf_predict",
    "kf_transition",
    "kf_update",
    "savgol_coefficients",
    "savgol_init",
    "savgol_params",
    "savgol_reset",
    "savgol_run",
    "savgol_update",
]
