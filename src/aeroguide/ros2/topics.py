"""ROS 2 topic names, message types and frame ids of an aeroguide system, defined once.

Every stream has a *role* (a field of :class:`TopicMap`), a default topic name and one ROS 2
message type (:data:`ROLE_TYPES`). Frames follow REP 103 (SI units, right-handed, z up) and
REP 105 (``world`` → ``odom`` → ``base_link``), plus a frame for the force sensor.

=================== ========================================= =========================
role                default topic                             type
=================== ========================================= =========================
wrench              /aeroguide/force_sensor/wrench            WrenchStamped
handle_pose         /aeroguide/human/handle_pose              PoseStamped
handle_velocity     /aeroguide/human/handle_velocity          TwistStamped
robot_odometry      /aeroguide/robot/odometry                 Odometry
velocity_estimate   /aeroguide/human/velocity_estimate        TwistStamped
setpoint            /aeroguide/robot/setpoint                 MultiDOFJointTrajectory
guidance_force      /aeroguide/controller/guidance_force      WrenchStamped
admittance_input    /aeroguide/controller/admittance_input    WrenchStamped
goal                /aeroguide/controller/goal                PoseStamped
adaptation          /aeroguide/controller/adaptation          DiagnosticArray
gt_human_pose       /aeroguide/ground_truth/human_pose        PoseStamped
gt_human_twist      /aeroguide/ground_truth/human_twist       TwistStamped
gt_robot_odometry   /aeroguide/ground_truth/robot_odometry    Odometry
gt_cable_wrench     /aeroguide/ground_truth/cable_wrench      WrenchStamped
tf                  /tf                                       TFMessage
tf_static           /tf_static                                TFMessage
=================== ========================================= =========================

Types are ``geometry_msgs/msg/...`` except ``nav_msgs/msg/Odometry``,
``trajectory_msgs/msg/MultiDOFJointTrajectory`` (the set-point form ETH's MAV MPC takes),
``diagnostic_msgs/msg/DiagnosticArray`` (the adaptation of b_A, key-value pairs:
:mod:`aeroguide.ros2.adaptation_topic`) and ``tf2_msgs/msg/TFMessage``.

Sign convention of the force sensor: it sits between the cable and the drone and measures the
force the cable applies to the *robot*, ``-f_c`` (``eqn:cableForce``: ``f_c`` acts on the
human, the robot feels ``-f_c``). The ground-truth ``gt_cable_wrench`` carries the human-side
``f_c`` itself, in the world frame.

Examples
--------
>>> t = TopicMap(wrench="/rokubi/wrench")
>>> t.wrench, t.handle_pose
('/rokubi/wrench', '/aeroguide/human/handle_pose')
>>> ROLE_TYPES["wrench"]
'geometry_msgs/msg/WrenchStamped'
>>> TopicMap(wrench="rokubi wrench")
Traceback (most recent call last):
...
pydantic_core._pydantic_core.ValidationError: 1 validation error for TopicMap
wrench
  Value error, must be an absolute ROS 2 name ...
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

WRENCH_STAMPED = "geometry_msgs/msg/WrenchStamped"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
TWIST_STAMPED = "geometry_msgs/msg/TwistStamped"
ODOMETRY = "nav_msgs/msg/Odometry"
MULTI_DOF_TRAJECTORY = "trajectory_msgs/msg/MultiDOFJointTrajectory"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
DIAGNOSTIC_ARRAY = "diagnostic_msgs/msg/DiagnosticArray"

ROLE_TYPES: dict[str, str] = {
    "wrench": WRENCH_STAMPED,
    "handle_pose": POSE_STAMPED,
    "handle_velocity": TWIST_STAMPED,
    "robot_odometry": ODOMETRY,
    "velocity_estimate": TWIST_STAMPED,
    "setpoint": MULTI_DOF_TRAJECTORY,
    "guidance_force": WRENCH_STAMPED,
    "admittance_input": WRENCH_STAMPED,
    "goal": POSE_STAMPED,
    "adaptation": DIAGNOSTIC_ARRAY,
    "gt_human_pose": POSE_STAMPED,
    "gt_human_twist": TWIST_STAMPED,
    "gt_robot_odometry": ODOMETRY,
    "gt_cable_wrench": WRENCH_STAMPED,
    "tf": TF_MESSAGE,
    "tf_static": TF_MESSAGE,
}
"""Message type of each topic role of :class:`TopicMap`."""

FRAME_FIELDS = ("world_frame", "odom_frame", "base_frame", "sensor_frame")
"""Fields of :class:`TopicMap` that hold frame ids rather than topic names."""

_TOPIC = re.compile(r"^(/[A-Za-z_][A-Za-z0-9_]*)+$")
_FRAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_/.\-]*$")


def _topic(default: str, what: str) -> Any:
    return Field(default, description=what)


class TopicMap(BaseModel):
    """Topic names and frame ids, all configurable (defaults in the module table).

    Topic names must be absolute ROS 2 names (``/a/b``, tokens of letters, digits and ``_``,
    not starting with a digit, no ``__``) and pairwise distinct. Frame ids must not start with
    ``/`` (tf2 rejects that in ROS 2).
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    wrench: str = _topic("/aeroguide/force_sensor/wrench", "force sensor, force on the robot")
    handle_pose: str = _topic("/aeroguide/human/handle_pose", "human handle pose p_H")
    handle_velocity: str = _topic(
        "/aeroguide/human/handle_velocity",
        "measured human handle velocity v_H, world axes (for estimator.method = measured)",
    )
    robot_odometry: str = _topic("/aeroguide/robot/odometry", "robot state p_R, v_R")
    velocity_estimate: str = _topic(
        "/aeroguide/human/velocity_estimate", "human velocity as read by the law"
    )
    setpoint: str = _topic("/aeroguide/robot/setpoint", "admittance reference to the MPC")
    guidance_force: str = _topic(
        "/aeroguide/controller/guidance_force", "desired (saturated) guidance force γ"
    )
    admittance_input: str = _topic(
        "/aeroguide/controller/admittance_input", "admittance input u_A (Γ or Γ_H)"
    )
    goal: str = _topic("/aeroguide/controller/goal", "goal tracked, p_H^r")
    adaptation: str = _topic(
        "/aeroguide/controller/adaptation", "adaptation of b_A: b̂_H, its sd, b_A, the tank"
    )
    gt_human_pose: str = _topic("/aeroguide/ground_truth/human_pose", "true p_H")
    gt_human_twist: str = _topic("/aeroguide/ground_truth/human_twist", "true v_H")
    gt_robot_odometry: str = _topic("/aeroguide/ground_truth/robot_odometry", "true p_R, v_R")
    gt_cable_wrench: str = _topic("/aeroguide/ground_truth/cable_wrench", "true f_c on human")
    tf: str = _topic("/tf", "dynamic transforms (odom → base_link)")
    tf_static: str = _topic("/tf_static", "static transforms")

    world_frame: str = Field("world", description="fixed world frame F_W (REP 105 'world')")
    odom_frame: str = Field("odom", description="odometry frame, world-aligned (REP 105)")
    base_frame: str = Field("base_link", description="robot body frame (REP 105)")
    sensor_frame: str = Field("force_sensor", description="frame of the force sensor")

    @field_validator(*ROLE_TYPES)
    @classmethod
    def _check_topic(cls, v: str) -> str:
        if not _TOPIC.match(v) or "__" in v:
            raise ValueError(
                f"must be an absolute ROS 2 name like '/a/b_c' (tokens of letters, digits and "
                f"'_', not starting with a digit, no '__', no trailing '/'), got {v!r}"
            )
        return v

    @field_validator(*FRAME_FIELDS)
    @classmethod
    def _check_frame(cls, v: str) -> str:
        if not _FRAME.match(v):
            raise ValueError(
                f"must be a tf2 frame id (non-empty, no leading '/', no spaces), got {v!r}"
            )
        return v

    @model_validator(mode="after")
    def _distinct(self) -> TopicMap:
        seen: dict[str, str] = {}
        for role in ROLE_TYPES:
            name = getattr(self, role)
            if name in seen:
                raise ValueError(f"topics {seen[name]!r} and {role!r} are both {name!r}")
            seen[name] = role
        if self.base_frame == self.world_frame:
            raise ValueError(f"base_frame and world_frame are both {self.base_frame!r}")
        return self

    def topic_types(self) -> dict[str, str]:
        """Map each topic name to its message type.

        Examples
        --------
        >>> TopicMap().topic_types()["/tf"]
        'tf2_msgs/msg/TFMessage'
        """
        return {getattr(self, role): msgtype for role, msgtype in ROLE_TYPES.items()}

    def role_of(self, topic: str) -> str | None:
        """Return the role whose topic is ``topic``, or None.

        Examples
        --------
        >>> TopicMap().role_of("/aeroguide/human/handle_pose")
        'handle_pose'
        """
        return next((r for r in ROLE_TYPES if getattr(self, r) == topic), None)

    @property
    def world_frames(self) -> frozenset[str]:
        """Frames whose axes are world-aligned: ``world_frame`` and ``odom_frame``."""
        return frozenset({self.world_frame, self.odom_frame})


def parse_topic_overrides(items: Sequence[str], base: TopicMap | None = None) -> TopicMap:
    """Build a :class:`TopicMap` from ``ROLE=VALUE`` strings (as a CLI ``--topics`` gives).

    Parameters
    ----------
    items : sequence of str
        Each ``"role=/topic/name"`` or ``"frame_field=frame_id"``; commas also separate items.
    base : TopicMap, optional
        Map to update; default :class:`TopicMap()`.

    Returns
    -------
    TopicMap

    Raises
    ------
    ValueError
        An item without ``=``, an unknown role (the message lists the valid ones), or a value
        that fails :class:`TopicMap` validation.

    Examples
    --------
    >>> m = parse_topic_overrides(["wrench=/ft/wrench,handle_pose=/vicon/handle"])
    >>> m.wrench, m.handle_pose
    ('/ft/wrench', '/vicon/handle')
    >>> parse_topic_overrides(["wrenchh=/x"])
    Traceback (most recent call last):
    ...
    ValueError: --topics: unknown role 'wrenchh'; valid: wrench, handle_pose, ...
    """
    base = TopicMap() if base is None else base
    updates: dict[str, str] = {}
    valid = (*ROLE_TYPES, *FRAME_FIELDS)
    for item in (p.strip() for raw in items for p in raw.split(",")):
        if not item:
            continue
        key, sep, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if not sep:
            raise ValueError(f"--topics: expected ROLE=VALUE, got {item!r}")
        if key not in valid:
            raise ValueError(f"--topics: unknown role {key!r}; valid: {', '.join(valid)}")
        updates[key] = value
    return TopicMap.model_validate({**base.model_dump(), **updates})
