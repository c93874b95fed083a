"""ROS 2 messages of the guidance system, built from NumPy values and (de)serialised as CDR.

The message classes, their definitions and the CDR (XCDR1, little endian) encoder are
``rosbags``' typestore of ROS 2 Jazzy (:data:`TYPESTORE`), whose type hashes (RIHS01) are those
ROS 2 itself publishes. It is the one definition of every message type: the Cyclone DDS structs
of the live topics are generated from it (:func:`aeroguide.ros2.dds_types.dds_struct`). A
message type of our own would be registered here, below :data:`TYPESTORE`, from its ``.msg``
text (``TYPESTORE.register(get_types_from_msg(text, "pkg/msg/Name"))``, rosbags), and its
topic's role added to :data:`aeroguide.ros2.topics.ROLE_TYPES`. Arrays of many messages are
:mod:`aeroguide.ros2.series`.

Quaternions are in ROS order (x, y, z, w). Stamps are ``builtin_interfaces/msg/Time``:
``sec = ns // 10**9`` (int32) and ``nanosec = ns % 10**9``, so a stamp is an exact integer
number of nanoseconds (:func:`seconds_to_ns` rounds float seconds to the nearest one).
``Odometry`` covariances are written as zeros (exact, simulated data). Its twist is, by the
message's definition, in ``child_frame_id``; the simulated robot has no attitude (identity
orientation), so that equals the world-frame velocity.

Examples
--------
>>> m = wrench_stamped(10_000_000, "force_sensor", (0.0, 0.0, 5.0))
>>> data = serialize(m)
>>> len(data), data[:4].hex()  # CDR little-endian encapsulation header
(84, '00010000')
>>> back = deserialize(data, WRENCH_STAMPED)
>>> time_ns(back.header.stamp), back.wrench.force.z
(10000000, 5.0)
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
from rosbags.serde import SerdeError
from rosbags.typesys import Stores, get_typestore

from aeroguide.ros2.topics import (
    DIAGNOSTIC_ARRAY,
    MULTI_DOF_TRAJECTORY,
    ODOMETRY,
    POSE_STAMPED,
    TF_MESSAGE,
    TWIST_STAMPED,
    WRENCH_STAMPED,
)

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
"""rosbags typestore of ROS 2 Jazzy: message classes, definitions and CDR codecs."""

NS_PER_S = 1_000_000_000
IDENTITY = (0.0, 0.0, 0.0, 1.0)
"""Identity quaternion (x, y, z, w)."""

_T = TYPESTORE.types
_Time, _Duration, _Header = (
    _T["builtin_interfaces/msg/Time"],
    _T["builtin_interfaces/msg/Duration"],
    _T["std_msgs/msg/Header"],
)
_Vector3, _Point, _Quaternion = (
    _T["geometry_msgs/msg/Vector3"],
    _T["geometry_msgs/msg/Point"],
    _T["geometry_msgs/msg/Quaternion"],
)
_INT32 = (-(2**31), 2**31 - 1)
DIAGNOSTIC_STATUS = "diagnostic_msgs/msg/DiagnosticStatus"
KEY_VALUE = "diagnostic_msgs/msg/KeyValue"


def seconds_to_ns(t: Any, offset_ns: int = 0) -> np.ndarray:
    """Float seconds to the nearest integer nanoseconds (int64), plus ``offset_ns``.

    The whole seconds are split off first, so the rounding is exact for any magnitude.

    Examples
    --------
    >>> seconds_to_ns([0.0, 0.001, 1.23, -0.5]).tolist()
    [0, 1000000, 1230000000, -500000000]
    """
    t = np.asarray(t, dtype=float)
    if not np.all(np.isfinite(t)):
        raise ValueError(f"time stamps must be finite, got {t[~np.isfinite(t)][:3].tolist()}")
    whole = np.floor(t)
    ns = whole.astype(np.int64) * NS_PER_S + np.rint((t - whole) * NS_PER_S).astype(np.int64)
    return ns + np.int64(offset_ns)


def time_msg(ns: int) -> Any:
    """``builtin_interfaces/msg/Time`` of an integer nanosecond stamp.

    Examples
    --------
    >>> m = time_msg(-1)
    >>> m.sec, m.nanosec
    (-1, 999999999)
    """
    sec, nanosec = divmod(int(ns), NS_PER_S)
    if not _INT32[0] <= sec <= _INT32[1]:
        raise ValueError(f"stamp {ns} ns: seconds {sec} do not fit builtin_interfaces/Time int32")
    return _Time(sec=sec, nanosec=nanosec)


def time_ns(msg: Any) -> int:
    """Integer nanoseconds of a ``builtin_interfaces`` Time or Duration message."""
    return int(msg.sec) * NS_PER_S + int(msg.nanosec)


def _header(ns: int, frame_id: str) -> Any:
    return _Header(stamp=time_msg(ns), frame_id=frame_id)


def _vec(v: Any, cls: Any = _Vector3) -> Any:
    x, y, z = (float(c) for c in v)
    return cls(x=x, y=y, z=z)


def _quat(q: Any) -> Any:
    x, y, z, w = (float(c) for c in q)
    return _Quaternion(x=x, y=y, z=z, w=w)


def _pose(p: Any, q: Any) -> Any:
    return _T["geometry_msgs/msg/Pose"](position=_vec(p, _Point), orientation=_quat(q))


def _twist(lin: Any, ang: Any) -> Any:
    return _T["geometry_msgs/msg/Twist"](linear=_vec(lin), angular=_vec(ang))


def wrench_stamped(stamp_ns: int, frame_id: str, force: Any, torque: Any = (0, 0, 0)) -> Any:
    """``geometry_msgs/msg/WrenchStamped``: force [N] and torque [N m] in ``frame_id``."""
    wrench = _T["geometry_msgs/msg/Wrench"](force=_vec(force), torque=_vec(torque))
    return _T[WRENCH_STAMPED](header=_header(stamp_ns, frame_id), wrench=wrench)


def pose_stamped(stamp_ns: int, frame_id: str, position: Any, orientation: Any = IDENTITY) -> Any:
    """``geometry_msgs/msg/PoseStamped``: position [m], orientation (x, y, z, w)."""
    return _T[POSE_STAMPED](header=_header(stamp_ns, frame_id), pose=_pose(position, orientation))


def twist_stamped(stamp_ns: int, frame_id: str, linear: Any, angular: Any = (0, 0, 0)) -> Any:
    """``geometry_msgs/msg/TwistStamped``: linear [m/s] and angular [rad/s] velocity."""
    return _T[TWIST_STAMPED](header=_header(stamp_ns, frame_id), twist=_twist(linear, angular))


def odometry(
    stamp_ns: int,
    frame_id: str,
    child_frame_id: str,
    position: Any,
    linear: Any,
    orientation: Any = IDENTITY,
    angular: Any = (0, 0, 0),
) -> Any:
    """``nav_msgs/msg/Odometry``: pose in ``frame_id``, twist in ``child_frame_id``."""
    zeros = np.zeros(36)
    pose = _T["geometry_msgs/msg/PoseWithCovariance"](
        pose=_pose(position, orientation), covariance=zeros
    )
    twist = _T["geometry_msgs/msg/TwistWithCovariance"](
        twist=_twist(linear, angular), covariance=zeros.copy()
    )
    return _T[ODOMETRY](
        header=_header(stamp_ns, frame_id), child_frame_id=child_frame_id, pose=pose, twist=twist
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
) -> Any:
    """``trajectory_msgs/msg/MultiDOFJointTrajectory`` with one joint and one point.

    The point (``time_from_start = 0``) holds the reference pose, velocity [m/s] and
    acceleration [m/s²] of ``joint_name``, as ETH's MAV MPC stack takes a set-point.
    """
    point = _T["trajectory_msgs/msg/MultiDOFJointTrajectoryPoint"](
        transforms=[
            _T["geometry_msgs/msg/Transform"](
                translation=_vec(position), rotation=_quat(orientation)
            )
        ],
        velocities=[_twist(linear, angular)],
        accelerations=[_twist(linear_acceleration, angular_acceleration)],
        time_from_start=_Duration(sec=0, nanosec=0),
    )
    return _T[MULTI_DOF_TRAJECTORY](
        header=_header(stamp_ns, frame_id), joint_names=[joint_name], points=[point]
    )


def diagnostic_array(
    stamp_ns: int,
    frame_id: str,
    level: int,
    name: str,
    message: str,
    hardware_id: str,
    values: Iterable[tuple[str, str]],
) -> Any:
    """``diagnostic_msgs/msg/DiagnosticArray`` holding one ``DiagnosticStatus``: its
    ``level`` (0 OK, 1 WARN, 2 ERROR, 3 STALE), ``name``, ``message``, ``hardware_id`` and
    the ``(key, value)`` string pairs ``values``."""
    status = _T[DIAGNOSTIC_STATUS](
        level=int(level),
        name=name,
        message=message,
        hardware_id=hardware_id,
        values=[_T[KEY_VALUE](key=k, value=v) for k, v in values],
    )
    return _T[DIAGNOSTIC_ARRAY](header=_header(stamp_ns, frame_id), status=[status])


@dataclass(frozen=True)
class Transform:
    """One ``geometry_msgs/msg/TransformStamped``: the pose of ``child`` in ``parent``."""

    parent: str
    child: str
    translation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotation: tuple[float, float, float, float] = IDENTITY
    stamp_ns: int = 0


def tf_message(transforms: Iterable[Transform]) -> Any:
    """``tf2_msgs/msg/TFMessage`` holding the given transforms."""
    stamped = [
        _T["geometry_msgs/msg/TransformStamped"](
            header=_header(tr.stamp_ns, tr.parent),
            child_frame_id=tr.child,
            transform=_T["geometry_msgs/msg/Transform"](
                translation=_vec(tr.translation), rotation=_quat(tr.rotation)
            ),
        )
        for tr in transforms
    ]
    return _T[TF_MESSAGE](transforms=stamped)


def transforms_of(msg: Any) -> list[Transform]:
    """The transforms of a ``tf2_msgs/msg/TFMessage``."""
    out = []
    for ts in msg.transforms:
        tr, q = ts.transform.translation, ts.transform.rotation
        out.append(
            Transform(
                ts.header.frame_id,
                ts.child_frame_id,
                (tr.x, tr.y, tr.z),
                (q.x, q.y, q.z, q.w),
                time_ns(ts.header.stamp),
            )
        )
    return out


def serialize(msg: Any) -> bytes:
    """CDR bytes (ROS 2 wire and bag format) of a typestore message."""
    return bytes(TYPESTORE.serialize_cdr(msg, msg.__msgtype__))


class CdrError(ValueError):
    """Bytes that are not a CDR message of the type asked for (truncated, damaged, other type)."""


def deserialize(data: bytes | memoryview, msgtype: str) -> Any:
    """Typestore message of CDR bytes of type ``msgtype``.

    Raises
    ------
    CdrError
        ``data`` does not decode as ``msgtype`` (``tests/ros2/test_messages_fuzz.py``).
    ValueError
        ``msgtype`` is not a type of :data:`TYPESTORE`.

    Examples
    --------
    >>> deserialize(serialize(wrench_stamped(0, "f", (0, 0, 1)))[:30], WRENCH_STAMPED)
    Traceback (most recent call last):
    ...
    aeroguide.ros2.messages.CdrError: 30 bytes are not a CDR geometry_msgs/msg/WrenchStamped: ...
    """
    if msgtype not in TYPESTORE.types:
        raise ValueError(f"unknown message type {msgtype!r}")
    try:
        return TYPESTORE.deserialize_cdr(bytes(data), msgtype)
    except SerdeError as err:
        raise CdrError(f"{len(data)} bytes are not a CDR {msgtype}: {err}") from None


def message_definition(msgtype: str) -> tuple[str, str]:
    """The ``ros2msg`` definition text and the RIHS01 type hash of ``msgtype``.

    Examples
    --------
    >>> message_definition("geometry_msgs/msg/WrenchStamped")[1][:14]
    'RIHS01_8dc3dea'
    """
    return TYPESTORE.generate_msgdef(msgtype, ros_version=2)[0], TYPESTORE.hash_rihs01(msgtype)
