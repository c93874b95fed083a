"""Wrench axes: a force given in a sensor frame, put into world axes through the static
transforms and the robot attitude; checked against scipy's rotations as an independent
reference."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from aeroguide.ros2.frames import WrenchAxes, quat_rotate, static_chain, unit_quaternion

WORLD = ("world", "odom")


def test_quaternion_rotation_matches_scipy():
    rng = np.random.default_rng(7)
    for q, v in zip(Rotation.random(20, rng=7).as_quat(), rng.normal(size=(20, 3)), strict=True):
        np.testing.assert_allclose(quat_rotate(tuple(q), v), Rotation.from_quat(q).apply(v))


def test_sensor_chain_and_attitude_compose_like_rotations():
    # base_link → mount → force_sensor, the robot at a random attitude: f_world =
    # R_attitude · R_mount · R_sensor · f_sensor.
    r_mount, r_sensor, attitude = Rotation.random(3, rng=3)
    axes = WrenchAxes("sensor", WORLD, "base_link")
    axes.add_static("base_link", "mount", r_mount.as_quat())
    axes.add_static("mount", "force_sensor", r_sensor.as_quat())
    f = np.array([1.0, -2.0, 15.0])
    want = (attitude * r_mount * r_sensor).apply(f)
    np.testing.assert_allclose(axes.to_world("force_sensor", f, attitude.as_quat()), want)
    assert "by tf_static, → world by the robot attitude" in axes.describe()["force_sensor"]


def test_modes():
    f = (1.0, 2.0, 3.0)
    yaw = Rotation.from_euler("z", 90, degrees=True)
    att = tuple(yaw.as_quat())
    np.testing.assert_allclose(WrenchAxes("world").to_world("any", f, None), f)
    np.testing.assert_allclose(WrenchAxes("body").to_world("any", f, att), yaw.apply(f))
    assert WrenchAxes("body").to_world("any", f, None) is None  # no attitude yet
    auto = WrenchAxes("auto", WORLD, "base_link")
    np.testing.assert_allclose(auto.to_world("odom", f, None), f)  # a world frame: as is
    assert auto.to_world("force_sensor", f, att) is None  # unknown frame: never guessed
    auto.add_static("world", "level_sensor", yaw.as_quat())  # chained to a world frame
    np.testing.assert_allclose(auto.to_world("level_sensor", f, None), yaw.apply(f))
    np.testing.assert_allclose(auto.to_world("base_link", f, att), yaw.apply(f))  # the body
    sensor = WrenchAxes("sensor", WORLD, "base_link")
    assert sensor.to_world("odom", f, att) is None  # "sensor" needs a chain to the body
    with pytest.raises(ValueError, match="must be one of world, body, sensor, auto"):
        WrenchAxes("level")


def test_new_transforms_and_body_frames_replace_cached_resolutions():
    axes = WrenchAxes("sensor", WORLD, "base_link")
    f = (1.0, 0.0, 0.0)
    ident = (0.0, 0.0, 0.0, 1.0)
    axes.add_static("base_link", "ft", ident)
    np.testing.assert_allclose(axes.to_world("ft", f, ident), f)
    h = math.sqrt(0.5)
    axes.add_static("base_link", "ft", (0.0, 0.0, h, h))  # re-mounted, yawed by 90°
    np.testing.assert_allclose(axes.to_world("ft", f, ident), (0.0, 1.0, 0.0), atol=1e-12)
    axes.set_body_frame("fcu")  # the odometry names another body frame: no chain to it
    assert axes.to_world("ft", f, ident) is None


def test_the_attitude_is_normalised_and_a_zero_one_resolves_nothing():
    axes = WrenchAxes("body")
    yaw = Rotation.from_euler("z", 30, degrees=True)
    f = (1.0, 2.0, 3.0)
    np.testing.assert_allclose(axes.to_world("b", f, 2.5 * yaw.as_quat()), yaw.apply(f))
    assert axes.to_world("b", f, (0.0, 0.0, 0.0, 0.0)) is None
    assert axes.to_world("b", f, (0.0, math.inf, 0.0, 1.0)) is None
    assert unit_quaternion((0.0, 0.0, 0.0, 2.0)) == (0.0, 0.0, 0.0, 1.0)


def test_bad_transforms_and_loops_are_ignored():
    axes = WrenchAxes("sensor", WORLD, "base_link")
    assert not axes.add_static("base_link", "ft", (0.0, 0.0, 0.0, 0.0))
    assert not axes.add_static("base_link", "ft", (math.nan, 0.0, 0.0, 1.0))
    assert axes.to_world("ft", (1.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)) is None
    loop = {"a": ("b", Rotation.identity()), "b": ("a", Rotation.identity())}
    assert static_chain("a", {"base_link"}, loop) is None
