"""ROS 2 types on Cyclone DDS: names, CDR bytes equal to rosbags' ROS 2 encoding, transport.

The reference encoder is rosbags' typestore of ROS 2 Jazzy (``Stores.ROS2_JAZZY``), fed by the
:mod:`aeroguide.ros2.messages` builders; the DDS samples are built either from those
messages (:func:`aeroguide.ros2.dds_convert.from_typestore`) or directly (the
``dds_types`` builders the real-time loops use). Every DDS test runs on the loopback-only
configuration in a domain of its own.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest

pytest.importorskip("cyclonedds")
pytest.importorskip("rosbags")

from hypothesis import given, settings
from hypothesis import strategies as st

from aeroguide.ros2 import dds_convert as C
from aeroguide.ros2 import dds_types as D
from aeroguide.ros2 import messages as M
from aeroguide.ros2.dds import (
    DdsBus,
    free_domain_id,
    loopback_config,
    ros_qos,
    ros_topic,
)
from aeroguide.ros2.topics import ROLE_TYPES, TopicMap

finite = st.floats(-1e6, 1e6, allow_nan=False)
vec3 = st.tuples(finite, finite, finite)
quat = st.tuples(finite, finite, finite, finite)
stamp = st.integers(-(2**31) * 10**9, (2**31 - 1) * 10**9 + 999_999_999)
frame = st.text(st.characters(min_codepoint=33, max_codepoint=126), min_size=0, max_size=12)


def cdr(sample) -> bytes:
    """The bytes a DataWriter with :func:`ros_qos` (XCDR1) hands to the wire, before the
    writer pads them to a multiple of 4."""
    return sample.serialize(use_version_2=False)


BUILDERS = {
    "geometry_msgs/msg/WrenchStamped": (
        st.tuples(stamp, frame, vec3, vec3),
        M.wrench_stamped,
        D.wrench_stamped,
    ),
    "geometry_msgs/msg/PoseStamped": (
        st.tuples(stamp, frame, vec3, quat),
        M.pose_stamped,
        D.pose_stamped,
    ),
    "geometry_msgs/msg/TwistStamped": (
        st.tuples(stamp, frame, vec3, vec3),
        M.twist_stamped,
        D.twist_stamped,
    ),
    "nav_msgs/msg/Odometry": (
        st.tuples(stamp, frame, frame, vec3, vec3, quat, vec3),
        M.odometry,
        D.odometry,
    ),
    "trajectory_msgs/msg/MultiDOFJointTrajectory": (
        st.tuples(stamp, frame, frame, vec3, vec3, vec3, quat, vec3, vec3),
        M.multi_dof_setpoint,
        D.multi_dof_setpoint,
    ),
    "diagnostic_msgs/msg/DiagnosticArray": (  # one status of key-value text pairs
        st.tuples(
            stamp,
            frame,
            st.integers(0, 3),
            frame,
            frame,
            frame,
            st.lists(st.tuples(frame, frame), max_size=4),
        ),
        M.diagnostic_array,
        D.diagnostic_array,
    ),
}


# ------------------------------------------------------------------------------- types


def test_every_topic_type_has_a_dds_type_named_as_ros2_names_it():
    for msgtype in set(ROLE_TYPES.values()):
        cls = D.TYPES[msgtype]
        pkg, kind, name = msgtype.split("/")
        assert cls.__idl_typename__ == f"{pkg}::{kind}::dds_::{name}_"
        assert D.ros_type_of(cls) == msgtype


# Field names, types and order against the typestore: tests/ros2/test_ros2_types_once.py


@pytest.mark.parametrize("msgtype", sorted(D.TYPES))
def test_default_sample_bytes_equal_rosbags(msgtype):
    """Default-constructed samples (zeros, empty strings and sequences, identity quaternion)
    of every type, nested ones included: equal bytes, and each decodes the other's."""
    sample = D.TYPES[msgtype]()
    msg = C.to_typestore(sample)
    ref = M.serialize(msg)
    assert cdr(sample) == ref
    assert type(sample).deserialize(ref) == sample
    assert M.serialize(C.to_typestore(type(sample).deserialize(ref))) == ref


@pytest.mark.parametrize("msgtype", sorted(BUILDERS))
@settings(max_examples=25, deadline=None)
@given(data=st.data())
def test_cdr_bytes_equal_rosbags_and_round_trip(msgtype, data):
    strategy, ros_builder, dds_builder = BUILDERS[msgtype]
    args = data.draw(strategy)
    msg = ros_builder(*args)
    ref = M.serialize(msg)
    direct = dds_builder(*args)
    assert cdr(direct) == ref  # the real-time builders
    assert cdr(C.from_typestore(msg)) == ref  # the field-by-field conversion
    back = type(direct).deserialize(ref)
    assert back == direct
    assert M.serialize(C.to_typestore(back)) == ref
    assert D.stamp_ns(back.header) == args[0]


@settings(max_examples=25, deadline=None)
@given(
    stamp_=stamp,
    transforms=st.lists(st.tuples(frame, frame, vec3, quat), min_size=0, max_size=3),
)
def test_tf_message_bytes_equal_rosbags(stamp_, transforms):
    ref = M.serialize(
        M.tf_message(M.Transform(a, b, t, q, stamp_ns=stamp_) for a, b, t, q in transforms)
    )
    direct = D.tf_message(stamp_, transforms)
    assert cdr(direct) == ref
    assert D.TFMessage.deserialize(ref) == direct
    assert M.transforms_of(M.deserialize(ref, "tf2_msgs/msg/TFMessage")) == [
        M.Transform(a, b, t, q, stamp_) for a, b, t, q in transforms
    ]


def test_time_split_and_int32_range():
    assert (D.time_of(-1).sec, D.time_of(-1).nanosec) == (-1, 999_999_999)
    with pytest.raises(ValueError, match="int32"):
        D.time_of(2**31 * 10**9)


# ---------------------------------------------------------------------- configuration


def test_topic_names_follow_the_rmw_convention():
    assert ros_topic("/aeroguide/force_sensor/wrench") == "rt/aeroguide/force_sensor/wrench"
    assert ros_topic("/tf") == "rt/tf"
    for bad in ("aeroguide/x", "/a/", "/a//b"):
        with pytest.raises(ValueError, match="absolute"):
            ros_topic(bad)


def test_loopback_config_pins_the_loopback_interface_without_multicast():
    ns = {"c": "https://cdds.io/config"}
    root = ET.fromstring(loopback_config(42))
    dom = root.find("c:Domain", ns)
    assert dom.get("Id") == "42"
    assert ET.fromstring(loopback_config()).find("c:Domain", ns).get("Id") == "any"
    nic = dom.find("c:General/c:Interfaces/c:NetworkInterface", ns)
    assert nic.get("address") == "127.0.0.1" and nic.get("multicast") == "false"
    assert dom.find("c:General/c:AllowMulticast", ns).text == "false"
    peers = dom.findall("c:Discovery/c:Peers/c:Peer", ns)
    assert [p.get("address") for p in peers] == ["127.0.0.1"]
    with pytest.raises(ValueError, match="domain_id"):
        loopback_config(233)


def test_cyclone_selects_only_the_loopback_interface(tmp_path):
    """Cyclone's own trace of the configuration: loopback only, multicast disabled."""
    trace = tmp_path / "cdds.log"
    d = free_domain_id()
    with DdsBus(d, loopback_config(d, trace_file=trace)) as bus:
        bus.writer("/aeroguide/test/probe", D.WrenchStamped)
    text = trace.read_text()
    assert "selected interfaces: lo " in text or "selected interfaces: lo(" in text, text[-2000:]
    own = [ln for ln in text.splitlines() if "ownip:" in ln]
    assert own and all("udp/127.0.0.1" in ln for ln in own)
    assert "AllowMulticast/#text: false" in text


def test_free_domain_id_is_in_range_and_random():
    rng = np.random.default_rng(3)
    ids = {free_domain_id(rng) for _ in range(5)}
    assert all(100 <= d <= 232 for d in ids) and len(ids) > 1


def test_qos_is_ros2_default_profile():
    from cyclonedds.qos import Policy

    q = set(ros_qos(7))
    assert Policy.History.KeepLast(7) in q and Policy.Durability.Volatile in q
    assert Policy.Reliability.Reliable(max_blocking_time=100_000_000) in q
    assert Policy.DataRepresentation(use_cdrv0_representation=True) in q


# -------------------------------------------------------------------------- transport


@pytest.fixture(scope="module")
def bus():
    d = free_domain_id()
    with DdsBus(d, loopback_config(d)) as b:
        yield b


def test_every_role_round_trips_through_dds(bus):
    tm = TopicMap()
    roles = [r for r, t in ROLE_TYPES.items() if t in D.TYPES]
    writers = {r: bus.role_writer(tm, r) for r in roles}
    readers = {r: bus.role_reader(tm, r) for r in roles}
    assert bus.wait_for_match([*writers.values(), *readers.values()], timeout=10.0)
    by_type = {
        D.WrenchStamped: D.wrench_stamped(1, "force_sensor", (0.5, -1.0, 5.0)),
        D.PoseStamped: D.pose_stamped(2, "world", (1.0, 2.0, 0.0)),
        D.Odometry: D.odometry(3, "odom", "base_link", (1.0, 2.0, 1.5), (0.1, 0, 0)),
        D.TwistStamped: D.twist_stamped(4, "world", (0.1, 0.0, 0.0)),
        D.MultiDOFJointTrajectory: D.multi_dof_setpoint(
            5, "odom", "base_link", (1, 2, 3), (4, 5, 6), (7, 8, 9)
        ),
        D.TFMessage: D.tf_message(6, [("odom", "base_link", (1, 2, 3), (0, 0, 0, 1))]),
        D.DiagnosticArray: D.diagnostic_array(7, "", 1, "a", "b", "c", [("k", "1.5")]),
    }
    sent = {r: by_type[D.TYPES[ROLE_TYPES[r]]] for r in roles}
    for r in roles:
        writers[r].write(sent[r])
    for r in roles:
        got: list = []
        for _ in range(100):
            got += readers[r].take()
            if got:
                break
            bus.wait([readers[r]], 0.1)
        assert len(got) == 1, r
        assert got[0] == sent[r] and cdr(got[0]) == cdr(sent[r])
        assert got[0].sample_info.source_timestamp > 0


def test_tf_static_is_latched_for_readers_that_join_later(bus):
    # ROS 2 publishes /tf_static transient-local: a node started after the static
    # broadcaster must still get the transforms. A volatile topic gives a late reader nothing.
    tm = TopicMap(tf_static="/aeroguide/test/tf_static")
    static = D.tf_message(1, [("base_link", "force_sensor", (0, 0, 0.1), (0, 0, 0, 1))])
    w = bus.role_writer(tm, "tf_static")
    w_plain = bus.writer("/aeroguide/test/volatile", D.TFMessage)
    w.write(static)
    w_plain.write(static)
    late = bus.role_reader(tm, "tf_static")
    late_plain = bus.reader("/aeroguide/test/volatile", D.TFMessage)
    assert bus.wait_for_match([late, late_plain], timeout=10.0)
    got: list = []
    for _ in range(100):
        got += late.take()
        if got:
            break
        bus.wait([late], 0.05)
    assert got == [static]
    assert late_plain.take() == []


def test_readers_keep_order_and_the_last_depth_samples(bus):
    w = bus.writer("/aeroguide/test/burst", "geometry_msgs/msg/WrenchStamped")
    r = bus.reader("/aeroguide/test/burst", "geometry_msgs/msg/WrenchStamped")
    assert bus.wait_for_match([w, r], timeout=10.0)
    for k in range(25):
        w.write(D.wrench_stamped(k, "s", (k, 0, 0)))
    got: list = []
    for _ in range(100):
        bus.wait([r], 0.05)
        got += r.take()
        if got and D.stamp_ns(got[-1].header) == 24:
            break
    stamps = [D.stamp_ns(m.header) for m in got]
    assert stamps == sorted(stamps) and stamps[-1] == 24
    assert len(stamps) >= 10  # keep-last 10 at least, reliable


def test_bad_types_and_conflicts_are_reported(bus):
    with pytest.raises(ValueError, match="unknown message type 'std_msgs/msg/String'"):
        bus.writer("/x", "std_msgs/msg/String")
    bus.writer("/aeroguide/test/typed", D.PoseStamped)
    with pytest.raises(ValueError, match="already used with type geometry_msgs/msg/PoseStamped"):
        bus.reader("/aeroguide/test/typed", D.WrenchStamped)
    with pytest.raises(ValueError, match="domain_id"):
        DdsBus(500)
