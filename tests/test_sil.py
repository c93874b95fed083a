"""Software in the loop: the simulated plant, the guidance node, and both over DDS.

Three levels, from exact to real time:

1. :class:`SimulatedPlant` alone. Driven by the robot trajectory of an offline run of
   :func:`aeroguide.simulate` (p_R, v_R and the admittance acceleration a_R of
   ``eqn:admittance``, sent as 100 Hz set-points), it must reproduce that run's human — it
   integrates the same equations (``eqn:humanModel``, ``eqn:cableForce``) and the set-point
   extrapolation ``p + v τ + a τ²/2`` is exact to O(τ³).
2. Plant + :class:`aeroguide.runtime.GuidanceNode` in virtual time (no transport): the closed
   loop must give the offline metrics (the node runs the simulator's law and admittance).
3. ``aeroguide plant`` and ``aeroguide node`` as two processes over DDS on loopback, in real
   time, compared with the offline run (tolerances in :func:`test_sil_over_dds_reaches_the_
   offline_steady_state`); then beside CPU-hogging processes, with the node's flight
   timeouts (:mod:`aeroguide.runtime.pause`: the node's own pauses are not stale sensors).

Scenario (:data:`SIL`): the default system with law Γ and f_z = 15 N. The planar stiffness of
the hanging cable is about f_z / l̄_c, so a larger f_z shortens the slowest transient (the
pendulum-like mode): the offline metrics over [6, 10] s are within 1 % of the saturated
steady state of Theorem ``thm:stability`` (``eqn:cableForce_posCtrlSat``), with the goal
10 m away so that γ stays saturated.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from aeroguide import Scenario, simulate
from aeroguide.analysis.theory import saturated_steady_state
from aeroguide.sim.plant import SimulatedPlant
from aeroguide.sim.result import METRIC_NAMES

SIL = {"controller.f_z": 15.0, "sim.duration": 10.0, "sim.metrics_window": 4.0}
SIL_SETS = [f"{k}={v}" for k, v in SIL.items() if k != "sim.duration"]  # run_sil: duration


@pytest.fixture(scope="module")
def scenario():
    return Scenario().with_updates(SIL)


@pytest.fixture(scope="module")
def offline(scenario):
    return simulate(scenario.with_updates({"sim.record_dt": 0.0}))  # drive_with reads every step


def drive_with(plant: SimulatedPlant, result, every: int = 8):
    """Feed ``plant`` the robot of ``result`` as set-points every ``every`` sensor ticks."""
    from aeroguide.ros2.record import robot_acceleration

    acc = robot_acceleration(result)
    dt = result.scenario.sim.dt
    errs = []
    while plant.t < result.t[-1] - 1e-9:
        if plant.ticks % every == 0:
            i = round(plant.t / dt)
            plant.command(result.t[i], result.p_r[i], result.v_r[i], acc[i])
        s = plant.step()
        i = round(s.t / dt)
        errs.append(np.abs(np.concatenate([s.p_h - result.p_h[i], s.v_h - result.v_h[i]])).max())
    return max(errs)


# ---------------------------------------------------------------------------- the plant


def test_scenario_is_saturated_and_settled(scenario, offline):
    ss = saturated_steady_state(scenario)
    assert offline.metrics["human_speed_mean"] == pytest.approx(ss.human_speed, rel=1e-2)
    assert offline.metrics["cable_force_planar_mean"] == pytest.approx(
        ss.felt_force_planar, rel=1e-2
    )
    assert np.all(np.hypot(*offline.gamma[:, :2].T) == pytest.approx(3.0))


def test_plant_without_setpoints_rests_at_the_equilibrium(scenario):
    plant = SimulatedPlant(scenario)
    x0 = plant.state
    for _ in range(800):
        s = plant.step()
    assert plant.t == pytest.approx(1.0)
    np.testing.assert_allclose(plant.state, x0, atol=1e-12)
    # eqn:regulation:pRRef: the taut cable holds f_z straight up; the sensor reads -f_c
    np.testing.assert_allclose(s.f_c, [0.0, 0.0, scenario.controller.f_z], atol=1e-9)
    assert s.pose_due and plant.pose_every == 8


def test_plant_on_the_offline_robot_reproduces_the_offline_human(scenario, offline):
    plant = SimulatedPlant(scenario)
    assert plant.dt <= scenario.sim.dt
    every_step = scenario.with_updates({"sim.dt": plant.dt, "sim.record_dt": 0.0})
    err = drive_with(plant, simulate(every_step))
    assert err < 1e-7  # same equations, RK4, set-point extrapolation exact to O(τ³)
    m = plant.metrics()
    for k in METRIC_NAMES:
        assert m[k] == pytest.approx(offline.metrics[k], rel=2e-3, abs=1e-6), k


def test_hold_tracking_is_a_coarser_zero_order_hold(scenario):
    res = simulate(
        scenario.with_updates({"sim.dt": 0.000625, "sim.duration": 4.0, "sim.record_dt": 0.0})
    )
    hold = drive_with(SimulatedPlant(scenario, tracking="hold"), res)
    extra = drive_with(SimulatedPlant(scenario), res)
    assert extra < 1e-7 < hold < 1e-2


def test_robot_stops_when_setpoints_stop(scenario):
    plant = SimulatedPlant(scenario, setpoint_timeout=0.05)
    p0 = plant.state[6:9]
    assert plant.command(0.0, p0, [0.1, 0.0, 0.0], [0.0, 0.0, 0.0])
    for _ in range(200):  # 0.25 s
        s = plant.step()
    np.testing.assert_allclose(s.p_r, p0 + np.array([0.1 * 0.05, 0.0, 0.0]), atol=1e-12)
    np.testing.assert_array_equal(s.v_r, 0.0)
    assert plant.first_setpoint_t == 0.0


def test_plant_rejects_stale_and_non_finite_setpoints(scenario):
    plant = SimulatedPlant(scenario)
    p = plant.state[6:9]
    assert plant.command(0.1, p, [0, 0, 0], [0, 0, 0])
    assert not plant.command(0.05, p, [0, 0, 0], [0, 0, 0])  # older than the current one
    assert not plant.command(0.2, [math.nan, 0, 0], [0, 0, 0], [0, 0, 0])
    assert (plant.setpoints_accepted, plant.setpoints_rejected) == (1, 2)


def test_plant_history_bounds_the_log_not_the_metrics(scenario, offline):
    full, short = SimulatedPlant(scenario), SimulatedPlant(scenario, history=1.0)
    drive_with(full, offline)
    drive_with(short, offline)
    assert full.log().shape[0] == 16000  # 10 s of 0.625 ms steps
    assert short.log().shape[0] <= 4096  # 1 s (1600 rows) plus the buffer's slack
    assert short.metrics(0.9) == full.metrics(0.9)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"pose_rate": 300.0}, "pose_rate = 300.0 Hz must divide wrench_rate = 800.0"),
        ({"wrench_rate": -1.0}, "wrench_rate = -1.0: must be a finite rate"),
        ({"setpoint_timeout": 0.0}, "setpoint_timeout = 0.0"),
        ({"tracking": "mpc"}, "tracking = 'mpc'"),
        ({"history": -1.0}, "history = -1.0"),
    ],
)
def test_plant_rejects_bad_options(scenario, kwargs, match):
    with pytest.raises(ValueError, match=match):
        SimulatedPlant(scenario, **kwargs)


# --------------------------------------------------------- closed loop, virtual time


@pytest.mark.parametrize("rate", [800.0, 200.0])
def test_node_and_plant_in_virtual_time_give_the_offline_metrics(scenario, offline, rate):
    from aeroguide.runtime import GuidanceNode, NodeConfig, NodeState

    plant = SimulatedPlant(scenario)
    node = GuidanceNode(scenario, NodeConfig(rate_hz=rate))
    node.start(0.0)
    x = plant.state
    node.on_wrench(0.0, [0.0, 0.0, -scenario.controller.f_z])
    node.on_handle_pose(0.0, x[0:3])
    node.on_odometry(0.0, x[6:9], x[9:12])
    ticks_per_step = round(800.0 / rate)
    states = set()
    while plant.t < scenario.sim.duration - 1e-9:
        if plant.ticks % ticks_per_step == 0:
            sp = node.step(plant.t)
            states.add(sp.state)
            assert sp.valid and plant.command(sp.t, sp.p, sp.v, sp.a)
        s = plant.step()
        node.on_wrench(s.t, -s.f_c)
        if s.pose_due:
            node.on_handle_pose(s.t, s.p_h)
            node.on_odometry(s.t, s.p_r, s.v_r)
    assert states == {NodeState.GUIDING}
    m = plant.metrics()
    for k in ("human_speed_mean", "cable_force_planar_mean", "force_error_mean"):
        assert m[k] == pytest.approx(offline.metrics[k], rel=1e-3), k
    assert m["slack_fraction"] == offline.metrics["slack_fraction"] == 0.0


# -------------------------------------------------------------------- over DDS, real time


def test_sil_over_dds_reaches_the_offline_steady_state(scenario, tmp_path):
    """``aeroguide node`` and ``aeroguide plant`` as separate processes, DDS on loopback.

    The node runs at 200 Hz (fewer writes on a shared 2-core machine) with stream timeouts
    of 0.25–0.3 s: CI machines stall a process for up to ~0.1 s, which with the flight
    default (50 ms) would be reported as a stale wrench and make the node brake — correct
    for a flight, but not what this test measures.

    Tolerance 5 % on the mean speed, felt force and force error. Sources of difference from
    the offline run: the law sampled at 200 Hz and held (offline: 1 kHz), the node's force
    held from the newest 800 Hz sample, odometry at 100 Hz for p_R in Γ, DDS latency (the
    plant extrapolates each set-point from its stamp, which removes most of it), the start of
    guidance (within a set-point period) and scheduling jitter (the plant catches
    up after a stall, the node skips ticks). The plant waits for the node's first set-point
    before it starts its clock (``--wait-for-setpoint``), so that both start together.
    Measured: below 0.5 %.
    """
    pytest.importorskip("cyclonedds")
    from aeroguide.experiments.sil import offline_metrics, run_sil
    from aeroguide.runtime import GuidanceNode, NodeConfig

    # Compile (or load) the numba kernels here, so that both processes load them from the
    # cache instead of compiling them while the other one runs.
    SimulatedPlant(scenario)
    GuidanceNode(scenario, NodeConfig(rate_hz=200.0))
    timeouts = ["timeouts.wrench=0.25", "timeouts.handle_pose=0.3", "timeouts.odometry=0.3"]
    # The plant's force sensor is mounted rotated in the body; the node (--wrench-axes auto)
    # has only /tf_static to put the wrench back into world axes.
    run = run_sil(
        SIL_SETS,
        node_args=["--rate", "200", *(a for t in timeouts for a in ("--node-set", t))],
        plant_args=["--sensor-rpy", "0,90,30"],
        duration=SIL["sim.duration"],
        workdir=tmp_path,
    )
    p, n = run.plant, run.node

    start = p["first_setpoint_t"]
    assert start is not None and p["setpoints"]["accepted"] > 0
    ref = offline_metrics(p)
    print("SIL plant", json.dumps({k: p[k] for k in ("metrics", "late_ticks", "max_lag_ms")}))
    print("SIL offline", json.dumps(ref))
    print("SIL node", json.dumps({k: n[k] for k in ("latency_ms", "missed_deadlines", "states")}))
    assert p["window"] == 4.0 and set(p["metrics"]) == set(METRIC_NAMES)
    for k in ("human_speed_mean", "cable_force_planar_mean", "force_error_mean"):
        assert p["metrics"][k] == pytest.approx(ref[k], rel=0.05), k
    assert p["metrics"]["slack_fraction"] == ref["slack_fraction"] == 0.0

    assert n["received"]["wrench"] > 0 and n["setpoints_sent"] > 0
    assert "by tf_static" in n["wrench_frames"]["force_sensor"]
    assert n["states"].get("guiding", 0) > 0
    assert isinstance(n["missed_deadlines"], int) and n["missed_deadlines"] >= 0
    for name in ("input_to_setpoint", "sensor_to_setpoint", "transport", "step"):
        s = n["latency_ms"][name]
        assert s["count"] > 0 and 0 <= s["p50"] <= s["p99"] <= s["max"], name
    assert n["diagnostics"]["streams"]["wrench"]["accepted"] > 0


# ------------------------------------------------------------- the node loop, in-process


@pytest.mark.parametrize("wrench_axes", ["body", "auto", "sensor"])
def test_node_loop_reads_body_axes_and_a_measured_velocity(scenario, wrench_axes):
    """run_node on live topics fed by a thread: odometry rotated 90° about z, the wrench in
    body axes, v_H from a measured-velocity topic. The node must guide on them, with the
    wrench rotated into world axes: at rest, the first guided acceleration is
    eqn:admittance ``a = M_A⁻¹(u_A − f_c)`` with u_A = γ = (3, 0, 15) N (saturated, goal
    along +x) and f_c = −R·(0, −1, −15) = (−1, 0, 15) N: a = (0.8, 0, 0) m/s².

    With "auto" and "sensor" the force sensor is mounted rolled by 90° and pitched by 30° in
    the body; its wrench is in its own axes, and only /tf_static (latched, published before
    the node starts) says so."""
    pytest.importorskip("cyclonedds")
    import threading
    import time

    from scipy.spatial.transform import Rotation

    from aeroguide.ros2 import dds_types as D
    from aeroguide.ros2.dds import DdsBus, free_domain_id, loopback_config
    from aeroguide.ros2.node_loop import run_node
    from aeroguide.ros2.topics import TopicMap
    from aeroguide.runtime import NodeConfig

    d = free_domain_id()
    tm = TopicMap()
    yaw90 = (0.0, 0.0, math.sqrt(0.5), math.sqrt(0.5))
    p_r = scenario.initial_state()[6:9]
    f_body = np.array([0.0, -1.0, -15.0])
    mount = Rotation.from_euler("xy", [90, 30], degrees=True)
    if wrench_axes == "body":
        mount = Rotation.identity()
    f_sensor = tuple(mount.inv().apply(f_body))
    with DdsBus(d, loopback_config(d)) as bus:
        w = {r: bus.role_writer(tm, r) for r in ("wrench", "handle_pose", "robot_odometry")}
        if wrench_axes != "body":
            w_tf = bus.role_writer(tm, "tf_static")
            w_tf.write(D.tf_message(time.time_ns(), [("base_link", "force_sensor", (0, 0, 0),
                                                      tuple(mount.as_quat()))]))  # fmt: skip
        w_v = bus.writer("/vicon/handle_twist", D.TwistStamped)
        sp_reader = bus.role_reader(tm, "setpoint")
        done = threading.Event()
        sps: list = []

        def feed():
            while not done.is_set():
                ns = time.time_ns()
                w["wrench"].write(D.wrench_stamped(ns, "force_sensor", f_sensor))
                w["handle_pose"].write(D.pose_stamped(ns, "world", (0, 0, 0)))
                w["robot_odometry"].write(
                    D.odometry(ns, "odom", "base_link", p_r, (0, 0, 0), orientation=yaw90)
                )
                w_v.write(D.twist_stamped(ns, "world", (0, 0, 0)))
                sps.extend(sp_reader.take())
                time.sleep(0.005)

        feeder = threading.Thread(target=feed, daemon=True)
        feeder.start()
        try:
            cfg = NodeConfig(rate_hz=100.0, estimator={"method": "measured"}).with_updates(
                {"timeouts.wrench": 0.5, "timeouts.handle_pose": 0.5, "timeouts.odometry": 0.5,
                 "timeouts.handle_velocity": 0.5}
            )  # fmt: skip
            rep = run_node(
                scenario, bus, tm, cfg, duration=1.0, wrench_axes=wrench_axes,
                handle_velocity_topic="/vicon/handle_twist",
            )  # fmt: skip
        finally:
            done.set()
            feeder.join()
    assert rep.received["handle_velocity"] > 0 and rep.received["wrench"] > 0
    assert rep.states.get("guiding", 0) > 0
    assert rep.diagnostics["streams"]["handle_velocity"]["accepted"] > 0
    assert sps and all(m.joint_names == ["base_link"] for m in sps)
    assert sps[-1].header.frame_id == "odom"
    acc = [D.vec3(m.points[0].accelerations[0].linear) for m in sps]
    first = next(a for a in acc if a != (0.0, 0.0, 0.0))
    np.testing.assert_allclose(first, [0.8, 0.0, 0.0], atol=1e-9)
    if wrench_axes != "body":
        assert "by tf_static" in rep.wrench_frames["force_sensor"]


# ------------------------------------------------------------------- under CPU load


def test_sil_beside_cpu_hogs_keeps_guiding_through_the_nodes_own_pauses(scenario):
    """Plant and node over DDS with two busy-loop processes beside them (both cores), the
    node at 200 Hz with the flight timeouts (50 ms wrench, 100 ms pose and odometry): the
    scheduler pauses both processes for tens of ms. Asserted are only properties that hold
    on any machine: both processes end cleanly, every set-point is usable, the counters of
    missed deadlines and own pauses agree with each other, and the walking speed is within
    a generous band of the offline run (a degraded phase brakes the robot: slower, never
    faster). The measured figures, with the self-pause rule on and off, are in
    ``benchmarks/sil_load_results.md`` (``python benchmarks/bench_sil_load.py``)."""
    pytest.importorskip("cyclonedds")
    from aeroguide.experiments.sil import offline_metrics, run_sil
    from aeroguide.runtime import GuidanceNode, NodeConfig

    SimulatedPlant(scenario)  # compile (or load) the kernels before the processes start
    GuidanceNode(scenario, NodeConfig(rate_hz=200.0))
    run = run_sil(SIL_SETS, node_args=["--rate", "200"], duration=8.0, hogs=2, budget=25.0)
    p, n = run.plant, run.node
    d = n["diagnostics"]
    print("SIL load", json.dumps({"degraded_share": run.degraded_share, "states": n["states"],
          "missed": n["missed_deadlines"], "plant_lag_ms": p["max_lag_ms"],
          **{k: d[k] for k in ("deadline_misses",
          "self_pauses", "self_pause_steps", "self_pause_max_s", "long_pauses")}}))  # fmt: skip
    assert p["setpoints"]["rejected"] == 0  # every set-point the node sent was finite
    assert sum(n["states"].values()) == n["ticks"] == d["steps"] - 1  # + the final stop step
    assert 0 <= d["self_pauses"] <= d["self_pause_steps"] <= d["steps"]
    assert d["self_pause_max_s"] >= 0.0 and d["long_pauses"] >= 0
    if d["self_pauses"]:  # a bridged pause is a step later than 1.5 periods
        assert d["self_pause_max_s"] > 0.5 / 200 and d["deadline_misses"] >= d["self_pauses"]
    if p["first_setpoint_t"] is None:
        pytest.skip("machine overloaded: no set-point reached the plant within 25 s")
    assert p["setpoints"]["accepted"] > 0
    speed, ref = p["metrics"]["human_speed_mean"], offline_metrics(p)["human_speed_mean"]
    assert speed <= 1.1 * ref
    # A plant that falls more than 0.25 s behind the wall clock, or cannot run its 8 s
    # within the budget (an overloaded machine), delivers sensor data older than every
    # timeout: the node must brake then, and the speed says nothing about the node.
    if p["max_lag_ms"] < 250.0 and p["duration"] == pytest.approx(8.0):
        assert speed >= 0.5 * ref
