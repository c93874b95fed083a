"""What the realistic simulator (:mod:`aeroguide.sim.realistic`) takes and returns: a run
(scenario, subject, realism), its recorded trajectory and its metrics."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from aeroguide.params import Scenario
from aeroguide.realism import Realism, Subject
from aeroguide.state import METRIC_NAMES

__all__ = ["REALISTIC_METRIC_NAMES", "RealisticResult", "RealisticRun", "SensorSamples"]

REALISTIC_METRIC_NAMES = (
    *METRIC_NAMES,
    "near_zero_force_fraction",
    "stop_and_go_cycles",
    "tracking_error_mean",
    "velocity_estimate_rmse",
)
"""Metrics over the final window ``sim.window`` (the first six as in
:data:`aeroguide.sim.result.METRIC_NAMES`, on the true handle velocity and true cable force):
``near_zero_force_fraction`` share of physics steps with ``‖f_c,xy‖ < f_near``;
``stop_and_go_cycles`` (:func:`aeroguide.analysis.metrics.stop_and_go_cycles` on the recorded
handle speed); ``tracking_error_mean`` mean ‖p_V − p_ref‖ [m]; ``velocity_estimate_rmse`` RMS of
the planar error of the v_H read by the law [m/s]."""


@dataclass(frozen=True)
class RealisticRun:
    """One run: scenario, subject (``None``: the scenario's human, passive) and realism."""

    scenario: Scenario
    subject: Subject | None = None
    realism: Realism = field(default_factory=Realism)


@dataclass(frozen=True, eq=False)
class SensorSamples:
    """Every sample each sensor took and the guidance law's outputs at every control tick, at
    their own rates (kept by ``simulate_realistic(..., keep_samples=True)``; the recorded
    trajectory of :class:`RealisticResult` is every ``record_every`` physics steps instead).

    A sensor sample taken at ``t_i`` is ``true(t_i) + bias + noise_i``
    (:mod:`aeroguide.realism.sensing`) and reaches the controller at ``t_i + latency``.

    Attributes
    ----------
    t_force, force : sample times [s], shape (n_f,); force on the robot as measured [N], (n_f, 3)
    t_handle, handle : handle position samples [m], (n_m, 3)
    t_pose, pose_position, pose_velocity : robot state estimate samples [m], [m/s], (n_p, 3)
    force_latency, handle_latency, pose_latency : float
        Time from sampling to availability [s].
    t_control : control tick times [s], shape (n_c,)
    gamma, u_a : γ and u_A computed at the tick [N], (n_c, 3)
    v_h_est : human velocity the law read [m/s], (n_c, 3)
    p_ref, v_ref : admittance reference at the tick [m], [m/s], (n_c, 3)
    f_meas : force on the robot available at the tick [N], (n_c, 3)
    goal_index : goal tracked, int (n_c,)
    """

    t_force: np.ndarray
    force: np.ndarray
    force_latency: float
    t_handle: np.ndarray
    handle: np.ndarray
    handle_latency: float
    t_pose: np.ndarray
    pose_position: np.ndarray
    pose_velocity: np.ndarray
    pose_latency: float
    t_control: np.ndarray
    gamma: np.ndarray
    u_a: np.ndarray
    v_h_est: np.ndarray
    p_ref: np.ndarray
    v_ref: np.ndarray
    f_meas: np.ndarray
    goal_index: np.ndarray

    @property
    def nbytes(self) -> int:
        """Memory held by the arrays [bytes]."""
        return sum(v.nbytes for v in vars(self).values() if isinstance(v, np.ndarray))


@dataclass(frozen=True, eq=False)
class RealisticResult:
    """One realistic trajectory (arrays of shape (n,) or (n, 3), sampled every
    ``record_every`` physics steps and at the end).

    Attributes
    ----------
    t : sample times [s]
    p_h, v_h : true handle position [m] and velocity [m/s]
    p_v, v_v : vehicle position [m] and velocity [m/s]
    p_ref, v_ref : admittance reference (``eqn:admittance``) [m], [m/s]
    u_a, gamma : admittance input and saturated law γ held at the sample [N]
    f_c, tension : true cable force on the human [N] and tension [N]
    f_meas : force on the robot as available to the controller (``-f_c`` + error) [N]
    p_h_meas, p_r_meas, v_r_meas : handle / robot measurements as available [m], [m/s]
    v_h_est : human velocity read by the law [m/s]
    u_h : subject force [N]; extra_damping [kg/s]; target_speed [m/s]; cue_gate: 1 walking,
        0 stopped;
    force_rms : perceived force oscillation [N]
    est_status : last estimator status code; goal_index
    metrics : :data:`REALISTIC_METRIC_NAMES`
    effective : the integer step counts and delays actually used
    samples : SensorSamples or None
        Every sensor sample and control tick (only with ``keep_samples=True``).
    """

    scenario: Scenario
    subject: Subject
    realism: Realism
    t: np.ndarray
    p_h: np.ndarray
    v_h: np.ndarray
    p_v: np.ndarray
    v_v: np.ndarray
    p_ref: np.ndarray
    v_ref: np.ndarray
    u_a: np.ndarray
    gamma: np.ndarray
    f_c: np.ndarray
    tension: np.ndarray
    f_meas: np.ndarray
    p_h_meas: np.ndarray
    p_r_meas: np.ndarray
    v_r_meas: np.ndarray
    v_h_est: np.ndarray
    u_h: np.ndarray
    extra_damping: np.ndarray
    target_speed: np.ndarray
    cue_gate: np.ndarray
    force_rms: np.ndarray
    est_status: np.ndarray
    goal_index: np.ndarray
    final_state: np.ndarray
    metrics: dict[str, float] = field(repr=False)
    effective: dict[str, float] = field(repr=False)
    seed: int = 0
    samples: SensorSamples | None = field(default=None, repr=False)

    @property
    def window(self) -> float:
        """Length of the metrics window [s]."""
        return self.scenario.sim.window

    @property
    def speed(self) -> np.ndarray:
        """Planar handle speed ‖v_H,xy‖ [m/s]."""
        return np.hypot(self.v_h[:, 0], self.v_h[:, 1])

    @property
    def force_error(self) -> np.ndarray:
        """‖γ_xy − f_c,xy‖ [N]."""
        return np.hypot(self.gamma[:, 0] - self.f_c[:, 0], self.gamma[:, 1] - self.f_c[:, 1])
