"""ROS 2 message types as Cyclone DDS ``IdlStruct`` classes, named as ROS 2 names them on DDS.

ROS 2 (``rmw_cyclonedds``) maps ``pkg/msg/Name`` to the DDS type ``pkg::msg::dds_::Name_`` and
encodes it as plain CDR (XCDR1, final extensibility, little endian). The classes below have
the field names, field types and order of the ROS 2 Jazzy ``.msg`` definitions, so the bytes
``cyclonedds`` writes are the bytes a ROS 2 node writes (and rosbags stores in a bag; the
tests compare them with :data:`aeroguide.ros2.messages.TYPESTORE`).

The builders (:func:`wrench_stamped`, :func:`pose_stamped`, :func:`twist_stamped`,
:func:`odometry`, :func:`multi_dof_setpoint`, :func:`tf_message`) take the arguments of their
namesakes in :mod:`aeroguide.ros2.messages` (``tf_message``: one stamp and plain tuples)
and make DDS samples directly, without the typestore (the real-time loops call them at
800 Hz). :mod:`aeroguide.ros2.dds_convert` converts between the two representations field
by field.

Examples
--------
>>> m = wrench_stamped(10_000_000, "force_sensor", (0.0, 0.0, 5.0))
>>> WrenchStamped.__idl_typename__
'geometry_msgs::msg::dds_::WrenchStamped_'
>>> back = WrenchStamped.deserialize(m.serialize())
>>> stamp_ns(back.header), vec3(back.wrench.force)
(10000000, (0.0, 0.0, 5.0))
>>> ros_type_of(Odometry)
'nav_msgs/msg/Odometry'
"""

# No ``from __future__ import annotations``: cyclonedds reads the field annotations as types.
from dataclasses import dataclass, field
from typing import Any

from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import array, float64, int32, sequence, uint32

from aeroguide.ros2.topics import (
    MULTI_DOF_TRAJECTORY,
    ODOMETRY,
    POSE_STAMPED,
    TF_MESSAGE,
    TWIST_STAMPED,
    WRENCH_STAMPED,
)

NS_PER_S = 1_000_000_000
IDENTITY = (0.0, 0.0, 0.0, 1.0)


def _dds(ros_type: str) -> str:
    pkg, kind, name = ros_type.split("/")
    return f"{pkg}::{kind}::dds_::{name}_"


@dataclass
class Time(IdlStruct, typename=_dds("builtin_interfaces/msg/Time")):
    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
class Duration(IdlStruct, typename=_dds("builtin_interfaces/msg/Duration")):
    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
class Header(IdlStruct, typename=_dds("std_msgs/msg/Header")):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class Vector3(IdlStruct, typename=_dds("geometry_msgs/msg/Vector3")):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Point(IdlStruct, typename=_dds("geometry_msgs/msg/Point")):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Quaternion(IdlStruct, typename=_dds("geometry_msgs/msg/Quaternion")):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0
    w: float64 = 1.0


@dataclass
class Pose(IdlStruct, typename=_dds("geometry_msgs/msg/Pose")):
    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


@dataclass
class Twist(IdlStruct, typename=_dds("geometry_msgs/msg/Twist")):
    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


@dataclass
class Wrench(IdlStruct, typename=_dds("geometry_msgs/msg/Wrench")):
    force: Vector3 = field(default_factory=Vector3)
    torque: Vector3 = field(default_factory=Vector3)


@dataclass
class Transform(IdlStruct, typename=_dds("geometry_msgs/msg/Transform")):
    translation: Vector3 = field(default_factory=Vector3)
    rotation: Quaternion = field(default_factory=Quaternion)


@dataclass
class TransformStamped(IdlStruct, typename=_dds("geometry_msgs/msg/TransformStamped")):
    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    transform: Transform = field(default_factory=Transform)


@dataclass
class TFMessage(IdlStruct, typename=_dds(TF_MESSAGE)):
    transforms: sequence[TransformStamped] = field(default_factory=list)


def _zeros36() -> list[float]:
    return [0.0] * 36


@dataclass
class PoseWithCovariance(IdlStruct, typename=_dds("geometry_msgs/msg/PoseWithCovariance")):
    pose: Pose = field(default_factory=Pose)
    covariance: array[float64, 36] = field(default_factory=_zeros36)


@dataclass
class TwistWithCovariance(IdlStruct, typename=_dds("geometry_msgs/msg/TwistWithCovariance")):
    twist: Twist = field(default_factory=Twist)
    covariance: array[float64, 36] = field(default_factory=_zeros36)


@dataclass
class WrenchStamped(IdlStruct, typename=_dds(WRENCH_STAMPED)):
    header: Header = field(default_factory=Header)
    wrench: Wrench = field(default_factory=Wrench)


@dataclass
class PoseStamped(IdlStruct, typename=_dds(POSE_STAMPED)):
    header: Header = field(default_factory=Header)
    pose: Pose = field(default_factory=Pose)


@dataclass
class TwistStamped(IdlStruct, typename=_dds(TWIST_STAMPED)):
    header: Header = field(default_factory=Header)
    twist: Twist = field(default_factory=Twist)


@dataclass
class Odometry(IdlStruct, typename=_dds(ODOMETRY)):
    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    pose: PoseWithCovariance = field(default_factory=PoseWithCovariance)
    twist: TwistWithCovariance = field(default_factory=TwistWithCovariance)


@dataclass
class MultiDOFJointTrajectoryPoint(
    IdlStruct, typename=_dds("trajectory_msgs/msg/MultiDOFJointTrajectoryPoint")
):
    transforms: sequence[Transform] = field(default_factory=list)
    velocities: sequence[Twist] = field(default_factory=list)
    accelerations: sequence[Twist] = field(default_factory=list)
    time_from_start: Duration = field(default_factory=Duration)


@dataclass
class MultiDOFJointTrajectory(IdlStruct, typename=_dds(MULTI_DOF_TRAJECTORY)):
    header: Header = field(default_factory=Header)
    joint_names: sequence[str] = field(default_factory=list)
    points: sequence[MultiDOFJointTrajectoryPoint] = field(default_factory=list)


def _ros_name(cls: type) -> str:
    pkg, kind, _, name = cls.__idl_typename__.split("::")
    return f"{pkg}/{kind}/{name[:-1]}"


TYPES: dict[str, type] = {
    _ros_name(c): c
    for c in (
        Time,
        Duration,
        Header,
        Vector3,
        Point,
        Quaternion,
        Pose,
        Twist,
        Wrench,
        Transform,
        TransformStamped,
        TFMessage,
        PoseWithCovariance,
        TwistWithCovariance,
        WrenchStamped,
        PoseStamped,
        TwistStamped,
        Odometry,
        MultiDOFJointTrajectoryPoint,
        MultiDOFJointTrajectory,
    )
}
"""DDS class of each ROS 2 message type name (``pkg/msg/Name``), nested types included."""

_ROS_TYPE = {cls: name for name, cls in TYPES.items()}


def ros_type_of(cls: type) -> str:
    """ROS 2 type name (``pkg/msg/Name``) of a class of :data:`TYPES`."""
    return _ROS_TYPE[cls]


# ------------------------------------------------------------------------------ builders


def time_of(ns: int) -> Time:
    """``builtin_interfaces/msg/Time`` of integer nanoseconds (``sec`` int32, floor split)."""
    sec, nanosec = divmod(int(ns), NS_PER_S)
    if not -(2**31) <= sec < 2**31:
        raise ValueError(f"stamp {ns} ns: seconds {sec} do not fit builtin_interfaces/Time int32")
    return Time(sec, nanosec)


def stamp_ns(header: Header) -> int:
    """Integer nanoseconds of a header's stamp."""
    return int(header.stamp.sec) * NS_PER_S + int(header.stamp.nanosec)


def vec3(v: Any) -> tuple[float, float, float]:
    """``(x, y, z)`` of a Vector3 or Point sample."""
    return (v.x, v.y, v.z)


def quat(q: Quaternion) -> tuple[float, float, float, float]:
    """``(x, y, z, w)`` of a Quaternion sample."""
    return (q.x, q.y, q.z, q.w)


def _v(v: Any, cls: type = Vector3) -> Any:
    x, y, z = (float(c) for c in v)
    return cls(x, y, z)


def _q(q: Any) -> Quaternion:
    x, y, z, w = (float(c) for c in q)
    return Quaternion(x, y, z, w)


def _h(ns: int, frame_id: str) -> Header:
    return Header(time_of(ns), frame_id)


def wrench_stamped(
    stamp_ns: int, frame_id: str, force: Any, torque: Any = (0, 0, 0)
) -> WrenchStamped:
    """``geometry_msgs/msg/WrenchStamped``: force [N] and torque [N m] in ``frame_id``."""
    return WrenchStamped(_h(stamp_ns, frame_id), Wrench(_v(force), _v(torque)))


def pose_stamped(
    stamp_ns: int, frame_id: str, position: Any, orientation: Any = IDENTITY
) -> PoseStamped:
    """``geometry_msgs/msg/PoseStamped``: position [m], orientation (x, y, z, w)."""
    return PoseStamped(_h(stamp_ns, frame_id), Pose(_v(position, Point), _q(orientation)))


def twist_stamped(
    stamp_ns: int, frame_id: str, linear: Any, angular: Any = (0, 0, 0)
) -> TwistStamped:
    """``geometry_msgs/msg/TwistStamped``: linear [m/s] and angular [rad/s] velocity."""
    return TwistStamped(_h(stamp_ns, frame_id), Twist(_v(linear), _v(angular)))


def odometry(
    stamp_ns: int,
    frame_id: str,
    child_frame_id: str,
    position: Any,
    linear: Any,
    orientation: Any = IDENTITY,
    angular: Any = (0, 0, 0),
) -> Odometry:
    """``nav_msgs/msg/Odometry`` with zero covariances: pose in ``frame_id``, twist in
    ``child_frame_id`` (as :func:`aeroguide.ros2.messages.odometry`)."""
    return Odometry(
        _h(stamp_ns, frame_id),
        child_frame_id,
        PoseWithCovariance(Pose(_v(position, Point), _q(orientation))),
        TwistWithCovariance(Twist(_v(linear), _v(angular))),
    )


def multi_dof_setpoint(
    stamp_ns: int,
    frame_id: str,
    joint_name: str,
    position: Any,
    linear: Any,
    linear_acceleration: Any,
    orientation: Any = IDENTITY,
    angular: Any = (0, 0, 0),
    angular_acceleration: Any = (0, 0, 0),
) -> MultiDOFJointTrajectory:
    """``trajectory_msgs/msg/MultiDOFJointTrajectory``, one joint and one point at
    ``time_from_start = 0``: pose, velocity [m/s], acceleration [m/s²] of ``joint_name``."""
    point = MultiDOFJointTrajectoryPoint(
        [Transform(_v(position), _q(orientation))],
        [Twist(_v(linear), _v(angular))],
        [Twist(_v(linear_acceleration), _v(angular_acceleration))],
        Duration(0, 0),
    )
    return MultiDOFJointTrajectory(_h(stamp_ns, frame_id), [joint_name], [point])


def tf_message(stamp_ns: int, transforms: Any) -> TFMessage:
    """``tf2_msgs/msg/TFMessage`` of ``(parent, child, translation, rotation)`` tuples: the
    pose of each ``child`` frame in its ``parent`` (as
    :func:`aeroguide.ros2.messages.tf_message`)."""
    return TFMessage(
        [
            TransformStamped(_h(stamp_ns, parent), child, Transform(_v(p), _q(q)))
            for parent, child, p, q in transforms
        ]
    )


__all__ = [
    "TYPES",
    "Duration",
    "Header",
    "MultiDOFJointTrajectory",
    "MultiDOFJointTrajectoryPoint",
    "Odometry",
    "Point",
    "Pose",
    "PoseStamped",
    "PoseWithCovariance",
    "Quaternion",
    "TFMessage",
    "Time",
    "Transform",
    "TransformStamped",
    "Twist",
    "TwistStamped",
    "TwistWithCovariance",
    "Vector3",
    "Wrench",
    "WrenchStamped",
    "multi_dof_setpoint",
    "odometry",
    "pose_stamped",
    "quat",
    "ros_type_of",
    "stamp_ns",
    "tf_message",
    "time_of",
    "twist_stamped",
    "vec3",
    "wrench_stamped",
]
