"""TopicMap: defaults, validation of ROS 2 names and frames, CLI-style overrides."""

from __future__ import annotations

import pytest

pytest.importorskip("rosbags")

from pydantic import ValidationError

from aeroguide.ros2.topics import (
    FRAME_FIELDS,
    ROLE_TYPES,
    TopicMap,
    parse_topic_overrides,
)


def test_defaults_are_distinct_absolute_names_with_a_type_each():
    tm = TopicMap()
    names = [getattr(tm, r) for r in ROLE_TYPES]
    assert len(set(names)) == len(names) and all(n.startswith("/") for n in names)
    assert tm.topic_types()[tm.wrench] == "geometry_msgs/msg/WrenchStamped"
    assert tm.topic_types()[tm.setpoint] == "trajectory_msgs/msg/MultiDOFJointTrajectory"
    assert (tm.world_frame, tm.odom_frame, tm.base_frame) == ("world", "odom", "base_link")
    assert all(tm.role_of(getattr(tm, r)) == r for r in ROLE_TYPES)
    assert tm.role_of("/nope") is None


@pytest.mark.parametrize("bad", ["wrench", "/a//b", "/a/", "/2a", "/a b", "/a__b", "", "/a/~b"])
def test_invalid_topic_names_are_rejected_with_the_rule(bad):
    with pytest.raises(ValidationError, match=r"absolute ROS 2 name") as e:
        TopicMap(wrench=bad)
    assert "wrench" in str(e.value)


@pytest.mark.parametrize("bad", ["", "/world", "my frame"])
def test_invalid_frames_are_rejected(bad):
    with pytest.raises(ValidationError, match=r"tf2 frame id"):
        TopicMap(sensor_frame=bad)


def test_duplicate_topics_and_unknown_keys_are_rejected():
    with pytest.raises(ValidationError, match=r"'wrench' and 'guidance_force'"):
        TopicMap(guidance_force="/aeroguide/force_sensor/wrench")
    with pytest.raises(ValidationError, match=r"base_frame and world_frame"):
        TopicMap(base_frame="world")
    with pytest.raises(ValidationError, match=r"Extra inputs"):
        TopicMap(wrenchh="/x")
    with pytest.raises(ValidationError, match=r"frozen"):
        TopicMap().wrench = "/x"  # type: ignore[misc]


def test_parse_topic_overrides():
    tm = parse_topic_overrides(
        ["wrench=/ft/wrench", " handle_pose = /vicon/handle ,", "sensor_frame=rokubi"]
    )
    assert (tm.wrench, tm.handle_pose, tm.sensor_frame) == ("/ft/wrench", "/vicon/handle", "rokubi")
    assert parse_topic_overrides([], base=tm) == tm
    assert set(FRAME_FIELDS) <= set(TopicMap.model_fields)
    with pytest.raises(ValueError, match=r"ROLE=VALUE"):
        parse_topic_overrides(["wrench"])
    with pytest.raises(ValueError, match=r"unknown role 'pose'"):
        parse_topic_overrides(["pose=/x"])
    with pytest.raises(ValidationError, match=r"absolute ROS 2 name"):
        parse_topic_overrides(["wrench=ft"])
