"""A simulated run as a ROS 2 bag: sensor, controller and ground-truth topics.

:func:`write_bag` turns a :class:`~aeroguide.sim.result.SimResult` into the streams a real
flight would record (the topics of :class:`~aeroguide.ros2.topics.TopicMap`), stamped at the
simulation times (plus ``start_ns``), so that ``aeroguide evaluate`` computes the same metrics
from it as from a real bag. A realistic result (``result.is_realistic``, kept
with ``keep_samples=True``) gives every topic at its own source's rate instead: each sensor
sample stamped at its sampling time and logged at its arrival (:func:`realistic_streams`).
Ideal runs:

===================== ================ ====================================================
role                  frame            content (``eqn:`` labels of the paper)
===================== ================ ====================================================
``wrench``            ``sensor_frame`` ``-f_c``: force of the cable on the robot
                                       (``eqn:cableForce``), zero torque
``handle_pose``       ``world_frame``  p_H, identity orientation
``robot_odometry``    ``odom_frame``   p_R, v_R; child ``base_frame``
``velocity_estimate`` ``world_frame``  v_H as the law reads it (ideal sensing: the true v_H)
``setpoint``          ``odom_frame``   admittance reference p_R, v_R and
                                       a_R = M_A⁻¹(−B_A v_R − f_c + u_A + δ)
                                       (``eqn:admittance``), joint ``base_frame``
``guidance_force``    ``world_frame``  γ, the saturated law (``eqn:controller``)
``admittance_input``  ``world_frame``  u_A (Γ or Γ_H, ``eqn:controllerVelFeedback``)
``goal``              ``world_frame``  goal tracked p_H^r
``gt_*``              world / odom     true p_H, v_H, (p_R, v_R), and f_c on the human
``tf``                odom → base      robot pose, at the odometry samples
``tf_static``         —                world → odom and base → sensor, identity, latched
===================== ================ ====================================================

The simulated robot is a point mass (no attitude), so every frame is world-aligned. The bag's
``custom_data`` holds ``aeroguide.scenario`` (JSON), ``aeroguide.metrics_window`` [s] (used by
:func:`~aeroguide.ros2.evaluate.evaluate_bag` as its default window),
``aeroguide.wrench_convention``, ``aeroguide.start_ns`` (the stamp of ``t = 0``) and, for a
result with a ``node_config`` attribute (the :class:`~aeroguide.runtime.NodeConfig` its
controller ran), ``aeroguide.node_config`` (JSON); :func:`aeroguide.ros2.replay.replay_bag`
reads the last two.
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Mapping
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

import aeroguide
from aeroguide.ros2.adaptation_topic import adaptation_stream
from aeroguide.ros2.bag import BagError, Stream, write_streams
from aeroguide.ros2.messages import NS_PER_S, Transform, seconds_to_ns, tf_message
from aeroguide.ros2.series import TopicSeries, message_at
from aeroguide.ros2.topics import ROLE_TYPES, TF_MESSAGE, TopicMap
from aeroguide.runtime import NodeState
from aeroguide.sim.result import SimResult

GROUND_TRUTH_ROLES = ("gt_human_pose", "gt_human_twist", "gt_robot_odometry", "gt_cable_wrench")
RATE_ROLES = tuple(r for r in ROLE_TYPES if r != "tf_static")
"""Roles whose publishing rate :func:`write_bag` can lower (``tf`` follows its own rate)."""


def robot_acceleration(result: SimResult) -> np.ndarray:
    """Admittance acceleration a_R at each sample, shape (n, 3) [m/s²] (``eqn:admittance``).

    ``M_A a_R = −B_A v_R − f_c + u_A + δ``, with the input u_A applied from the sample on.
    """
    robot = result.scenario.robot
    force = -result.v_r @ robot.B_A.T - result.f_c + result.u_a + np.asarray(robot.delta)
    return np.linalg.solve(robot.M_A, force.T).T


def _decimation(
    times: Mapping[str, np.ndarray], rates: Mapping[str, float] | None, own: frozenset[str]
) -> dict[str, np.ndarray]:
    """Indices of the samples each role publishes (``times``: role → sample times [s];
    ``own``: roles on a sensor's or the law's own clock, the others on the recording)."""
    out = {role: np.arange(times[role].shape[0]) for role in RATE_ROLES}
    if not rates:
        return out
    if unknown := sorted(set(rates) - set(RATE_ROLES)):
        raise BagError(f"rates: unknown roles {unknown}; valid: {', '.join(RATE_ROLES)}")
    for role, rate in rates.items():
        if isinstance(rate, bool) or not (
            isinstance(rate, numbers.Real) and math.isfinite(rate) and rate > 0
        ):
            raise BagError(f"rates[{role!r}] = {rate!r}: must be a finite rate > 0 Hz")
        t = times[role]
        f_rec = 1.0 / float(np.median(np.diff(t))) if t.shape[0] > 1 else math.inf
        what = "its sample rate" if role in own else "the recorded rate"
        if rate > f_rec * (1 + 1e-9):
            hint = "" if role in own else " (sim.dt · sim.record_every); lower sim.record_dt"
            raise BagError(f"rates[{role!r}] = {rate} Hz exceeds {what} {f_rec:.6g} Hz{hint}")
        k = f_rec / rate
        if abs(k - round(k)) > 1e-6 * k:
            lo, hi = f_rec / math.ceil(k), f_rec / math.floor(k)
            raise BagError(
                f"rates[{role!r}] = {rate} Hz does not divide {what} {f_rec:.6g} Hz;"
                f" the nearest available rates are {lo:.6g} and {hi:.6g} Hz"
            )
        out[role] = out[role][:: round(k)]
    if "tf" not in rates:
        out["tf"] = out["robot_odometry"]
    return out


def sim_streams(
    result: SimResult,
    topics: TopicMap | None = None,
    rates: Mapping[str, float] | None = None,
    *,
    start_ns: int = 0,
    ground_truth: bool = True,
) -> list[Stream]:
    """The streams :func:`write_bag` writes (see the module table).

    Ideal sensing: every sensor topic carries the true value at the recorded samples.
    """
    p_r, v_r = result.p_r, result.v_r
    arrays = {
        "wrench": -result.f_c,
        "handle_pose": result.p_h,
        "odom_position": p_r,
        "odom_velocity": v_r,
        "velocity_estimate": result.v_h,
        "setpoint_position": p_r,
        "setpoint_velocity": v_r,
        "setpoint_acceleration": robot_acceleration(result),
        "guidance_force": result.gamma,
        "admittance_input": result.u_a,
        "goal": result.scenario.reference.goals[result.goal_index],
        "gt_human_position": result.p_h,
        "gt_human_velocity": result.v_h,
        "gt_robot_position": p_r,
        "gt_robot_velocity": v_r,
        "gt_cable_force": result.f_c,
    }
    return streams_of(result.t, arrays, topics, rates, start_ns=start_ns,
                      ground_truth=ground_truth)  # fmt: skip


def realistic_streams(
    result: SimResult,
    topics: TopicMap | None = None,
    rates: Mapping[str, float] | None = None,
    *,
    start_ns: int = 0,
    ground_truth: bool = True,
) -> list[Stream]:
    """The streams of a realistic run (:func:`aeroguide.sim.realistic.simulate_realistic`
    with ``keep_samples=True``), each at its own source's rate.

    Sensor topics carry every sample the sensor took (``true + bias + noise``,
    :mod:`aeroguide.realism.sensing`), stamped at its sampling time and logged at its arrival,
    ``stamp + latency``: ``wrench`` the force on the robot (800 Hz by default),
    ``handle_pose`` the motion-capture handle position and ``robot_odometry`` (and ``tf``) the
    robot state estimate (100 Hz). The law's topics are published at every control tick
    (``sim.control_dt``): ``velocity_estimate`` the v_H it read, ``guidance_force``,
    ``admittance_input``, ``goal`` and the set-point ``(p, v, a)``: the guidance node's outputs
    at the tick (the realistic simulator runs the node, :mod:`aeroguide.sim.realistic_kernel`).
    With the estimator ``"measured"`` (and only then), ``handle_velocity`` carries the true
    v_H the node was fed at each tick (world axes, stamped at the tick, logged at ``stamp + 0``),
    so that :func:`~aeroguide.ros2.replay.replay_bag` can feed it again.
    With ``controller.adaptation`` (and only then), ``adaptation`` carries the adaptation's
    report (b̂_H, its sd, b_A, the tank, the gate; ``DiagnosticArray``,
    :mod:`aeroguide.ros2.adaptation_topic`) at every control tick, as ``aeroguide node``
    publishes it.
    The ground truth (the handle, the *vehicle*, which tracks the set-point, and the true f_c)
    is the recorded trajectory, every ``record_every`` physics steps. ``rates`` lowers a
    role's rate by an integer factor of its own rate.

    Raises
    ------
    BagError
        A result simulated without ``keep_samples=True`` (its recording holds the values
        held at the recorded steps, not the sensors' samples).
    """
    sm = result.samples
    if sm is None:
        raise BagError(
            "a bag of a realistic run needs its sensor samples: simulate with "
            "keep_samples=True (aeroguide.sim.realistic.simulate_realistic)"
        )
    arrays = {
        "wrench": sm.force,
        "handle_pose": sm.handle,
        "odom_position": sm.pose_position,
        "odom_velocity": sm.pose_velocity,
        "velocity_estimate": sm.v_h_est,
        "setpoint_position": sm.p_ref,
        "setpoint_velocity": sm.v_ref,
        "setpoint_acceleration": sm.a_ref,
        "guidance_force": sm.gamma,
        "admittance_input": sm.u_a,
        "goal": result.scenario.reference.goals[sm.goal_index],
        "gt_human_position": result.p_h,
        "gt_human_velocity": result.v_h,
        "gt_robot_position": result.p_v,
        "gt_robot_velocity": result.v_v,
        "gt_cable_force": result.f_c,
    }
    control = (sm.t_control, 0.0)
    clocks = {
        "wrench": (sm.t_force, sm.force_latency),
        "handle_pose": (sm.t_handle, sm.handle_latency),
        "robot_odometry": (sm.t_pose, sm.pose_latency),
        **dict.fromkeys(
            ("velocity_estimate", "setpoint", "guidance_force", "admittance_input", "goal"),
            control,
        ),
    }
    if sm.t_handle_velocity.shape[0]:  # estimator "measured": the v_H fed to the node
        arrays["handle_velocity"] = sm.handle_velocity
        clocks["handle_velocity"] = (sm.t_handle_velocity, 0.0)
    adaptation = None
    if sm.adaptation is not None:  # controller.adaptation: its report at every tick
        clocks["adaptation"] = control
        adaptation = (result.scenario.controller.adaptation, sm.node_state, sm.adaptation)
    return streams_of(result.t, arrays, topics, rates, start_ns=start_ns,
                      ground_truth=ground_truth, clocks=clocks,
                      adaptation=adaptation)  # fmt: skip


def streams_of(
    t: np.ndarray,
    a: Mapping[str, np.ndarray],
    topics: TopicMap | None = None,
    rates: Mapping[str, float] | None = None,
    *,
    start_ns: int = 0,
    ground_truth: bool = True,
    clocks: Mapping[str, tuple[np.ndarray, float]] | None = None,
    adaptation: tuple[str, np.ndarray, np.ndarray] | None = None,
) -> list[Stream]:
    """Streams of the module table from sample times ``t`` [s] and arrays ``a`` of shape
    (n, 3): ``wrench`` (force on the robot), ``handle_pose``, ``odom_position``,
    ``odom_velocity``, ``velocity_estimate``, ``setpoint_{position,velocity,acceleration}``,
    ``guidance_force``, ``admittance_input``, ``goal``, the ``gt_*`` arrays and, optionally,
    ``handle_velocity`` (a measured v_H, world axes; the topic is written only when given).

    ``clocks`` maps a role to its own sample times [s] and latency [s]: its arrays have one
    row per own sample, stamped at the sample time and logged at ``stamp + latency``; the
    other roles are stamped and logged at ``t``. ``tf`` follows ``robot_odometry``.
    ``adaptation``: ``(method, node_state codes, values)`` of the adaptation's reports, one
    per sample of the role's clock (:mod:`aeroguide.ros2.adaptation_topic`)."""
    tm = TopicMap() if topics is None else topics
    clocks = dict(clocks or {})
    if "robot_odometry" in clocks:
        clocks["tf"] = clocks["robot_odometry"]
    times = {role: clocks.get(role, (t, 0.0))[0] for role in RATE_ROLES}
    idx = _decimation(times, rates, frozenset(clocks))
    stamps = {role: seconds_to_ns(times[role], start_ns) for role in RATE_ROLES}
    lags = {role: round(clocks.get(role, (t, 0.0))[1] * NS_PER_S) for role in RATE_ROLES}
    world, odom, base, sensor = tm.world_frame, tm.odom_frame, tm.base_frame, tm.sensor_frame

    def series(role: str, frame: str, child: str | None = None, **fields: np.ndarray):
        i = idx[role]
        return TopicSeries.build(
            ROLE_TYPES[role], stamps[role][i], frame, child,
            **{k: v[i] for k, v in fields.items()},
        )  # fmt: skip

    p_odom = a["odom_position"]
    built = {
        "wrench": series("wrench", sensor, force=a["wrench"]),
        "handle_pose": series("handle_pose", world, position=a["handle_pose"]),
        "robot_odometry": series(
            "robot_odometry", odom, base, position=p_odom, linear=a["odom_velocity"]
        ),
        "velocity_estimate": series("velocity_estimate", world, linear=a["velocity_estimate"]),
        "setpoint": series(
            "setpoint",
            odom,
            base,
            position=a["setpoint_position"],
            linear=a["setpoint_velocity"],
            linear_acceleration=a["setpoint_acceleration"],
        ),
        "guidance_force": series("guidance_force", world, force=a["guidance_force"]),
        "admittance_input": series("admittance_input", world, force=a["admittance_input"]),
        "goal": series("goal", world, position=a["goal"]),
    }
    if "handle_velocity" in a:
        built["handle_velocity"] = series("handle_velocity", world, linear=a["handle_velocity"])
    if ground_truth:
        built |= {
            "gt_human_pose": series("gt_human_pose", world, position=a["gt_human_position"]),
            "gt_human_twist": series("gt_human_twist", world, linear=a["gt_human_velocity"]),
            "gt_robot_odometry": series(
                "gt_robot_odometry",
                odom,
                base,
                position=a["gt_robot_position"],
                linear=a["gt_robot_velocity"],
            ),
            "gt_cable_wrench": series("gt_cable_wrench", world, force=a["gt_cable_force"]),
        }
    streams = [
        Stream(getattr(tm, role), s.msgtype, s.stamp_ns + lags[role], partial(message_at, s))
        for role, s in built.items()
    ]

    if adaptation is not None:
        method, codes, values = adaptation
        i = idx["adaptation"]
        names = [str(NodeState(int(c))) for c in codes[i]]
        streams.append(adaptation_stream(tm.adaptation, stamps["adaptation"][i],
                                         stamps["adaptation"][i] + lags["adaptation"],
                                         method, names, values[i]))  # fmt: skip

    i_tf, t_tf = idx["tf"], stamps["tf"]

    def tf_at(k: int) -> Any:  # built lazily while writing
        i = int(i_tf[k])
        pose = tuple(p_odom[i].tolist())
        return tf_message([Transform(odom, base, pose, stamp_ns=int(t_tf[i]))])

    streams.append(Stream(tm.tf, TF_MESSAGE, t_tf[i_tf] + lags["tf"], tf_at))
    t0 = min(int(v[0]) for v in stamps.values())
    static = [
        Transform(a_, b_, stamp_ns=t0) for a_, b_ in ((world, odom), (base, sensor)) if a_ != b_
    ]
    if static:
        streams.append(
            Stream.of_messages(tm.tf_static, TF_MESSAGE, [t0], [tf_message(static)], latched=True)
        )
    return streams


def write_bag(
    result: SimResult,
    path: str | os.PathLike[str],
    topics: TopicMap | None = None,
    rates: Mapping[str, float] | None = None,
    *,
    start_ns: int = 0,
    ground_truth: bool = True,
    overwrite: bool = False,
    version: int = 9,
) -> Path:
    """Write a simulated run as a ROS 2 bag directory in MCAP storage (atomically).

    Parameters
    ----------
    result : SimResult
        A run of :func:`aeroguide.simulate` (ideal sensing: sensor topics carry the truth) or
        of :func:`aeroguide.sim.realistic.simulate_realistic` with ``keep_samples=True``
        (sensor topics carry every measurement, see :func:`realistic_streams`).
    path : path-like
        Bag directory to create (not ending in ``.mcap``).
    topics : TopicMap, optional
        Topic names and frame ids; default :class:`TopicMap()`.
    rates : mapping of role to float, optional
        Publishing rate [Hz] per role (e.g. ``{"handle_pose": 100, "robot_odometry": 100}``):
        the role publishes every k-th recorded sample, ``k = f_rec / rate``, which must be an
        integer (``f_rec = 1 / (sim.dt · sim.record_every)``; for the sensor and law topics of
        a realistic run, their own rate). Default: every recorded sample on every topic (a
        realistic run: every sensor sample and control tick); ``tf`` follows
        ``robot_odometry`` unless given.
    start_ns : int
        Stamp of ``t = 0`` [ns] (e.g. a wall-clock epoch); default 0.
    ground_truth : bool
        Also write the ``gt_*`` topics.
    overwrite : bool
        Replace a bag already at ``path`` (see :func:`~aeroguide.ros2.bag.write_streams`).
    version : {9, 8}
        rosbag2 format version.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    aeroguide.io.outdir.OutputPathError
        A bag already at ``path`` (without ``overwrite``), or a folder holding other files.
    BagError
        An unknown role or an impossible rate in ``rates``, a realistic run
        without its samples.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from aeroguide import Scenario, simulate
    >>> res = simulate(Scenario().with_updates({"sim.duration": 0.5, "sim.record_every": 10}))
    >>> bag = write_bag(res, pathlib.Path(tempfile.mkdtemp()) / "run")
    >>> sorted(p.name for p in bag.iterdir())
    ['metadata.yaml', 'run.mcap']
    """
    if isinstance(start_ns, bool) or not isinstance(start_ns, int | np.integer) or start_ns < 0:
        raise BagError(f"start_ns = {start_ns!r}: must be an integer >= 0 [ns]")
    make = realistic_streams if result.is_realistic else sim_streams
    streams = make(result, topics, rates, start_ns=int(start_ns), ground_truth=ground_truth)
    custom = {
        "aeroguide.version": aeroguide.__version__,
        "aeroguide.scenario": result.scenario.model_dump_json(),
        "aeroguide.metrics_window": repr(float(result.window)),
        "aeroguide.wrench_convention": "force the cable applies to the robot, -f_c",
        "aeroguide.start_ns": str(int(start_ns)),
    }
    node_config = getattr(result, "node_config", None)  # the node settings the run used
    if node_config is not None:
        custom["aeroguide.node_config"] = node_config.model_dump_json()
    return write_streams(path, streams, custom_data=custom, overwrite=overwrite, version=version)


__all__ = [
    "GROUND_TRUTH_ROLES",
    "realistic_streams",
    "robot_acceleration",
    "sim_streams",
    "streams_of",
    "write_bag",
]
