"""Conversion between rosbags' typestore messages (bags) and Cyclone DDS samples (live
topics), field by field, for every type of :data:`aeroguide.ros2.dds_types.TYPES`: e.g. to replay
a recorded bag onto DDS, or to store live samples with the rosbags writer.

Both directions follow the one definition of each type, the typestore's field definitions
(:data:`aeroguide.ros2.messages.TYPESTORE`, from which the DDS structs are generated): nested
messages are converted recursively, arrays and sequences of numbers are NumPy arrays of the
field's dtype in rosbags and lists in cyclonedds, everything else is copied. Both sides
serialise to the same CDR bytes (``tests/ros2/test_ros2_types_once.py``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from rosbags.interfaces import Nodetype

from aeroguide.ros2.dds_types import TYPES
from aeroguide.ros2.messages import TYPESTORE

__all__ = ["from_typestore", "to_typestore"]

_NUMPY = {"bool": np.bool_, "byte": np.int8, "char": np.uint8}
"""NumPy dtype of the ROS 2 primitives whose name is not a NumPy dtype name."""

_COPY, _MESSAGE, _MESSAGES, _NUMBERS, _OCTETS = range(5)


def _plan(msgtype: str) -> list[tuple[str, int, Any]]:
    """(field name, how to convert it, dtype of a numeric array) of every field of a type."""
    plan = []
    for name, (kind, arg) in TYPESTORE.fielddefs[msgtype][1]:
        how, dtype = _COPY, None
        if kind == Nodetype.NAME:
            how = _MESSAGE
        elif kind in (Nodetype.ARRAY, Nodetype.SEQUENCE):
            sub_kind, sub = arg[0]
            if sub_kind == Nodetype.NAME:
                how = _MESSAGES
            elif sub[0] != "string":
                dtype = np.dtype(_NUMPY.get(sub[0], sub[0]))
                # cyclonedds holds fixed arrays of uint8 as ``bytes``
                how = _OCTETS if kind == Nodetype.ARRAY and dtype == np.uint8 else _NUMBERS
        plan.append((name, how, dtype))
    return plan


_PLANS = {t: _plan(t) for t in TYPES}
_TS_TYPES = {t: TYPESTORE.types[t] for t in TYPES}
_ROS_TYPE = {cls: t for t, cls in TYPES.items()}


def from_typestore(msg: Any) -> Any:
    """DDS sample of a rosbags typestore message (recursively, field by field).

    Examples
    --------
    >>> from aeroguide.ros2 import messages as M
    >>> from aeroguide.ros2.dds_types import vec3
    >>> s = from_typestore(M.pose_stamped(5, "world", (1.0, 2.0, 0.0)))
    >>> type(s).__name__, vec3(s.pose.position), s.header.frame_id
    ('PoseStamped', (1.0, 2.0, 0.0), 'world')
    """
    values = {}
    for name, how, _ in _PLANS[msg.__msgtype__]:
        v = getattr(msg, name)
        if how == _MESSAGE:
            v = from_typestore(v)
        elif how == _MESSAGES:
            v = [from_typestore(e) for e in v]
        elif how == _NUMBERS:
            v = np.asarray(v).tolist()
        elif how == _OCTETS:
            v = np.asarray(v).tobytes()
        values[name] = v
    return TYPES[msg.__msgtype__](**values)


def to_typestore(sample: Any) -> Any:
    """rosbags typestore message of a DDS sample (the inverse of :func:`from_typestore`).

    Examples
    --------
    >>> from aeroguide.ros2.dds_types import odometry
    >>> m = to_typestore(odometry(7, "odom", "base_link", (1.0, 2.0, 3.0), (0.5, 0.0, 0.0)))
    >>> m.__msgtype__, m.pose.pose.position.z, m.pose.covariance.dtype, m.pose.covariance.shape
    ('nav_msgs/msg/Odometry', 3.0, dtype('float64'), (36,))
    """
    msgtype = _ROS_TYPE[type(sample)]
    values = {}
    for name, how, dtype in _PLANS[msgtype]:
        v = getattr(sample, name)
        if how == _MESSAGE:
            v = to_typestore(v)
        elif how == _MESSAGES:
            v = [to_typestore(e) for e in v]
        elif how == _NUMBERS:
            v = np.asarray(v, dtype=dtype)
        elif how == _OCTETS:
            v = np.frombuffer(v, dtype=dtype).copy()
        values[name] = v
    return _TS_TYPES[msgtype](**values)
