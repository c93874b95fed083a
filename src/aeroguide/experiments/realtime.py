"""The real-time processes behind ``aeroguide plant`` and ``aeroguide node``, over DDS.

Both run on the wall clock of this machine. Every message is stamped with the time its
content refers to (``header.stamp``, Unix epoch nanoseconds, as ROS 2 time), and both sides
convert stamps to seconds since their own start, so plant and node share one time base when
they run on one machine (or on machines with synchronised clocks).

:func:`run_plant` paces a :class:`~aeroguide.experiments.plant.SimulatedPlant` to the wall
clock: each force-sensor period it takes the set-points that arrived, advances the physics
and publishes the wrench (``-f_c`` in ``sensor_frame``, axes world-aligned: the simulated
robot has no attitude), every ``pose_every`` periods the handle pose, the odometry and the
ground truth. If it falls behind, it catches up without skipping physics (the late samples
keep their nominal stamps) and counts the late ticks.

:func:`run_node` runs a :class:`~aeroguide.runtime.GuidanceNode`: it waits on the input
topics until the next tick (a DDS wait set), feeds every message to ``on_*`` with its stamp,
and at each tick of ``config.rate_hz`` publishes ``node.step(t)``:

- ``setpoint``: ``trajectory_msgs/msg/MultiDOFJointTrajectory`` in ``odom_frame``, joint
  ``base_frame``, one point at ``time_from_start = 0`` whose transform is p_ref (identity
  rotation), velocity v_ref and acceleration a_ref — the form ETH's MAV MPC takes, carrying
  the admittance state and its derivative in one message (so the position controller can feed
  forward velocity and acceleration);
- ``velocity_estimate``: the law's v_H, ``TwistStamped`` in ``world_frame`` (when finite);
- ``guidance_force`` (γ) and ``admittance_input`` (u_A): ``WrenchStamped`` in world axes, as
  :func:`aeroguide.io.ros2.write_bag` records them (so a recorded run can be evaluated).

A set-point with a non-finite position (IDLE before any odometry) is not sent. Ticks are on a
fixed grid ``t0 + k / rate``; a tick whose set-point goes out more than one period after its
grid time is a *missed deadline* (the grid skips to the next future tick).

Latency (from the node's point of view, per set-point that followed new input):

- ``input_to_setpoint``: from taking the newest message off DDS to the set-point written;
- ``sensor_to_setpoint``: from the stamp of the newest wrench to the set-point written
  (includes the DDS transport and the wait for the tick; same-machine clocks);
- ``transport``: from a wrench's stamp to its arrival (its age when taken);
- ``step``: the processing time of ``node.step``.

Each is summarised (p50, p99, max in ms) over its most recent 2¹⁷ samples (memory stays
bounded in long runs; 2.7 min at 800 Hz).
"""

from __future__ import annotations

import gc
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from aeroguide.io.ros2 import dds_types as D
from aeroguide.io.ros2.dds import DdsBus
from aeroguide.io.ros2.topics import TopicMap
from aeroguide.params import Scenario
from aeroguide.sim.result import METRIC_NAMES

NS = 1_000_000_000


class Samples:
    """Durations [s] of a run, summarised in milliseconds over the most recent ``capacity``."""

    def __init__(self, capacity: int = 1 << 17) -> None:
        from aeroguide.runtime.diagnostics import TimingBuffer

        self._buf = TimingBuffer(capacity)
        self.add = self._buf.add

    def summary(self) -> dict[str, float | int | None]:
        """``count``, ``p50``, ``p99``, ``max`` in ms (None without samples)."""
        s = self._buf.stats()
        if s.count == 0:
            return {"count": 0, "p50": None, "p99": None, "max": None}
        return {"count": s.count, "p50": s.median * 1e3, "p99": s.p99 * 1e3, "max": s.max * 1e3}


def _quat_rotate(q: tuple[float, float, float, float], v: Any) -> np.ndarray:
    """Rotate ``v`` by the unit quaternion ``q = (x, y, z, w)`` (body → parent axes)."""
    x, y, z, w = q
    u = np.array([x, y, z])
    v = np.asarray(v, dtype=float)
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def _never() -> bool:
    return False


def _quiet_gc() -> None:
    """Move everything allocated so far out of the collector's view (``gc.freeze``).

    The loops allocate only short-lived, acyclic messages; without this a full collection
    walks every object of numpy, numba and pydantic and stalls the loop for tens of ms.
    """
    gc.collect()
    gc.freeze()


# ------------------------------------------------------------------------------- plant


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
    stop: Callable[[], bool] = _never,
) -> PlantReport:
    """Run the simulated plant in real time for ``duration`` [s] (or until ``stop()``).

    ``wait_for_setpoint``: hold the initial state (publishing it at the pose rate, stamped
    with the wall clock) until the first set-point arrives, at most this long [s], and start
    the clock (t = 0) then; :class:`TimeoutError` if none comes. Default: start at once.

    ``window``: final window of the metrics [s]; default ``scenario.sim.metrics_window``, else
    half of ``duration``.
    """
    from aeroguide.experiments.plant import SimulatedPlant

    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration = {duration}: must be a finite time > 0 s")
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
    )
    sp_reader = bus.role_reader(tm, "setpoint")
    roles = ["wrench", "handle_pose", "robot_odometry"]
    if ground_truth:
        roles += ["gt_human_pose", "gt_human_twist", "gt_robot_odometry", "gt_cable_wrench"]
    w = {r: bus.role_writer(tm, r) for r in roles}
    published = dict.fromkeys(roles, 0)
    world, odom, base, sensor = tm.world_frame, tm.odom_frame, tm.base_frame, tm.sensor_frame

    def publish(t: float, p_h, v_h, p_r, v_r, f_c, pose_due: bool) -> None:
        ns = t0_ns + round(t * NS)
        w["wrench"].write(D.wrench_stamped(ns, sensor, -f_c))
        published["wrench"] += 1
        if not pose_due:
            return
        out = [
            ("handle_pose", D.pose_stamped(ns, world, p_h)),
            ("robot_odometry", D.odometry(ns, odom, base, p_r, v_r)),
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
    _quiet_gc()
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
    )


def plant_force(scenario: Scenario, x: np.ndarray) -> np.ndarray:
    """Cable force on the human f_c (3,) [N] at state ``x`` (``eqn:cableForce``)."""
    from aeroguide.model import cable_force

    return np.asarray(cable_force(x, scenario.cable)[0], dtype=float)


# -------------------------------------------------------------------------------- node


@dataclass
class NodeReport:
    """Summary of a :func:`run_node` run (see :meth:`to_dict`)."""

    ticks: int
    setpoints_sent: int
    missed_deadlines: int
    received: dict[str, int]
    latency: dict[str, dict[str, Any]]
    states: dict[str, int]
    diagnostics: dict[str, Any]
    rate_hz: float
    duration: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "ticks": self.ticks,
            "setpoints_sent": self.setpoints_sent,
            "missed_deadlines": self.missed_deadlines,
            "received": self.received,
            "latency_ms": self.latency,
            "states": self.states,
            "rate_hz": self.rate_hz,
            "duration": self.duration,
            "diagnostics": self.diagnostics,
        }


def run_node(
    scenario: Scenario,
    bus: DdsBus,
    topics: TopicMap | None = None,
    config: Any = None,
    *,
    duration: float | None = None,
    wrench_axes: str = "world",
    aux_topics: bool = True,
    handle_velocity_topic: str | None = None,
    stop: Callable[[], bool] = _never,
) -> NodeReport:
    """Run :class:`~aeroguide.runtime.GuidanceNode` on live topics (module notes).

    Parameters
    ----------
    wrench_axes : {"world", "body"}
        ``"world"``: the wrench force is in world-aligned axes (the simulated plant, or a
        sensor frame kept level); ``"body"``: rotate it by the newest odometry orientation.
    aux_topics : bool
        Also publish ``velocity_estimate``, ``guidance_force`` and ``admittance_input``.
    handle_velocity_topic : str, optional
        A ``TwistStamped`` topic (world axes) fed to ``on_handle_velocity``: the law's v_H
        with ``velocity_source="measured"``.
    """
    from aeroguide.runtime import GuidanceNode, NodeConfig

    if wrench_axes not in ("world", "body"):
        raise ValueError(f"wrench_axes = {wrench_axes!r}: must be 'world' or 'body'")
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration = {duration}: must be a finite time > 0 s")
    tm = TopicMap() if topics is None else topics
    cfg = NodeConfig() if config is None else config
    warm = GuidanceNode(scenario, cfg)  # compile (or load) the node's kernels before t0
    warm.start(0.0)
    warm.on_odometry(0.0, (0.0, 0.0, 1.0), (0.0, 0.0, 0.0))
    warm.on_handle_pose(0.0, (0.0, 0.0, 0.0))
    warm.on_wrench(0.0, (0.0, 0.0, -1.0))
    warm.step(0.0)
    node = GuidanceNode(scenario, cfg)
    r_w = bus.role_reader(tm, "wrench")
    r_p = bus.role_reader(tm, "handle_pose")
    r_o = bus.role_reader(tm, "robot_odometry")
    readers = [r_w, r_p, r_o]
    r_v = None
    if handle_velocity_topic is not None:
        r_v = bus.reader(handle_velocity_topic, D.TwistStamped)
        readers.append(r_v)
    w_sp = bus.role_writer(tm, "setpoint")
    aux = {}
    if aux_topics:
        aux = {
            r: bus.role_writer(tm, r)
            for r in ("velocity_estimate", "guidance_force", "admittance_input")
        }
    world, odom, base = tm.world_frame, tm.odom_frame, tm.base_frame
    received = {"wrench": 0, "handle_pose": 0, "robot_odometry": 0}
    if r_v is not None:
        received["handle_velocity"] = 0
    lat_in, lat_sensor, lat_transport, lat_step = Samples(), Samples(), Samples(), Samples()
    states: dict[str, int] = {}
    orientation = (0.0, 0.0, 0.0, 1.0)

    period = cfg.period
    _quiet_gc()
    period_ns = round(period * NS)
    t0_ns = time.time_ns()
    node.start(0.0)
    end_ns = None if duration is None else t0_ns + round(duration * NS)
    k = 1
    ticks = sent = missed = 0
    newest_in_ns: int | None = None
    newest_wrench_stamp: int | None = None

    def secs(ns: int) -> float:
        return (ns - t0_ns) / NS

    while not stop():
        due = t0_ns + k * period_ns
        if end_ns is not None and due > end_ns:
            break
        now = time.time_ns()
        if now < due:
            bus.wait(readers, (due - now) / NS)
        now = time.time_ns()
        for m in r_o.take():
            pose, tw = m.pose.pose, m.twist.twist
            orientation = D.quat(pose.orientation)
            v = _quat_rotate(orientation, D.vec3(tw.linear))  # twist is in the child frame
            node.on_odometry(secs(D.stamp_ns(m.header)), D.vec3(pose.position), v)
            received["robot_odometry"] += 1
            newest_in_ns = now
        for m in r_p.take():
            node.on_handle_pose(secs(D.stamp_ns(m.header)), D.vec3(m.pose.position))
            received["handle_pose"] += 1
            newest_in_ns = now
        for m in r_v.take() if r_v is not None else ():
            node.on_handle_velocity(secs(D.stamp_ns(m.header)), D.vec3(m.twist.linear))
            received["handle_velocity"] += 1
            newest_in_ns = now
        for m in r_w.take():
            f = D.vec3(m.wrench.force)
            if wrench_axes == "body":
                f = _quat_rotate(orientation, f)
            stamp = D.stamp_ns(m.header)
            node.on_wrench(secs(stamp), f)
            received["wrench"] += 1
            lat_transport.add((now - stamp) / NS)
            newest_in_ns, newest_wrench_stamp = now, stamp
        now = time.time_ns()
        if now < due:
            continue
        c0 = time.perf_counter()
        sp = node.step(secs(now))
        lat_step.add(time.perf_counter() - c0)
        ticks += 1
        states[str(sp.state)] = states.get(str(sp.state), 0) + 1
        stamp = t0_ns + round(sp.t * NS)
        if sp.valid:
            w_sp.write(D.multi_dof_setpoint(stamp, odom, base, sp.p, sp.v, sp.a))
            sent += 1
        if aux:
            if np.isfinite(sp.v_h_estimate).all():
                aux["velocity_estimate"].write(D.twist_stamped(stamp, world, sp.v_h_estimate))
            aux["guidance_force"].write(D.wrench_stamped(stamp, world, sp.gamma))
            aux["admittance_input"].write(D.wrench_stamped(stamp, world, sp.u_a))
        out_ns = time.time_ns()
        if newest_in_ns is not None:
            lat_in.add((out_ns - newest_in_ns) / NS)
            newest_in_ns = None
        if newest_wrench_stamp is not None:
            lat_sensor.add((out_ns - newest_wrench_stamp) / NS)
            newest_wrench_stamp = None
        behind = (out_ns - due) // period_ns  # whole periods past this tick's grid time
        if behind >= 1:
            missed += int(behind)
            k += int(behind)
        k += 1
    t_end = secs(time.time_ns())
    node.stop(t_end)
    sp = node.step(t_end)
    if sp.valid:
        w_sp.write(D.multi_dof_setpoint(t0_ns + round(sp.t * NS), odom, base, sp.p, sp.v, sp.a))
        sent += 1
    return NodeReport(
        ticks=ticks,
        setpoints_sent=sent,
        missed_deadlines=missed,
        received=received,
        latency={
            "input_to_setpoint": lat_in.summary(),
            "sensor_to_setpoint": lat_sensor.summary(),
            "transport": lat_transport.summary(),
            "step": lat_step.summary(),
        },
        states=states,
        diagnostics=node.diagnostics.to_dict(),
        rate_hz=cfg.rate_hz,
        duration=t_end,
    )


__all__ = ["NodeReport", "PlantReport", "Samples", "plant_force", "run_node", "run_plant"]
