"""ROS 2 message types as Cyclone DDS ``IdlStruct`` classes, generated from the typestore.

ROS 2 (``rmw_cyclonedds``) maps ``pkg/msg/Name`` to the DDS type ``pkg::msg::dds_::Name_`` and
encodes it as plain CDR (XCDR1, final extensibility, little endian). The message definitions
exist once, in rosbags' typestore of ROS 2 Jazzy (:data:`aeroguide.ros2.messages.TYPESTORE`,
which also writes the bags): :func:`dds_struct` turns a type's field definitions (names,
order, types, fixed arrays and sequences) into a dataclass ``IdlStruct`` with cyclonedds'
:func:`~cyclonedds.idl.make_idl_struct`, so the bytes ``cyclonedds`` writes are the bytes a
ROS 2 node writes and rosbags stores in a bag (``tests/ros2/test_ros2_types_once.py``).
:data:`TYPES` holds the struct of every message type of :data:`aeroguide.ros2.topics.ROLE_TYPES`
and of the types nested in them, generated at import. The fields' defaults are zeros, empty
strings and sequences, except the one default of a ``.msg`` file that rosbags' definitions do
not carry: ``geometry_msgs/msg/Quaternion`` ``w = 1`` (identity).

The builders (:func:`wrench_stamped`, :func:`pose_stamped`, :func:`twist_stamped`,
:func:`odometry`, :func:`multi_dof_setpoint`, :func:`tf_message`,
:func:`diagnostic_array`) take the arguments of their
namesakes in :mod:`aeroguide.ros2.messages` (``tf_message``: one stamp and plain tuples)
and make DDS samples directly, without the typestore's classes (the real-time loops call them
at 800 Hz). :mod:`aeroguide.ros2.dds_convert` converts between the two representations field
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
>>> dds_struct("geometry_msgs/msg/PoseWithCovariance").__annotations__["covariance"]
typing.Annotated[typing.Sequence[typing.Annotated[float, 'float64']], array[float64, 36]]
"""

# No ``from __future__ import annotations``: the builders' annotations name generated classes.
import dataclasses
from typing import Any

from cyclonedds.idl import make_idl_struct
from cyclonedds.idl import types as T
from rosbags.interfaces import Nodetype

from aeroguide.ros2.messages import NS_PER_S, TYPESTORE
from aeroguide.ros2.topics import ROLE_TYPES

IDENTITY = (0.0, 0.0, 0.0, 1.0)

_BASE: dict[str, Any] = {
    "bool": bool,
    "byte": T.int8,  # a signed octet, as rosbags holds it (cyclonedds' ``byte`` is unsigned)
    "char": T.uint8,  # rosidl maps ROS 2 ``char`` to IDL ``uint8``
    "int8": T.int8,
    "uint8": T.uint8,
    "int16": T.int16,
    "uint16": T.uint16,
    "int32": T.int32,
    "uint32": T.uint32,
    "int64": T.int64,
    "uint64": T.uint64,
    "float32": T.float32,
    "float64": T.float64,
    "string": str,
}
"""cyclonedds annotation of each ROS 2 primitive type (``wstring`` has none here)."""


_MSG_DEFAULTS = {"geometry_msgs/msg/Quaternion": {"w": 1.0}}
"""Non-zero defaults of the ``.msg`` files, which rosbags' field definitions leave out."""

_STRUCTS: dict[str, type] = {}


def _dds(ros_type: str) -> str:
    pkg, kind, name = ros_type.split("/")
    return f"{pkg}::{kind}::dds_::{name}_"


def _element(desc: tuple) -> tuple[Any, Any]:
    """cyclonedds annotation and zero-argument default factory of a non-array field."""
    kind, arg = desc
    if kind == Nodetype.NAME:
        cls = dds_struct(arg)
        return cls, cls
    name, bound = arg
    if name not in _BASE:
        raise ValueError(f"ROS 2 type {name!r} has no Cyclone DDS mapping here")
    if name == "string":
        return (T.bounded_str[bound] if bound else str), str
    return _BASE[name], _BASE[name]  # bool() is False, int() is 0, float() is 0.0


def _field(msgtype: str, name: str, desc: tuple) -> tuple[Any, dataclasses.Field]:
    """cyclonedds annotation and dataclass field (with its default) of one message field."""
    kind, arg = desc
    if kind == Nodetype.ARRAY:
        (ann, make), length = _element(arg[0]), arg[1]
        if ann == T.uint8:  # cyclonedds holds fixed arrays of uint8 as ``bytes``
            return T.array[ann, length], dataclasses.field(default=bytes(length))
        return T.array[ann, length], dataclasses.field(
            default_factory=lambda: [make() for _ in range(length)]
        )
    if kind == Nodetype.SEQUENCE:
        (ann, _), bound = _element(arg[0]), arg[1]
        seq = T.sequence[ann, bound] if bound else T.sequence[ann]
        return seq, dataclasses.field(default_factory=list)
    ann, make = _element(desc)
    default = _MSG_DEFAULTS.get(msgtype, {}).get(name)
    if default is not None:
        return ann, dataclasses.field(default=default)
    if kind == Nodetype.NAME:
        return ann, dataclasses.field(default_factory=make)
    return ann, dataclasses.field(default=make())


def dds_struct(msgtype: str) -> type:
    """The Cyclone DDS struct of the typestore's message type ``msgtype`` (``pkg/msg/Name``).

    Field names, order and types are those of :data:`~aeroguide.ros2.messages.TYPESTORE`'s
    definition; nested message types become nested structs (generated once, cached).

    Raises
    ------
    ValueError
        ``msgtype`` is not a type of the typestore, or has a field type without a mapping.
    """
    if msgtype in _STRUCTS:
        return _STRUCTS[msgtype]
    if msgtype not in TYPESTORE.fielddefs:
        raise ValueError(f"unknown message type {msgtype!r}: not in the rosbags typestore")
    fields = {name: _field(msgtype, name, desc) for name, desc in TYPESTORE.fielddefs[msgtype][1]}
    if not fields:
        raise ValueError(f"message type {msgtype!r} has no fields (no DDS mapping here)")
    name = msgtype.rsplit("/", 1)[1]
    cls = make_idl_struct(
        name, _dds(msgtype), {k: ann for k, (ann, _) in fields.items()}, dataclassify=False
    )
    for k, (_, default) in fields.items():
        setattr(cls, k, default)
    cls.__module__ = __name__
    cls.__doc__ = f"``{msgtype}`` on DDS as ``{_dds(msgtype)}`` (generated from the typestore)."
    _STRUCTS[msgtype] = cls = dataclasses.dataclass(cls)
    return cls


def _closure(msgtypes: Any) -> list[str]:
    """``msgtypes`` and every type nested in them, each after the types it contains."""
    order: list[str] = []

    def visit(t: str) -> None:
        if t in order:
            return
        for _, (kind, arg) in TYPESTORE.fielddefs[t][1]:
            sub = arg[0] if kind in (Nodetype.ARRAY, Nodetype.SEQUENCE) else (kind, arg)
            if sub[0] == Nodetype.NAME:
                visit(sub[1])
        order.append(t)

    for t in msgtypes:
        visit(t)
    return order


TYPES: dict[str, type] = {t: dds_struct(t) for t in _closure(dict.fromkeys(ROLE_TYPES.values()))}
"""DDS struct of each ROS 2 message type name (``pkg/msg/Name``) of the topics, nested types
included: the types :class:`aeroguide.ros2.dds.DdsBus` reads and writes."""

_ROS_TYPE = {cls: name for name, cls in TYPES.items()}


def ros_type_of(cls: type) -> str:
    """ROS 2 type name (``pkg/msg/Name``) of a class of :data:`TYPES`."""
    return _ROS_TYPE[cls]


# Names for the structs the builders and the loops use (``D.WrenchStamped``, ...).
Time = TYPES["builtin_interfaces/msg/Time"]
Duration = TYPES["builtin_interfaces/msg/Duration"]
Header = TYPES["std_msgs/msg/Header"]
Vector3 = TYPES["geometry_msgs/msg/Vector3"]
Point = TYPES["geometry_msgs/msg/Point"]
Quaternion = TYPES["geometry_msgs/msg/Quaternion"]
Pose = TYPES["geometry_msgs/msg/Pose"]
Twist = TYPES["geometry_msgs/msg/Twist"]
Wrench = TYPES["geometry_msgs/msg/Wrench"]
Transform = TYPES["geometry_msgs/msg/Transform"]
TransformStamped = TYPES["geometry_msgs/msg/TransformStamped"]
TFMessage = TYPES["tf2_msgs/msg/TFMessage"]
PoseWithCovariance = TYPES["geometry_msgs/msg/PoseWithCovariance"]
TwistWithCovariance = TYPES["geometry_msgs/msg/TwistWithCovariance"]
WrenchStamped = TYPES["geometry_msgs/msg/WrenchStamped"]
PoseStamped = TYPES["geometry_msgs/msg/PoseStamped"]
TwistStamped = TYPES["geometry_msgs/msg/TwistStamped"]
Odometry = TYPES["nav_msgs/msg/Odometry"]
MultiDOFJointTrajectoryPoint = TYPES["trajectory_msgs/msg/MultiDOFJointTrajectoryPoint"]
MultiDOFJointTrajectory = TYPES["trajectory_msgs/msg/MultiDOFJointTrajectory"]
KeyValue = TYPES["diagnostic_msgs/msg/KeyValue"]
DiagnosticStatus = TYPES["diagnostic_msgs/msg/DiagnosticStatus"]
DiagnosticArray = TYPES["diagnostic_msgs/msg/DiagnosticArray"]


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


def diagnostic_array(
    stamp_ns: int,
    frame_id: str,
    level: int,
    name: str,
    message: str,
    hardware_id: str,
    values: Any,
) -> DiagnosticArray:
    """As :func:`aeroguide.ros2.messages.diagnostic_array`: one status, ``(key, value)``
    string pairs."""
    status = DiagnosticStatus(
        level=int(level),
        name=name,
        message=message,
        hardware_id=hardware_id,
        values=[KeyValue(key=k, value=v) for k, v in values],
    )
    return DiagnosticArray(header=_h(stamp_ns, frame_id), status=[status])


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
    "DiagnosticArray",
    "DiagnosticStatus",
    "Duration",
    "Header",
    "KeyValue",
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
    "dds_struct",
    "diagnostic_array",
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
