"""A simulated run as a bag, read back by the independent MCAP reader (mcap + mcap_ros2)."""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import pytest

pytest.importorskip("rosbags")
pytest.importorskip("mcap_ros2")

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from aeroguide import Scenario
from aeroguide.model import rhs
from aeroguide.ros2.bag import BagError, bag_info, read_bag
from aeroguide.ros2.record import GROUND_TRUTH_ROLES, robot_acceleration, write_bag
from aeroguide.ros2.topics import ROLE_TYPES, TopicMap
from aeroguide.state import V_R

N = 201  # samples of the 2 s run recorded every 10 ms, t = 0..2 s


def read_independently(bag):
    """Topic → (schema name, [(log_time, decoded message)]) with mcap + mcap_ros2 only."""
    out = defaultdict(lambda: ["", []])
    (mcap_file,) = bag.glob("*.mcap")
    with open(mcap_file, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            assert channel.message_encoding == "cdr" and schema.encoding == "ros2msg"
            out[channel.topic][0] = schema.name
            out[channel.topic][1].append((message.log_time, decoded))
    return dict(out)


@pytest.fixture(scope="module")
def indep(sim_bag):
    return read_independently(sim_bag)


def vec(m):
    return [m.x, m.y, m.z]


def stamp(h):
    return h.stamp.sec * 10**9 + h.stamp.nanosec


def test_topics_types_and_counts(indep, sim_result):
    tm = TopicMap()
    assert len(sim_result.t) == N
    # not measured, no adaptation of b_A
    roles = {r: t for r, t in ROLE_TYPES.items() if r not in ("handle_velocity", "adaptation")}
    assert set(indep) == {getattr(tm, r) for r in roles}
    for role, msgtype in roles.items():
        schema, msgs = indep[getattr(tm, role)]
        assert schema == msgtype, role
        assert len(msgs) == (1 if role == "tf_static" else N), role


def test_stamps_are_exact_sim_times_and_log_times(indep, sim_result):
    ns = np.round(sim_result.t * 1e9).astype(np.int64)  # t_k = k·10 ms: exact in ns
    assert ns[-1] == 2_000_000_000
    for topic, (schema, msgs) in indep.items():
        if schema == "tf2_msgs/msg/TFMessage":
            continue
        assert [stamp(m.header) for _, m in msgs] == ns.tolist(), topic
        assert [log for log, _ in msgs] == ns.tolist(), topic


def test_values_and_frames(indep, sim_result):
    tm, r = TopicMap(), sim_result
    get = {topic: [m for _, m in msgs] for topic, (_, msgs) in indep.items()}
    w = get[tm.wrench]
    assert {m.header.frame_id for m in w} == {"force_sensor"}
    # the sensor measures the cable's force on the robot: -f_c (eqn:cableForce)
    np.testing.assert_array_equal([vec(m.wrench.force) for m in w], -r.f_c)
    np.testing.assert_array_equal([vec(m.wrench.torque) for m in w], 0.0)
    np.testing.assert_array_equal([vec(m.wrench.force) for m in get[tm.gt_cable_wrench]], r.f_c)
    for topic in (tm.handle_pose, tm.gt_human_pose):
        msgs = get[topic]
        assert {m.header.frame_id for m in msgs} == {"world"}
        np.testing.assert_array_equal([vec(m.pose.position) for m in msgs], r.p_h)
        assert {(m.pose.orientation.x, m.pose.orientation.w) for m in msgs} == {(0.0, 1.0)}
    for topic in (tm.velocity_estimate, tm.gt_human_twist):
        np.testing.assert_array_equal([vec(m.twist.linear) for m in get[topic]], r.v_h)
    for topic in (tm.robot_odometry, tm.gt_robot_odometry):
        msgs = get[topic]
        assert {(m.header.frame_id, m.child_frame_id) for m in msgs} == {("odom", "base_link")}
        np.testing.assert_array_equal([vec(m.pose.pose.position) for m in msgs], r.p_r)
        np.testing.assert_array_equal([vec(m.twist.twist.linear) for m in msgs], r.v_r)
        assert all(list(m.pose.covariance) == [0.0] * 36 for m in msgs)
    np.testing.assert_array_equal([vec(m.wrench.force) for m in get[tm.guidance_force]], r.gamma)
    np.testing.assert_array_equal([vec(m.wrench.force) for m in get[tm.admittance_input]], r.u_a)
    goals = r.scenario.reference.goals[r.goal_index]
    np.testing.assert_array_equal([vec(m.pose.position) for m in get[tm.goal]], goals)


def test_setpoint_is_the_admittance_reference(indep, sim_result):
    """p_R, v_R and a_R from eqn:admittance, checked against the plant's rhs per sample."""
    r = sim_result
    msgs = [m for _, m in indep[TopicMap().setpoint][1]]
    assert {(m.header.frame_id, tuple(m.joint_names)) for m in msgs} == {("odom", ("base_link",))}
    pts = [m.points[0] for m in msgs]
    np.testing.assert_array_equal([vec(p.transforms[0].translation) for p in pts], r.p_r)
    np.testing.assert_array_equal([vec(p.velocities[0].linear) for p in pts], r.v_r)
    s = r.scenario
    u_full = np.hstack([r.u_a, np.tile(s.human.u_h, (N, 1)), np.tile(s.robot.delta, (N, 1))])
    a_ref = np.array([rhs(t, x, u, s)[V_R] for t, x, u in zip(r.t, r.x, u_full, strict=True)])
    np.testing.assert_allclose(
        [vec(p.accelerations[0].linear) for p in pts], a_ref, rtol=1e-12, atol=1e-12
    )
    np.testing.assert_allclose(robot_acceleration(r), a_ref, rtol=1e-12, atol=1e-12)


def test_transforms(indep, sim_result):
    ((_, static),) = indep["/tf_static"][1]
    pairs = {(t.header.frame_id, t.child_frame_id) for t in static.transforms}
    assert pairs == {("world", "odom"), ("base_link", "force_sensor")}
    dyn = [m for _, m in indep["/tf"][1]]
    assert {(m.transforms[0].header.frame_id, m.transforms[0].child_frame_id) for m in dyn} == {
        ("odom", "base_link")
    }
    np.testing.assert_array_equal(
        [vec(m.transforms[0].transform.translation) for m in dyn], sim_result.p_r
    )


def test_custom_data_holds_the_scenario(sim_bag, sim_result):
    custom = bag_info(sim_bag).custom_data
    assert Scenario.model_validate_json(custom["aeroguide.scenario"]) == sim_result.scenario
    assert float(custom["aeroguide.metrics_window"]) == sim_result.window == 1.0
    assert "-f_c" in custom["aeroguide.wrench_convention"]


def test_rates_offset_ground_truth_and_names(sim_result, tmp_path):
    tm = TopicMap(wrench="/rokubi/wrench", sensor_frame="rokubi")
    bag = write_bag(
        sim_result,
        tmp_path / "b",
        tm,
        {"handle_pose": 50.0, "tf": 25.0},
        start_ns=1_700_000_000_123_456_789,
        ground_truth=False,
    )
    info = bag_info(bag)
    assert not {getattr(tm, r) for r in GROUND_TRUTH_ROLES} & set(info.topics)
    assert info.counts[tm.handle_pose] == 101 and info.counts["/tf"] == 51
    assert info.counts[tm.robot_odometry] == N
    assert info.counts["/rokubi/wrench"] == N
    data = read_bag(bag, [tm.handle_pose, "/rokubi/wrench"])
    pose = data[tm.handle_pose]
    assert pose.stamp_ns[0] == 1_700_000_000_123_456_789
    assert np.all(np.diff(pose.stamp_ns) == 20_000_000)
    np.testing.assert_array_equal(pose["position"], sim_result.p_h[::2])
    assert data["/rokubi/wrench"].frame_id == "rokubi"
    odo = bag_info(write_bag(sim_result, tmp_path / "c", rates={"robot_odometry": 50.0}))
    assert odo.counts["/tf"] == odo.counts["/aeroguide/robot/odometry"] == 101  # tf follows


def test_rate_and_argument_errors(sim_result, tmp_path):
    with pytest.raises(BagError, match=r"unknown roles \['pose'\]"):
        write_bag(sim_result, tmp_path / "a", rates={"pose": 10.0})
    with pytest.raises(BagError, match=r"exceeds the recorded rate 100 Hz"):
        write_bag(sim_result, tmp_path / "a", rates={"wrench": 800.0})
    with pytest.raises(BagError, match=r"30.0 Hz does not divide .* 100 Hz; .* 25 and 33.3333 Hz"):
        write_bag(sim_result, tmp_path / "a", rates={"wrench": 30.0})
    with pytest.raises(BagError, match=r"finite rate > 0"):
        write_bag(sim_result, tmp_path / "a", rates={"wrench": 0.0})
    with pytest.raises(BagError, match=r"start_ns"):
        write_bag(sim_result, tmp_path / "a", start_ns=-1)
    assert not any(tmp_path.iterdir())
