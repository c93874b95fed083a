"""``aeroguide plant``: the simulated system on the wall clock, over DDS.

:func:`run_plant` paces a :class:`~aeroguide.sim.plant.SimulatedPlant` to the wall
clock: each force-sensor period it takes the set-points that arrived, advances the physics
and publishes the wrench (``-f_c`` in the axes of ``sensor_frame``; the simulated robot has
no attitude, so its body axes are the world's, and the sensor sits in the body with
``sensor_rotation``, announced on ``/tf_static``), every ``pose_every`` periods the handle
pose, the odometry, ``/tf`` and the ground truth. If it falls behind, it catches up without
skipping physics (the late samples keep their nominal stamps) and counts the late ticks.

Time base and stamps: :mod:`aeroguide.ros2.realtime`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from aeroguide.params import Scenario
from aeroguide.realism.subject import Subject
from aeroguide.ros2 import dds_types as D
from aeroguide.ros2.dds import DdsBus
from aeroguide.ros2.frames import quat_rotate, unit_quaternion
from aeroguide.ros2.realtime import NS, never, quiet_gc
from aeroguide.ros2.topics import TopicMap
from aeroguide.sim.result import METRIC_NAMES

__all__ = ["PlantReport", "plant_force", "run_plant"]


@dataclass
class PlantReport:
    """Summary of a :func:`run_plant` run (see :meth:`to_dict`)."""

    scenario: Scenario
    metrics: dict[str, float]
    window: float
    duration: float
    first_setpoint_t: float | None
    ticks: int
    late_ticks: int
    max_lag_ms: float
    setpoints_accepted: int
    setpoints_rejected: int
    published: dict[str, int]
    final_state: list[float]
    rates: dict[str, float] = field(default_factory=dict)
    subject: Subject | None = None
    """The walking subject (None: the scenario's human, passive)."""

    def to_dict(self) -> dict[str, Any]:
        return {
            "metrics": self.metrics,
            "window": self.window,
            "duration": self.duration,
            "first_setpoint_t": self.first_setpoint_t,
            "ticks": self.ticks,
            "late_ticks": self.late_ticks,
            "max_lag_ms": self.max_lag_ms,
            "setpoints": {"accepted": self.setpoints_accepted, "rejected": self.setpoints_rejected},
            "published": self.published,
            "rates": self.rates,
            "final_state": {
                "p_h": self.final_state[0:3],
                "v_h": self.final_state[3:6],
                "p_r": self.final_state[6:9],
                "v_r": self.final_state[9:12],
            },
            "scenario": self.scenario.model_dump(mode="json"),
            "subject": None if self.subject is None else self.subject.model_dump(mode="json"),
        }


def run_plant(
    scenario: Scenario,
    bus: DdsBus,
    topics: TopicMap | None = None,
    *,
    duration: float,
    wrench_rate: float = 800.0,
    pose_rate: float = 100.0,
    setpoint_timeout: float = 0.1,
    tracking: str = "extrapolate",
    window: float | None = None,
    ground_truth: bool = True,
    wait_for_setpoint: float | None = None,
    sensor_rotation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0),
    stop: Callable[[], bool] = never,
    on_pose: Callable[[Any], None] | None = None,
    subject: Subject | None = None,
) -> PlantReport:
    """Run the simulated plant in real time for ``duration`` [s] (or until ``stop()``).

    ``wait_for_setpoint``: hold the initial state (publishing it at the pose rate, stamped
    with the wall clock) until the first set-point arrives, at most this long [s], and start
    the clock (t = 0) then; :class:`TimeoutError` if none comes. Default: start at once.

    ``window``: final window of the metrics [s]; default ``scenario.sim.metrics_window``, else
    half of ``duration``.

    ``sensor_rotation``: orientation ``(x, y, z, w)`` of ``sensor_frame`` in ``base_frame``.

    ``on_pose``: called with each plant step whose poses are published (the pose rate), e.g.
    by the Foxglove live view (:func:`aeroguide.cli.live.plant_publisher`).

    ``subject``: the walking human (:class:`~aeroguide.sim.plant.SimulatedPlant`'s); default:
    the scenario's, a passive mass–damper.
    The wrench is published in the sensor's axes, and ``tf_static`` (latched, once) carries
    this transform and ``world_frame`` → ``odom_frame`` (identity), so that a node can put
    the wrench back into world axes (:class:`aeroguide.ros2.frames.WrenchAxes`). ``tf``
    carries ``odom_frame`` → ``base_frame`` (the robot position, identity attitude) at the
    pose rate.
    """
    from aeroguide.sim.plant import SimulatedPlant

    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration = {duration}: must be a finite time > 0 s")
    q_sensor = unit_quaternion(sensor_rotation)
    if q_sensor is None:
        raise ValueError(
            f"sensor_rotation = {sensor_rotation!r}: must be a finite, non-zero quaternion"
        )
    tm = TopicMap() if topics is None else topics
    if window is None:
        window = scenario.sim.metrics_window or 0.5 * duration
    w_len = float(window)
    plant = SimulatedPlant(
        scenario,
        wrench_rate=wrench_rate,
        pose_rate=pose_rate,
        setpoint_timeout=setpoint_timeout,
        tracking=tracking,  # type: ignore[arg-type]
        history=w_len + 1.0,
        subject=subject,
    )
    sp_reader = bus.role_reader(tm, "setpoint")
    roles = ["wrench", "handle_pose", "robot_odometry"]
    if ground_truth:
        roles += ["gt_human_pose", "gt_human_twist", "gt_robot_odometry", "gt_cable_wrench"]
    roles += ["tf", "tf_static"]
    w = {r: bus.role_writer(tm, r) for r in roles}
    published = dict.fromkeys(roles, 0)
    world, odom, base, sensor = tm.world_frame, tm.odom_frame, tm.base_frame, tm.sensor_frame
    to_sensor = (-q_sensor[0], -q_sensor[1], -q_sensor[2], q_sensor[3])  # world = body axes
    pairs = ((world, odom, (0.0, 0.0, 0.0, 1.0)), (base, sensor, q_sensor))
    static = [(a, b, (0.0, 0.0, 0.0), q) for a, b, q in pairs if a != b]
    if static:
        w["tf_static"].write(D.tf_message(time.time_ns(), static))
        published["tf_static"] += 1

    def publish(t: float, p_h, v_h, p_r, v_r, f_c, pose_due: bool) -> None:
        ns = t0_ns + round(t * NS)
        w["wrench"].write(D.wrench_stamped(ns, sensor, quat_rotate(to_sensor, -f_c)))
        published["wrench"] += 1
        if not pose_due:
            return
        out = [
            ("handle_pose", D.pose_stamped(ns, world, p_h)),
            ("robot_odometry", D.odometry(ns, odom, base, p_r, v_r)),
            ("tf", D.tf_message(ns, [(odom, base, p_r, (0.0, 0.0, 0.0, 1.0))])),
        ]
        if ground_truth:
            out += [
                ("gt_human_pose", D.pose_stamped(ns, world, p_h)),
                ("gt_human_twist", D.twist_stamped(ns, world, v_h)),
                ("gt_robot_odometry", D.odometry(ns, odom, base, p_r, v_r)),
                ("gt_cable_wrench", D.wrench_stamped(ns, world, f_c)),
            ]
        for role, msg in out:
            w[role].write(msg)
            published[role] += 1

    n_ticks = max(1, round(duration / plant.period))
    quiet_gc()
    late, max_lag = 0, 0.0
    x = plant.state
    f0 = plant_force(scenario, x)
    early = []
    if wait_for_setpoint is not None:
        end = time.perf_counter() + wait_for_setpoint
        while not early and not stop():
            if time.perf_counter() > end:
                raise TimeoutError(f"no set-point on {tm.setpoint} within {wait_for_setpoint:g} s")
            t0_ns = time.time_ns()
            publish(0.0, x[0:3], x[3:6], x[6:9], x[9:12], f0, True)
            bus.wait([sp_reader], 1.0 / pose_rate)
            early = sp_reader.take()
    t0_ns = time.time_ns()
    c0 = time.perf_counter()
    publish(0.0, x[0:3], x[3:6], x[6:9], x[9:12], f0, True)
    while plant.ticks < n_ticks and not stop():
        due = c0 + (plant.ticks + 1) * plant.period
        now = time.perf_counter()
        if now < due:
            time.sleep(due - now)
        else:
            lag = now - due
            max_lag = max(max_lag, lag)
            late += lag > plant.period
        for m in early + sp_reader.take():
            pt = m.points[0] if m.points else None
            if pt is None or not (pt.transforms and pt.velocities and pt.accelerations):
                plant.setpoints_rejected += 1
                continue
            t_sp = (D.stamp_ns(m.header) - t0_ns) / NS
            plant.command(
                t_sp,
                D.vec3(pt.transforms[0].translation),
                D.vec3(pt.velocities[0].linear),
                D.vec3(pt.accelerations[0].linear),
            )
        early = []
        s = plant.step()
        publish(s.t, s.p_h, s.v_h, s.p_r, s.v_r, s.f_c, s.pose_due)
        if on_pose is not None and s.pose_due:  # e.g. the Foxglove live view
            on_pose(s)
    t_run = plant.t
    w_len = min(w_len, t_run) if t_run > 0 else w_len
    metrics = plant.metrics(w_len) if plant.ticks else dict.fromkeys(METRIC_NAMES)
    return PlantReport(
        scenario=scenario,
        metrics=metrics,
        window=w_len,
        duration=t_run,
        first_setpoint_t=plant.first_setpoint_t,
        ticks=plant.ticks,
        late_ticks=int(late),
        max_lag_ms=max_lag * 1e3,
        setpoints_accepted=plant.setpoints_accepted,
        setpoints_rejected=plant.setpoints_rejected,
        published=published,
        final_state=plant.state.tolist(),
        rates={"wrench": wrench_rate, "pose": pose_rate},
        subject=subject,
    )


def plant_force(scenario: Scenario, x: np.ndarray) -> np.ndarray:
    """Cable force on the human f_c (3,) [N] at state ``x`` (``eqn:cableForce``)."""
    from aeroguide.model import cable_force

    return np.asarray(cable_force(x, scenario.cable)[0], dtype=float)
