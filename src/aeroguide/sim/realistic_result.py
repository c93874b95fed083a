"""What the realistic simulator (:mod:`aeroguide.sim.realistic`) takes and returns: a run
(scenario, subject, realism), its recorded trajectory and its metrics."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from aeroguide.params import Scenario
from aeroguide.realism import Realism, Subject
from aeroguide.runtime.config import NodeConfig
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
handle speed); ``tracking_error_mean`` mean ‖p_V − p_ref‖ [m] (``p_ref`` the vehicle's target);
``velocity_estimate_rmse`` RMS of the planar error of the v_H read by the law [m/s], over the
steps at which the node had an estimate."""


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
    t_handle_velocity, handle_velocity : the true handle velocity fed to the node [m/s],
        (n_v, 3): at every control tick (latency 0) with the estimator ``"ideal"`` (the node's
        ``velocity_source="measured"``), else none (n_v = 0)
    t_control : control tick times [s], shape (n_c,)

    The node's set-point at each tick (:class:`aeroguide.runtime.Setpoint`, what the vehicle
    tracks):

    gamma, u_a : γ and u_A [N], (n_c, 3)
    v_h_est : human velocity the law read [m/s], (n_c, 3), NaN when none
    p_ref, v_ref, a_ref : set-point position, velocity, acceleration [m], [m/s], [m/s²]
    f_meas : force on the robot the node holds (its newest wrench) [N], (n_c, 3)
    goal_index : goal tracked, int (n_c,)
    node_state : :class:`aeroguide.runtime.NodeState` code, int (n_c,)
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
    a_ref: np.ndarray
    f_meas: np.ndarray
    goal_index: np.ndarray
    node_state: np.ndarray
    t_handle_velocity: np.ndarray
    handle_velocity: np.ndarray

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
    scenario : the scenario passed in (unchanged)
    simulated_scenario : the scenario the loop simulated: ``scenario`` with the subject's
        (effective) human mass and damping, ``human.m_h = subject.m_h``,
        ``human.b_h = subject.b_h``
    subject : the subject (the effective human)
    node_config : the guidance node's settings (:func:`aeroguide.sim.realistic_node.
        node_config_for`); ``GuidanceNode(scenario, node_config)`` is the run's controller
    t : sample times [s]
    p_h, v_h : true handle position [m] and velocity [m/s]
    p_v, v_v : robot (vehicle) position [m] and velocity [m/s]
    p_ref, v_ref : the node's set-point (admittance reference, ``eqn:admittance``) as the
        vehicle tracks it, extrapolated from the last tick [m], [m/s]
    u_a, gamma : admittance input and saturated law γ of the node's last set-point [N]
    f_c, tension : true cable force on the human [N] and tension [N]
    f_meas : force on the robot as available to the controller (``-f_c`` + error) [N]
    p_h_meas, p_r_meas, v_r_meas : handle / robot measurements as available [m], [m/s]
    v_h_est : human velocity read by the law [m/s] (NaN before the node's first estimate)
    u_h : subject force [N]; extra_damping [kg/s]; target_speed [m/s]; cue_gate: 1 walking,
        0 stopped;
    force_rms : perceived force oscillation [N]
    est_status : last estimator status code; goal_index; node_state (``NodeState`` code)
    final_state : the 21-state at the end (:mod:`aeroguide.sim.realistic_layout` ``S_*``)
    metrics : :data:`REALISTIC_METRIC_NAMES`
    effective : the integer step counts and delays actually used
    node : the node's counters at the end (:data:`aeroguide.sim.realistic_node.NODE_COUNTERS`)
    samples : SensorSamples or None
        Every sensor sample and control tick (only with ``keep_samples=True``).
    """

    scenario: Scenario
    simulated_scenario: Scenario
    subject: Subject
    realism: Realism
    node_config: NodeConfig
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
    node_state: np.ndarray
    final_state: np.ndarray
    metrics: dict[str, float] = field(repr=False)
    effective: dict[str, float] = field(repr=False)
    node: dict[str, int] = field(repr=False)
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
