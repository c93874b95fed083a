"""Choosing a bag's topic for each role (ros2.topic_choice): given names, default names,
then the only topic of the role's type; ambiguity and wrong types are explained."""

from __future__ import annotations

import pytest

from aeroguide.ros2.bag import BagError
from aeroguide.ros2.topic_choice import EVALUATE_ROLES, AmbiguousTopicError, choose_topics
from aeroguide.ros2.topics import (
    ODOMETRY,
    POSE_STAMPED,
    WRENCH_STAMPED,
    TopicMap,
)

OWN = TopicMap().topic_types()  # every topic of an aeroguide bag under its default name


def test_an_aeroguide_bag_takes_every_role_by_its_default_name():
    tm, chosen = choose_topics(OWN, TopicMap(), EVALUATE_ROLES)
    assert tm == TopicMap()
    assert {r: c.how for r, c in chosen.items()} == dict.fromkeys(EVALUATE_ROLES, "default name")


def test_by_type_skips_topics_named_as_other_roles():
    """A renamed sensor beside the controller's and the ground truth's WrenchStamped topics
    (guidance_force, admittance_input, gt_cable_wrench under their names) is unambiguous."""
    have = {**OWN, "/rokubi/wrench": WRENCH_STAMPED}
    del have[TopicMap().wrench]
    tm, chosen = choose_topics(have, TopicMap(), EVALUATE_ROLES)
    assert tm.wrench == "/rokubi/wrench" and chosen["wrench"].how.startswith("by type")
    assert chosen["guidance_force"].how == "default name"


def test_ambiguous_required_role_raises_with_the_candidates_optional_one_is_absent():
    have = {"/a/wrench": WRENCH_STAMPED, "/b/wrench": WRENCH_STAMPED, "/p": POSE_STAMPED,
            "/o1": ODOMETRY, "/o2": ODOMETRY}  # fmt: skip
    with pytest.raises(AmbiguousTopicError) as err:
        choose_topics(have, TopicMap(), EVALUATE_ROLES)
    assert (err.value.role, err.value.candidates) == ("wrench", ["/a/wrench", "/b/wrench"])
    assert isinstance(err.value, BagError)
    tm, chosen = choose_topics(have, TopicMap(wrench="/b/wrench"), EVALUATE_ROLES)
    assert chosen["wrench"].how == "given" and tm.handle_pose == "/p"
    assert chosen["robot_odometry"].topic is None
    assert "2 candidates: /o1, /o2" in chosen["robot_odometry"].how


def test_the_desired_force_is_never_chosen_by_type():
    have = {"/w": WRENCH_STAMPED, "/cmd": WRENCH_STAMPED, "/p": POSE_STAMPED}
    tm, chosen = choose_topics(have, TopicMap(wrench="/w"), EVALUATE_ROLES)
    assert chosen["guidance_force"].topic is None and tm.guidance_force == TopicMap().guidance_force


def test_given_names_must_exist_except_where_used_lazily():
    have = {"/w": WRENCH_STAMPED, "/p": POSE_STAMPED}
    with pytest.raises(BagError, match=r"no handle pose topic '/vicon' in the bag; it has:\n  /p"):
        choose_topics(have, TopicMap(handle_pose="/vicon"), EVALUATE_ROLES, {"/p": 3})
    with pytest.raises(BagError, match=r"no guidance force topic '/g'.*give gamma_max"):
        choose_topics(have, TopicMap(guidance_force="/g"), EVALUATE_ROLES)
    _, chosen = choose_topics(have, TopicMap(robot_odometry="/mav/odom"), EVALUATE_ROLES)
    assert chosen["robot_odometry"].how == "given '/mav/odom', not in the bag"


def test_wrong_types_are_explained():
    have = {TopicMap().wrench: POSE_STAMPED, "/p": POSE_STAMPED}
    with pytest.raises(BagError, match=r"PoseStamped', expected .*\(its default name\)"):
        choose_topics(have, TopicMap(), EVALUATE_ROLES)
    have = {"/force": "geometry_msgs/msg/Vector3Stamped", "/p": POSE_STAMPED}
    with pytest.raises(
        BagError, match=r"no .*WrenchStamped topic for the wrench .*\n  /force \(.*Vector3Stamped"
    ):
        choose_topics(have, TopicMap(), EVALUATE_ROLES, {"/force": 10})
