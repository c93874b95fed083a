"""What the realistic simulator (:mod:`aeroguide.sim.realistic`) takes and returns: a run
(scenario, subject, realism), its metrics' names and the samples at the sensors' own rates; it
returns a :class:`~aeroguide.sim.response.SimResult`, the one result type."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from aeroguide.params import Scenario
from aeroguide.realism import Realism, Subject
from aeroguide.sensor_table import SENSORS, truth_indices
from aeroguide.sim.response import Signals, SimResult
from aeroguide.state import METRIC_NAMES

__all__ = ["REALISTIC_METRIC_NAMES", "RealisticResult", "RealisticRun", "SensorSamples"]

REALISTIC_METRIC_NAMES = (
    *METRIC_NAMES,
    "near_zero_force_fraction",
    "stop_and_go_cycles",
    "tracking_error_mean",
    "velocity_estimate_rmse",
    "gate_stops",
)
"""Metrics over the final window ``sim.window`` (the first six as in
:data:`aeroguide.sim.result.METRIC_NAMES`, on the true handle velocity and true cable force):
``near_zero_force_fraction`` share of physics steps with ``‖f_c,xy‖ < f_near``;
``stop_and_go_cycles`` (:func:`aeroguide.analysis.metrics.stop_and_go_cycles` on the recorded
handle speed); ``tracking_error_mean`` mean ‖p_V − p_ref‖ [m] (``p_ref`` the vehicle's target);
``velocity_estimate_rmse`` RMS of the planar error of the v_H read by the law [m/s], over the
steps at which the node had an estimate; ``gate_stops`` walk → stop switches of the reactive
subject's stop/go gate (0 for a passive human, which has no gate:
:func:`aeroguide.realism.subject_model.gate_stop`)."""


@dataclass(frozen=True)
class RealisticRun:
    """One run: scenario, subject (``None``: the scenario's human, passive) and realism."""

    scenario: Scenario
    subject: Subject | None = None
    realism: Realism = field(default_factory=Realism)


_NAMED = ("wrench", "handle_pose", "odometry", "handle_velocity")


def _stream_signals(name: str, t: np.ndarray, values: np.ndarray) -> Signals:
    """A sensor of the list without named fields as Signals: one per part, by its signal."""
    spec = next(s for s in SENSORS if s.name == name)
    data, c = {}, 0
    for part in spec.parts:
        w = len(truth_indices(part))
        data[part.signal] = values[:, c : c + w] if w > 1 else values[:, c]
        c += w
    return Signals(t, data)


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
        (n_v, 3): at every control tick (latency 0) with the estimator ``"measured"``, else
        none (n_v = 0)
    t_control : control tick times [s], shape (n_c,)
    streams : every sensor of the list (:data:`aeroguide.sensor_table.SENSORS`) by stream
        name, ``(t, values, latency)``: sample times [s] (n,), the samples (n, dim) and the
        latency [s] (the fields above are the named views of the first four; the handle
        velocity only with the estimator ``"measured"``)

    The node's set-point at each tick (:class:`aeroguide.runtime.Setpoint`, what the vehicle
    tracks):

    gamma, u_a : γ and u_A [N], (n_c, 3)
    v_h_est : human velocity the law read [m/s], (n_c, 3), NaN when none
    p_ref, v_ref, a_ref : set-point position, velocity, acceleration [m], [m/s], [m/s²]
    f_meas : force on the robot the node holds (its newest wrench) [N], (n_c, 3)
    goal_index : goal tracked, int (n_c,)
    node_state : :class:`aeroguide.runtime.NodeState` code, int (n_c,)
    adaptation : the adaptation's report at each tick, (n_c, N_FIELDS), columns
        :data:`aeroguide.runtime.adaptation_state.FIELDS`; None with
        ``controller.adaptation = "none"``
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
    streams: Mapping[str, tuple[np.ndarray, np.ndarray, float]] = field(default_factory=dict)
    adaptation: np.ndarray | None = None

    @property
    def nbytes(self) -> int:
        """Memory held by the arrays [bytes]."""
        named = sum(v.nbytes for v in vars(self).values() if isinstance(v, np.ndarray))
        extra = [v for k, v in self.streams.items() if k not in _NAMED]  # others: views
        return named + sum(t.nbytes + x.nbytes for t, x, _ in extra)

    def sensors(self) -> dict[str, Signals]:
        """The samples as :class:`~aeroguide.sim.response.Signals`, each on its own time
        vector: ``force``, ``handle``, ``pose`` (``position``, ``velocity``),
        ``handle_velocity`` (empty unless the estimator is ``"measured"``), ``control`` (the
        set-points at the control ticks) and any other sensor of the list by its stream name
        (its parts by their signal names)."""
        control = ("gamma", "u_a", "v_h_est", "p_ref", "v_ref", "a_ref", "f_meas")
        control += ("goal_index", "node_state")
        return {
            "force": Signals(self.t_force, {"force": self.force}),
            "handle": Signals(self.t_handle, {"handle": self.handle}),
            "pose": Signals(
                self.t_pose, {"position": self.pose_position, "velocity": self.pose_velocity}
            ),
            "handle_velocity": Signals(
                self.t_handle_velocity, {"handle_velocity": self.handle_velocity}
            ),
            "control": Signals(self.t_control, {k: getattr(self, k) for k in control}),
            **{
                name: _stream_signals(name, t, x)
                for name, (t, x, _) in self.streams.items()
                if name not in _NAMED
            },
        }


RealisticResult = SimResult
"""Alias of :class:`aeroguide.sim.response.SimResult`, the one result type (a realistic run's
has ``is_realistic``, the groups ``measurements`` and ``estimates`` and the run's ``subject``,
``realism``, ``node_config``, ``effective``, ``node``, ``samples``); kept for one release."""
