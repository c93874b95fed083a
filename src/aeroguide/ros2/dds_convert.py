"""Conversion between rosbags' typestore messages (bags) and Cyclone DDS samples (live
topics), field by field, for every type of :data:`aeroguide.ros2.dds_types.TYPES`: e.g. to replay
a recorded bag onto DDS, or to store live samples with the rosbags writer. Both sides
serialise to the same CDR bytes (``tests/ros2/test_ros2_dds.py``).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from aeroguide.ros2.dds_types import TYPES, ros_type_of

__all__ = ["from_typestore", "to_typestore"]

_CLASSES = frozenset(TYPES.values())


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
    cls = TYPES[msg.__msgtype__]
    values = {}
    for f in dataclasses.fields(cls):
        v = getattr(msg, f.name)
        if hasattr(v, "__msgtype__"):
            v = from_typestore(v)
        elif isinstance(v, np.ndarray):
            v = [float(x) for x in v]
        elif isinstance(v, list):
            v = [from_typestore(e) if hasattr(e, "__msgtype__") else e for e in v]
        values[f.name] = v
    return cls(**values)


def to_typestore(sample: Any) -> Any:
    """rosbags typestore message of a DDS sample (the inverse of :func:`from_typestore`)."""
    from aeroguide.ros2.messages import TYPESTORE

    msgtype = ros_type_of(type(sample))
    cls = TYPESTORE.types[msgtype]
    values = {}
    for f in dataclasses.fields(cls):
        if f.name.startswith("__"):  # rosbags' __msgtype__
            continue
        v = getattr(sample, f.name)
        if type(v) in _CLASSES:
            v = to_typestore(v)
        elif isinstance(v, list) and v and type(v[0]) in _CLASSES:
            v = [to_typestore(e) for e in v]
        elif f.name == "covariance":
            v = np.asarray(v, dtype=np.float64)
        values[f.name] = v
    return cls(**values)
