"""Streams of stamped messages as NumPy arrays (:class:`TopicSeries`), and back.

======================================= ===================================================
message type                            fields (units)
======================================= ===================================================
``geometry_msgs/msg/WrenchStamped``     ``force`` [N], ``torque`` [N m]
``geometry_msgs/msg/PoseStamped``       ``position`` [m], ``orientation`` (x, y, z, w)
``geometry_msgs/msg/TwistStamped``      ``linear`` [m/s], ``angular`` [rad/s]
``nav_msgs/msg/Odometry``               ``position``, ``orientation``, ``linear``,
                                        ``angular``; ``child_frame_id``
``trajectory_msgs/msg/MultiDOFJoint…``  ``position``, ``orientation``, ``linear``,
                                        ``angular``, ``linear_acceleration``,
                                        ``angular_acceleration`` of the first point and
                                        joint; ``child_frame_id`` = the joint name
======================================= ===================================================

Stamps are integer nanoseconds (int64), fields float64 arrays of shape ``(n, width)``.

Examples
--------
>>> from aeroguide.ros2.messages import deserialize, serialize
>>> s = TopicSeries.build(WRENCH_STAMPED, [0, 10_000_000], "force_sensor",
...                       force=[[1.0, 2.0, 3.0], [0.0, 0.0, 5.0]])
>>> data = [serialize(m) for m in to_messages(s)]
>>> back = to_series(WRENCH_STAMPED, [deserialize(d, WRENCH_STAMPED) for d in data])
>>> back.stamp_ns.tolist(), back["force"].tolist(), back.frame_id
([0, 10000000], [[1.0, 2.0, 3.0], [0.0, 0.0, 5.0]], 'force_sensor')
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from aeroguide.ros2.messages import (
    IDENTITY,
    multi_dof_setpoint,
    odometry,
    pose_stamped,
    time_ns,
    twist_stamped,
    wrench_stamped,
)
from aeroguide.ros2.topics import (
    MULTI_DOF_TRAJECTORY,
    ODOMETRY,
    POSE_STAMPED,
    TWIST_STAMPED,
    WRENCH_STAMPED,
)

__all__ = ["FIELDS", "TopicSeries", "message_at", "to_messages", "to_series"]

FIELDS: dict[str, dict[str, int]] = {
    WRENCH_STAMPED: {"force": 3, "torque": 3},
    POSE_STAMPED: {"position": 3, "orientation": 4},
    TWIST_STAMPED: {"linear": 3, "angular": 3},
    ODOMETRY: {"position": 3, "orientation": 4, "linear": 3, "angular": 3},
    MULTI_DOF_TRAJECTORY: {
        "position": 3,
        "orientation": 4,
        "linear": 3,
        "angular": 3,
        "linear_acceleration": 3,
        "angular_acceleration": 3,
    },
}
"""Array fields (and widths) of each message type a :class:`TopicSeries` can hold."""

_DEFAULTS = {"orientation": IDENTITY}


@dataclass(frozen=True, eq=False)
class TopicSeries:
    """A stream of stamped messages of one type as arrays.

    Attributes
    ----------
    msgtype : str
        ROS 2 message type, a key of :data:`FIELDS`.
    stamp_ns : numpy.ndarray of int64, shape (n,)
        Header stamps [ns].
    frame_ids : tuple of str
        Distinct header frame ids, in order of first appearance.
    fields : dict of str to numpy.ndarray
        Each field of ``FIELDS[msgtype]``, shape (n, width).
    child_frame_ids : tuple of str
        Distinct child frames (Odometry) or joint names (MultiDOFJointTrajectory); else ().
    log_ns : numpy.ndarray of int64, shape (n,), optional
        Bag log (receive) times [ns], when read from a bag.
    topic : str
    """

    msgtype: str
    stamp_ns: np.ndarray
    frame_ids: tuple[str, ...]
    fields: dict[str, np.ndarray] = field(repr=False)
    child_frame_ids: tuple[str, ...] = ()
    log_ns: np.ndarray | None = field(default=None, repr=False)
    topic: str = ""

    @classmethod
    def build(
        cls,
        msgtype: str,
        stamp_ns: Any,
        frame_id: str,
        child_frame_id: str | None = None,
        **fields: Any,
    ) -> TopicSeries:
        """Series of ``n`` messages in one frame; omitted fields are zero (identity rotation).

        Raises
        ------
        ValueError
            Unknown type or field, a field whose shape is not (n, width).
        """
        if msgtype not in FIELDS:
            raise ValueError(f"msgtype {msgtype!r} not supported; supported: {sorted(FIELDS)}")
        stamps = np.asarray(stamp_ns, dtype=np.int64).reshape(-1)
        n, widths = stamps.shape[0], FIELDS[msgtype]
        if unknown := sorted(set(fields) - set(widths)):
            raise ValueError(f"{msgtype}: unknown fields {unknown}; fields: {list(widths)}")
        arrays = {}
        for name, width in widths.items():
            default = _DEFAULTS.get(name, (0.0,) * width)
            a = np.asarray(fields.get(name, np.tile(default, (n, 1))), dtype=float)
            if a.shape != (n, width):
                raise ValueError(f"{msgtype}.{name}: shape must be ({n}, {width}), got {a.shape}")
            arrays[name] = a
        needs_child = msgtype in (ODOMETRY, MULTI_DOF_TRAJECTORY)
        if needs_child and not child_frame_id:
            raise ValueError(f"{msgtype} needs a child_frame_id (child frame or joint name)")
        return cls(msgtype, stamps, (frame_id,), arrays, (child_frame_id,) if needs_child else ())

    def __getitem__(self, name: str) -> np.ndarray:
        return self.fields[name]

    def __len__(self) -> int:
        return int(self.stamp_ns.shape[0])

    def by_time(self, stamps: str = "header") -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Times [ns] (``"header"`` stamps or ``"log"`` times) sorted, and fields in that order."""
        t = self.stamp_ns if stamps == "header" else self.log_ns
        if t is None:
            raise ValueError(f"topic {self.topic!r} has no log times (not read from a bag)")
        order = np.argsort(t, kind="stable")
        return t[order], {k: v[order] for k, v in self.fields.items()}

    @property
    def frame_id(self) -> str:
        """The single header frame id (ValueError if the stream mixes frames)."""
        if len(self.frame_ids) != 1:
            raise ValueError(
                f"topic {self.topic!r} has frame ids {list(self.frame_ids)}, expected exactly one"
            )
        return self.frame_ids[0]


def message_at(series: TopicSeries, i: int) -> Any:
    """Message ``i`` of a single-frame :class:`TopicSeries`."""
    frame, f, kind, ns = series.frame_id, series.fields, series.msgtype, int(series.stamp_ns[i])
    child = series.child_frame_ids[0] if series.child_frame_ids else ""
    if kind == WRENCH_STAMPED:
        return wrench_stamped(ns, frame, f["force"][i], f["torque"][i])
    if kind == POSE_STAMPED:
        return pose_stamped(ns, frame, f["position"][i], f["orientation"][i])
    if kind == TWIST_STAMPED:
        return twist_stamped(ns, frame, f["linear"][i], f["angular"][i])
    if kind == ODOMETRY:
        return odometry(
            ns, frame, child, f["position"][i], f["linear"][i], f["orientation"][i], f["angular"][i]
        )
    return multi_dof_setpoint(
        ns,
        frame,
        child,
        f["position"][i],
        f["linear"][i],
        f["linear_acceleration"][i],
        f["orientation"][i],
        f["angular"][i],
        f["angular_acceleration"][i],
    )


def to_messages(series: TopicSeries) -> list[Any]:
    """Messages of a single-frame :class:`TopicSeries` (inverse of :func:`to_series`)."""
    return [message_at(series, i) for i in range(len(series))]


def _v(m: Any) -> tuple[float, float, float]:
    return (m.x, m.y, m.z)


def _q(m: Any) -> tuple[float, float, float, float]:
    return (m.x, m.y, m.z, m.w)


_NAN3 = (np.nan,) * 3


def _row(kind: str, m: Any) -> tuple[tuple[float, ...], ...]:
    if kind == WRENCH_STAMPED:
        return _v(m.wrench.force), _v(m.wrench.torque)
    if kind == POSE_STAMPED:
        return _v(m.pose.position), _q(m.pose.orientation)
    if kind == TWIST_STAMPED:
        return _v(m.twist.linear), _v(m.twist.angular)
    if kind == ODOMETRY:
        p, t = m.pose.pose, m.twist.twist
        return _v(p.position), _q(p.orientation), _v(t.linear), _v(t.angular)
    if not m.points or not m.points[0].transforms:
        raise ValueError(
            f"{kind} message without a point or transform (stamp {time_ns(m.header.stamp)} ns)"
        )
    pt = m.points[0]
    tr = pt.transforms[0]
    vel = (
        (_v(pt.velocities[0].linear), _v(pt.velocities[0].angular))
        if pt.velocities
        else (_NAN3, _NAN3)
    )
    acc = (
        (_v(pt.accelerations[0].linear), _v(pt.accelerations[0].angular))
        if pt.accelerations
        else (_NAN3, _NAN3)
    )
    return _v(tr.translation), _q(tr.rotation), *vel, *acc


def _child(kind: str, m: Any) -> str | None:
    if kind == ODOMETRY:
        return m.child_frame_id
    if kind == MULTI_DOF_TRAJECTORY:
        return m.joint_names[0] if m.joint_names else ""
    return None


def to_series(
    msgtype: str, msgs: Sequence[Any], log_ns: Any = None, topic: str = ""
) -> TopicSeries:
    """Arrays of a sequence of messages of one type (inverse of :func:`to_messages`).

    For ``MultiDOFJointTrajectory`` the first point of the first joint is taken; a point
    without velocities or accelerations gives NaN there.
    """
    if msgtype not in FIELDS:
        raise ValueError(f"msgtype {msgtype!r} not supported; supported: {sorted(FIELDS)}")
    try:
        rows = [_row(msgtype, m) for m in msgs]
        arrays = {
            name: np.array([r[j] for r in rows], dtype=float).reshape(len(rows), width)
            for j, (name, width) in enumerate(FIELDS[msgtype].items())
        }
        frames = tuple(dict.fromkeys(str(m.header.frame_id) for m in msgs))
        children = tuple(dict.fromkeys(c for m in msgs if (c := _child(msgtype, m)) is not None))
        stamps = np.array([time_ns(m.header.stamp) for m in msgs], dtype=np.int64)
    except (AttributeError, TypeError, OverflowError) as err:
        # a bag's own definition of the type that differs from ROS 2's (found by fuzzing)
        raise ValueError(
            f"messages do not have the fields of ROS 2's {msgtype} ({err}); the bag's "
            "definition of the type differs"
        ) from None
    logs = None if log_ns is None else np.asarray(log_ns, dtype=np.int64)
    return TopicSeries(msgtype, stamps, frames, arrays, children, logs, topic)
