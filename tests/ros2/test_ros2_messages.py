"""CDR of every message type: round trip, and bytes equal to an independent encoder.

The independent path is ``mcap_ros2``'s CDR encoder/decoder, driven by the ROS 2 Jazzy
``.msg`` definitions written out below by hand (comments and constants stripped), not by the
definitions of rosbags' typestore that our messages come from. The RIHS01 type hashes are
compared with the values ROS 2 Jazzy publishes (``ros2 topic info --verbose``).
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("rosbags")
pytest.importorskip("mcap_ros2")

from hypothesis import given, settings
from hypothesis import strategies as st
from mcap_ros2._dynamic import generate_dynamic, serialize_dynamic

from aeroguide.ros2 import messages as M
from aeroguide.ros2 import series as S
from aeroguide.ros2.topics import (
    MULTI_DOF_TRAJECTORY,
    ODOMETRY,
    POSE_STAMPED,
    TF_MESSAGE,
    TWIST_STAMPED,
    WRENCH_STAMPED,
)

SEP = "\n" + "=" * 80 + "\n"
_DEFS = {
    "std_msgs/Header": "builtin_interfaces/Time stamp\nstring frame_id",
    "geometry_msgs/Vector3": "float64 x\nfloat64 y\nfloat64 z",
    "geometry_msgs/Point": "float64 x\nfloat64 y\nfloat64 z",
    "geometry_msgs/Quaternion": "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1",
    "geometry_msgs/Pose": "Point position\nQuaternion orientation",
    "geometry_msgs/Twist": "Vector3 linear\nVector3 angular",
    "geometry_msgs/Wrench": "Vector3 force\nVector3 torque",
    "geometry_msgs/PoseWithCovariance": "Pose pose\nfloat64[36] covariance",
    "geometry_msgs/TwistWithCovariance": "Twist twist\nfloat64[36] covariance",
    "geometry_msgs/Transform": "Vector3 translation\nQuaternion rotation",
    "geometry_msgs/TransformStamped": "std_msgs/Header header\nstring child_frame_id\n"
    "Transform transform",
    "trajectory_msgs/MultiDOFJointTrajectoryPoint": "geometry_msgs/Transform[] transforms\n"
    "geometry_msgs/Twist[] velocities\ngeometry_msgs/Twist[] accelerations\n"
    "builtin_interfaces/Duration time_from_start",
}
_TOP = {
    WRENCH_STAMPED: (
        "std_msgs/Header header\nWrench wrench",
        ["std_msgs/Header", "geometry_msgs/Wrench", "geometry_msgs/Vector3"],
    ),
    POSE_STAMPED: (
        "std_msgs/Header header\nPose pose",
        [
            "std_msgs/Header",
            "geometry_msgs/Pose",
            "geometry_msgs/Point",
            "geometry_msgs/Quaternion",
        ],
    ),
    TWIST_STAMPED: (
        "std_msgs/Header header\nTwist twist",
        ["std_msgs/Header", "geometry_msgs/Twist", "geometry_msgs/Vector3"],
    ),
    ODOMETRY: (
        "std_msgs/Header header\nstring child_frame_id\n"
        "geometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist",
        [
            "std_msgs/Header",
            "geometry_msgs/PoseWithCovariance",
            "geometry_msgs/Pose",
            "geometry_msgs/Point",
            "geometry_msgs/Quaternion",
            "geometry_msgs/TwistWithCovariance",
            "geometry_msgs/Twist",
            "geometry_msgs/Vector3",
        ],
    ),
    MULTI_DOF_TRAJECTORY: (
        "std_msgs/Header header\nstring[] joint_names\nMultiDOFJointTrajectoryPoint[] points",
        [
            "std_msgs/Header",
            "trajectory_msgs/MultiDOFJointTrajectoryPoint",
            "geometry_msgs/Transform",
            "geometry_msgs/Vector3",
            "geometry_msgs/Quaternion",
            "geometry_msgs/Twist",
        ],
    ),
    TF_MESSAGE: (
        "geometry_msgs/TransformStamped[] transforms",
        [
            "geometry_msgs/TransformStamped",
            "std_msgs/Header",
            "geometry_msgs/Transform",
            "geometry_msgs/Vector3",
            "geometry_msgs/Quaternion",
        ],
    ),
}


def ros2_schema(msgtype: str) -> str:
    """Concatenated ``ros2msg`` schema of ``msgtype``, as rosbag2 embeds it in MCAP."""
    body, deps = _TOP[msgtype]
    return body + "".join(f"{SEP}MSG: {d}\n{_DEFS[d]}" for d in deps) + "\n"


ROS2_JAZZY_RIHS01 = {
    WRENCH_STAMPED: "8dc3deaf06b2ab281f9f9a742a8961c328ca7cec16e3fd6586d3a5c83fa78f77",
    POSE_STAMPED: "10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8",
    TWIST_STAMPED: "5f0fcd4f81d5d06ad9b4c4c63e3ea51b82d6ae4d0558f1d475229b1121db6f64",
    ODOMETRY: "3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0",
    MULTI_DOF_TRAJECTORY: "3a18fd095292a65cfde8833c72985a30af981f3ec44494655c6267262b443a4a",
    TF_MESSAGE: "e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087",
}
"""RIHS01 hashes of ROS 2 Jazzy (as ``ros2 topic info --verbose`` and rmw_zenoh report)."""


def _v(a):
    return {"x": float(a[0]), "y": float(a[1]), "z": float(a[2])}


def _q(a):
    return {**_v(a[:3]), "w": float(a[3])}


def _hdr(ns, frame):
    return {"stamp": {"sec": ns // 10**9, "nanosec": ns % 10**9}, "frame_id": frame}


def plain(msgtype: str, s: S.TopicSeries, i: int) -> dict:
    """Message ``i`` of ``s`` as a plain dict, built from the arrays (not from our builders)."""
    f, ns, frame = s.fields, int(s.stamp_ns[i]), s.frame_id
    child = s.child_frame_ids[0] if s.child_frame_ids else ""
    if msgtype == WRENCH_STAMPED:
        return {
            "header": _hdr(ns, frame),
            "wrench": {"force": _v(f["force"][i]), "torque": _v(f["torque"][i])},
        }
    if msgtype == POSE_STAMPED:
        return {
            "header": _hdr(ns, frame),
            "pose": {"position": _v(f["position"][i]), "orientation": _q(f["orientation"][i])},
        }
    if msgtype == TWIST_STAMPED:
        return {
            "header": _hdr(ns, frame),
            "twist": {"linear": _v(f["linear"][i]), "angular": _v(f["angular"][i])},
        }
    pose = {"position": _v(f["position"][i]), "orientation": _q(f["orientation"][i])}
    twist = {"linear": _v(f["linear"][i]), "angular": _v(f["angular"][i])}
    if msgtype == ODOMETRY:
        return {
            "header": _hdr(ns, frame),
            "child_frame_id": child,
            "pose": {"pose": pose, "covariance": [0.0] * 36},
            "twist": {"twist": twist, "covariance": [0.0] * 36},
        }
    point = {
        "transforms": [{"translation": pose["position"], "rotation": pose["orientation"]}],
        "velocities": [twist],
        "accelerations": [
            {"linear": _v(f["linear_acceleration"][i]), "angular": _v(f["angular_acceleration"][i])}
        ],
        "time_from_start": {"sec": 0, "nanosec": 0},
    }
    return {"header": _hdr(ns, frame), "joint_names": [child], "points": [point]}


def random_series(msgtype: str, rng: np.random.Generator, n: int = 5) -> S.TopicSeries:
    fields = {}
    for name, width in S.FIELDS[msgtype].items():
        a = rng.normal(scale=10.0, size=(n, width))
        if name == "orientation":
            a /= np.linalg.norm(a, axis=1, keepdims=True)
        fields[name] = a
    stamps = rng.integers(-(2**40), 2**62, size=n)  # negative and past-2038 sec values fit
    stamps[0] = 0
    return S.TopicSeries.build(
        msgtype,
        stamps // 4,
        "frame_Ä",
        "child/link" if msgtype in (ODOMETRY, MULTI_DOF_TRAJECTORY) else None,
        **fields,
    )


ARRAY_TYPES = list(S.FIELDS)


def as_plain(obj):
    """Nested values of an mcap_ros2 decoded message (lists, dicts of its slots, scalars)."""
    if isinstance(obj, list | tuple):
        return [as_plain(x) for x in obj]
    if hasattr(obj, "__slots__"):
        return {k: as_plain(getattr(obj, k)) for k in obj.__slots__}
    return obj


@pytest.mark.parametrize("msgtype", ARRAY_TYPES)
def test_bytes_equal_independent_encoder_and_round_trip(msgtype):
    rng = np.random.default_rng(abs(hash(msgtype)) % 2**32)
    s = random_series(msgtype, rng)
    encode = serialize_dynamic(msgtype, ros2_schema(msgtype))[msgtype]
    decode = generate_dynamic(msgtype, ros2_schema(msgtype))[msgtype]
    msgs = S.to_messages(s)
    for i, msg in enumerate(msgs):
        data = M.serialize(msg)
        assert data == encode(plain(msgtype, s, i)), f"{msgtype} message {i}"
        assert data[:4] == b"\x00\x01\x00\x00"  # CDR little-endian encapsulation
        theirs = decode(data)
        assert theirs.header.stamp.sec * 10**9 + theirs.header.stamp.nanosec == s.stamp_ns[i]
    back = S.to_series(msgtype, [M.deserialize(M.serialize(m), msgtype) for m in msgs])
    np.testing.assert_array_equal(back.stamp_ns, s.stamp_ns)
    assert back.frame_ids == s.frame_ids and back.child_frame_ids == s.child_frame_ids
    for name in S.FIELDS[msgtype]:
        np.testing.assert_array_equal(back[name], s[name])  # bit-exact float64


def test_tf_message_bytes_equal_independent_encoder():
    trs = [
        M.Transform("world", "odom", stamp_ns=5),
        M.Transform("base_link", "force_sensor", (0.0, 0.0, -0.1), (1.0, 0.0, 0.0, 0.0), 7),
    ]
    data = M.serialize(M.tf_message(trs))
    encode = serialize_dynamic(TF_MESSAGE, ros2_schema(TF_MESSAGE))[TF_MESSAGE]
    ref = {
        "transforms": [
            {
                "header": _hdr(tr.stamp_ns, tr.parent),
                "child_frame_id": tr.child,
                "transform": {"translation": _v(tr.translation), "rotation": _q(tr.rotation)},
            }
            for tr in trs
        ]
    }
    assert data == encode(ref)
    assert M.transforms_of(M.deserialize(data, TF_MESSAGE)) == trs


@pytest.mark.parametrize("msgtype", [*ARRAY_TYPES, TF_MESSAGE])
def test_type_hash_is_ros2_jazzy(msgtype):
    assert M.message_definition(msgtype)[1] == "RIHS01_" + ROS2_JAZZY_RIHS01[msgtype]


@pytest.mark.parametrize("msgtype", ARRAY_TYPES)
def test_embedded_definition_decodes_like_ros2_definition(msgtype):
    """The definition we embed in bags parses (mcap_ros2) into the same message."""
    s = random_series(msgtype, np.random.default_rng(1), n=1)
    data = M.serialize(S.to_messages(s)[0])
    ours = generate_dynamic(msgtype, M.message_definition(msgtype)[0])[msgtype](data)
    ref = generate_dynamic(msgtype, ros2_schema(msgtype))[msgtype](data)
    assert as_plain(ours) == as_plain(ref)  # same values (class names may differ)


@settings(max_examples=200, deadline=None)
@given(st.integers(min_value=-(2**31) * 10**9, max_value=(2**31 - 1) * 10**9 + 999_999_999))
def test_time_msg_round_trip_exact(ns):
    m = M.time_msg(ns)
    assert 0 <= m.nanosec < 10**9
    assert M.time_ns(m) == ns


@settings(max_examples=200, deadline=None)
@given(st.integers(min_value=-(10**15), max_value=10**15))
def test_seconds_to_ns_is_nearest_nanosecond(ns):
    # Below ~2.2e6 s a float64 resolves better than 0.5 ns, so the nearest ns is ns itself.
    assert int(M.seconds_to_ns(ns / 1e9)) == ns
    assert int(M.seconds_to_ns(ns / 1e9, offset_ns=7)) == ns + 7


def test_seconds_to_ns_sim_grid_and_errors():
    k = np.arange(0, 60001, 10)
    np.testing.assert_array_equal(M.seconds_to_ns(k * 1e-3), k * 1_000_000)
    with pytest.raises(ValueError, match=r"finite"):
        M.seconds_to_ns([0.0, np.nan])
    with pytest.raises(ValueError, match=r"int32"):
        M.time_msg(2**31 * 10**9)


def test_build_rejects_bad_shapes_fields_and_types():
    with pytest.raises(ValueError, match=r"force: shape must be \(2, 3\)"):
        S.TopicSeries.build(WRENCH_STAMPED, [0, 1], "f", force=np.zeros((2, 2)))
    with pytest.raises(ValueError, match=r"unknown fields"):
        S.TopicSeries.build(WRENCH_STAMPED, [0], "f", position=np.zeros((1, 3)))
    with pytest.raises(ValueError, match=r"not supported"):
        S.TopicSeries.build("std_msgs/msg/String", [0], "f")
    with pytest.raises(ValueError, match=r"child_frame_id"):
        S.TopicSeries.build(ODOMETRY, [0], "odom")


def test_defaults_identity_orientation_and_mixed_frames():
    s = S.TopicSeries.build(POSE_STAMPED, [0, 1], "world")
    np.testing.assert_array_equal(s["orientation"], [M.IDENTITY, M.IDENTITY])
    msgs = [M.pose_stamped(0, "a", (0, 0, 0)), M.pose_stamped(1, "b", (0, 0, 0))]
    mixed = S.to_series(POSE_STAMPED, msgs)
    assert mixed.frame_ids == ("a", "b")
    with pytest.raises(ValueError, match=r"exactly one"):
        _ = mixed.frame_id


def test_setpoint_without_velocities_reads_nan():
    m = M.multi_dof_setpoint(0, "odom", "base_link", (1, 2, 3), (0, 0, 0), (0, 0, 0))
    m.points[0].velocities.clear()
    s = S.to_series(MULTI_DOF_TRAJECTORY, [m])
    assert np.isnan(s["linear"]).all() and s["position"].tolist() == [[1.0, 2.0, 3.0]]
    m.points.clear()
    with pytest.raises(ValueError, match=r"without a point"):
        S.to_series(MULTI_DOF_TRAJECTORY, [m])
