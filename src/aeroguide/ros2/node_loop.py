"""``aeroguide node``: the guidance controller on live topics, over DDS.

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
  :func:`aeroguide.ros2.write_bag` records them (so a recorded run can be evaluated);
- ``adaptation``, with ``controller.adaptation``: the adaptation's report (b̂_H, its sd,
  b_A, the tank, the gate; ``DiagnosticArray``, :mod:`aeroguide.ros2.adaptation_topic`) at
  every tick up to :data:`ADAPTATION_RATE_HZ`, else at every k-th tick (k the smallest
  integer with ``rate / k ≤ 100 Hz``: every 8th at 800 Hz). Written after the set-point and
  its latency measurements, so it adds nothing to a set-point's latency (building and
  writing one costs about 60 µs of Python).

The wrench is put into world axes by :class:`~aeroguide.ros2.frames.WrenchAxes`
(``wrench_axes``; the ``sensor`` and ``auto`` modes read the latched ``/tf_static``); a wrench
whose frame is not resolved yet is dropped and counted. A set-point with a non-finite
position (IDLE before any odometry) is not sent. Ticks are on a
fixed grid ``t0 + k / rate``; a tick whose set-point goes out more than one period after its
grid time is a *missed deadline* (the grid skips to the next future tick). After a late
wake-up every message the transport has delivered is taken before the step, and the node
counts the stream ages in its own awake time (:mod:`aeroguide.runtime.pause`): a pause of
this process is not a stale sensor.

Latency (from the node's point of view, per set-point that followed new input):

- ``input_to_setpoint``: from taking the newest message off DDS to the set-point written;
- ``sensor_to_setpoint``: from the stamp of the newest wrench to the set-point written
  (includes the DDS transport and the wait for the tick; same-machine clocks);
- ``transport``: from a wrench's stamp to its arrival (its age when taken);
- ``step``: the processing time of ``node.step``.

Each is summarised (p50, p99, max in ms) over its most recent 2¹⁷ samples (memory stays
bounded in long runs; 2.7 min at 800 Hz).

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
from aeroguide.ros2 import dds_types as D
from aeroguide.ros2.adaptation_topic import adaptation_sample
from aeroguide.ros2.dds import DdsBus
from aeroguide.ros2.frames import WrenchAxes, quat_rotate, unit_quaternion
from aeroguide.ros2.realtime import NS, Samples, never, quiet_gc
from aeroguide.ros2.topics import TopicMap

__all__ = ["ADAPTATION_RATE_HZ", "NodeReport", "run_node"]

ADAPTATION_RATE_HZ = 100.0
"""Highest rate [Hz] of the adaptation topic (the rate of the paper's motion capture)."""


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
    wrench_frames: dict[str, str]
    rate_hz: float
    duration: float
    published: dict[str, int] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {
            "ticks": self.ticks,
            "setpoints_sent": self.setpoints_sent,
            "missed_deadlines": self.missed_deadlines,
            "received": self.received,
            "latency_ms": self.latency,
            "states": self.states,
            "wrench_frames": self.wrench_frames,
            "rate_hz": self.rate_hz,
            "duration": self.duration,
            "published": self.published,
            "diagnostics": self.diagnostics,
        }


def run_node(
    scenario: Scenario,
    bus: DdsBus,
    topics: TopicMap | None = None,
    config: Any = None,
    *,
    duration: float | None = None,
    wrench_axes: str = "auto",
    aux_topics: bool = True,
    handle_velocity_topic: str | None = None,
    stop: Callable[[], bool] = never,
    on_tick: Callable[[Any, Any, dict], None] | None = None,
) -> NodeReport:
    """Run :class:`~aeroguide.runtime.GuidanceNode` on live topics (module notes).

    Parameters
    ----------
    wrench_axes : {"auto", "world", "body", "sensor"}
        How the wrench's ``frame_id`` is put into world axes (:class:`aeroguide.ros2.
        frames.WrenchAxes`): ``"sensor"`` and ``"auto"`` follow ``/tf_static`` (latched) to
        the robot body and rotate by the newest odometry orientation. A wrench whose frame
        cannot be resolved yet is dropped and counted as ``wrench_unresolved``.
    aux_topics : bool
        Also publish ``velocity_estimate``, ``guidance_force`` and ``admittance_input``.
    handle_velocity_topic : str, optional
        Same as ``topics.handle_velocity``. With ``estimator.method="measured"`` the node
        subscribes to the ``handle_velocity`` role (``TwistStamped``, world axes, default
        ``/aeroguide/human/handle_velocity``) and feeds it to ``on_handle_velocity``: the
        law's v_H. Given without that estimator: :class:`ValueError`.
    on_tick : callable ``(setpoint, node, latest)``, optional
        Called after every node step with the set-point, the node and the newest inputs in
        world axes (``latest``: ``p_h``, ``p_r``, ``v_r``, ``force`` on the robot, once
        received), e.g. by the Foxglove live view (:func:`aeroguide.cli.live.node_publisher`).
    """
    from aeroguide.runtime import GuidanceNode, NodeConfig

    tm = TopicMap() if topics is None else topics
    cfg = NodeConfig() if config is None else config
    measured = cfg.estimator.method == "measured"
    if handle_velocity_topic is not None:
        if not measured:
            raise ValueError(
                f"handle_velocity_topic = {handle_velocity_topic!r}: read only with "
                "estimator.method = 'measured'"
            )
        tm = TopicMap.model_validate({**tm.model_dump(), "handle_velocity": handle_velocity_topic})
    frames = WrenchAxes(wrench_axes, tm.world_frames, tm.base_frame)  # checks the mode
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration = {duration}: must be a finite time > 0 s")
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
    r_tf = None
    if wrench_axes in ("sensor", "auto"):
        r_tf = bus.role_reader(tm, "tf_static")
        readers.append(r_tf)
    r_v = None
    if measured:
        r_v = bus.role_reader(tm, "handle_velocity")
        readers.append(r_v)
    w_sp = bus.role_writer(tm, "setpoint")
    aux = {}
    if aux_topics:
        aux = {
            r: bus.role_writer(tm, r)
            for r in ("velocity_estimate", "guidance_force", "admittance_input")
        }
    world, odom, base = tm.world_frame, tm.odom_frame, tm.base_frame
    method = scenario.controller.adaptation
    w_ad = None if method == "none" else bus.role_writer(tm, "adaptation")
    published = {"adaptation": 0} if w_ad is not None else {}
    ad_every = max(1, math.ceil(cfg.rate_hz / ADAPTATION_RATE_HZ - 1e-9))
    received = {"wrench": 0, "wrench_unresolved": 0, "handle_pose": 0, "robot_odometry": 0}
    received["robot_odometry_bad_attitude"] = 0
    if r_v is not None:
        received["handle_velocity"] = 0
    lat_in, lat_sensor, lat_transport, lat_step = Samples(), Samples(), Samples(), Samples()
    states: dict[str, int] = {}
    orientation: tuple[float, float, float, float] | None = None  # robot attitude, odometry

    period = cfg.period
    quiet_gc()
    period_ns = round(period * NS)
    t0_ns = time.time_ns()
    node.start(0.0)
    end_ns = None if duration is None else t0_ns + round(duration * NS)
    k = 1
    ticks = sent = missed = 0
    newest_in_ns: int | None = None
    newest_wrench_stamp: int | None = None
    latest: dict[str, Any] = {}  # the newest inputs in world axes, for ``on_tick``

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
        for m in r_tf.take() if r_tf is not None else ():
            for ts in m.transforms:
                frames.add_static(
                    ts.header.frame_id, ts.child_frame_id, D.quat(ts.transform.rotation)
                )
        for m in r_o.take():
            pose, tw = m.pose.pose, m.twist.twist
            q = unit_quaternion(D.quat(pose.orientation))
            if q is None:  # no attitude: its twist cannot be put into world axes either
                received["robot_odometry_bad_attitude"] += 1
                continue
            orientation = q
            frames.set_body_frame(m.child_frame_id)
            v = quat_rotate(orientation, D.vec3(tw.linear))  # twist is in the child frame
            node.on_odometry(secs(D.stamp_ns(m.header)), D.vec3(pose.position), v)
            latest["p_r"], latest["v_r"] = D.vec3(pose.position), v
            received["robot_odometry"] += 1
            newest_in_ns = now
        for m in r_p.take():
            node.on_handle_pose(secs(D.stamp_ns(m.header)), D.vec3(m.pose.position))
            latest["p_h"] = D.vec3(m.pose.position)
            received["handle_pose"] += 1
            newest_in_ns = now
        for m in r_v.take() if r_v is not None else ():
            node.on_handle_velocity(secs(D.stamp_ns(m.header)), D.vec3(m.twist.linear))
            received["handle_velocity"] += 1
            newest_in_ns = now
        for m in r_w.take():
            f = frames.to_world(m.header.frame_id, D.vec3(m.wrench.force), orientation)
            if f is None:  # no transform (or no attitude) yet: never guess the axes
                received["wrench_unresolved"] += 1
                continue
            stamp = D.stamp_ns(m.header)
            node.on_wrench(secs(stamp), f)
            latest["force"] = f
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
        if on_tick is not None:  # e.g. the Foxglove live view
            on_tick(sp, node, latest)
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
        if w_ad is not None and ticks % ad_every == 0:  # after the set-point: not in its latency
            w_ad.write(adaptation_sample(stamp, method, str(sp.state), node.adaptation_values()))
            published["adaptation"] += 1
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
        wrench_frames=frames.describe(),
        rate_hz=cfg.rate_hz,
        duration=t_end,
        published=published,
    )
