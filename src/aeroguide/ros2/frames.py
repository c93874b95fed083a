"""Frames of a measured wrench: from the sensor's axes to world axes, through ``/tf_static``.

A force/torque sensor publishes its wrench in its own frame (``header.frame_id``, e.g.
``force_sensor``), fixed on the robot body; the guidance law needs the force in world axes
(REP 103). :class:`WrenchAxes` resolves a frame in one of four modes:

- ``"world"``: the frame's axes are world-aligned (a simulator, a gimballed sensor): as is;
- ``"body"``: the sensor axes are the robot body's: rotate by the robot attitude (odometry);
- ``"sensor"``: follow the static transforms (``tf2_msgs/msg/TFMessage`` on ``/tf_static``)
  from the frame to the robot body frame (the odometry's ``child_frame_id``), then rotate by
  the attitude;
- ``"auto"``: as is if the frame is a world frame (``world_frame``, ``odom_frame``); else the
  static chain to a world frame; else the static chain to the body and the attitude.

A frame that the mode cannot resolve (no transform yet, no attitude yet) gives ``None``: the
caller drops the message rather than apply a force in the wrong axes. Only rotations matter
(a force is a free vector), so translations are ignored.

Examples
--------
>>> import math
>>> axes = WrenchAxes("auto", world_frames=("world", "odom"), body_frame="base_link")
>>> print(axes.to_world("force_sensor", (1.0, 0.0, 0.0), attitude=(0.0, 0.0, 0.0, 1.0)))
None
>>> h = math.sqrt(0.5)
>>> axes.add_static("base_link", "force_sensor", (0.0, 0.0, h, h))  # sensor yawed by 90°
True
>>> axes.to_world("force_sensor", (1.0, 0.0, 0.0), attitude=(0.0, 0.0, 0.0, 1.0)).round(12)
array([0., 1., 0.])
>>> axes.describe()["force_sensor"]
"force_sensor → 'base_link' by tf_static, → world by the robot attitude"
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any, Literal

import numpy as np
from scipy.spatial.transform import Rotation

__all__ = ["MODES", "WrenchAxes", "quat_rotate", "static_chain", "unit_quaternion"]

Mode = Literal["world", "body", "sensor", "auto"]
MODES: tuple[str, ...] = ("world", "body", "sensor", "auto")
"""The values of ``WrenchAxes(mode=...)`` (and of the node's ``--wrench-axes``)."""


def quat_rotate(q: tuple[float, float, float, float], v: Any) -> np.ndarray:
    """Rotate ``v`` by the unit quaternion ``q = (x, y, z, w)`` (child → parent axes)."""
    x, y, z, w = q
    u = np.array([x, y, z])
    v = np.asarray(v, dtype=float)
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def unit_quaternion(q: Any) -> tuple[float, float, float, float] | None:
    """``q = (x, y, z, w)`` scaled to unit norm; ``None`` if it is not finite and non-zero."""
    a = np.asarray(q, dtype=float)
    n = float(np.linalg.norm(a)) if a.shape == (4,) else math.nan
    if not (math.isfinite(n) and n > 0.0):
        return None
    x, y, z, w = (a / n).tolist()
    return (x, y, z, w)


def static_chain(
    frame: str, stops: Iterable[str], static: Mapping[str, tuple[str, Rotation]]
) -> tuple[str, Rotation] | None:
    """Rotation from ``frame`` to the first frame of ``stops`` up the static tree.

    ``static`` maps a child frame to its parent and the rotation of the child in the parent
    (``v_parent = R v_child``). Returns the frame reached and the composed rotation, or
    ``None`` if the chain breaks or loops.
    """
    stops = set(stops)
    rot, seen = Rotation.identity(), set()
    while frame not in stops:
        if frame in seen or frame not in static:
            return None
        seen.add(frame)
        parent, r = static[frame]
        rot, frame = r * rot, parent
    return frame, rot


class WrenchAxes:
    """Expresses wrench forces in world axes (module notes).

    Parameters
    ----------
    mode : {"world", "body", "sensor", "auto"}
    world_frames : iterable of str
        Frames whose axes are the world's (``TopicMap.world_frames``).
    body_frame : str
        The robot body frame; replaced by the odometry's ``child_frame_id`` through
        :meth:`set_body_frame`.
    """

    def __init__(
        self, mode: Mode = "auto", world_frames: Iterable[str] = ("world",), body_frame: str = ""
    ) -> None:
        if mode not in MODES:
            raise ValueError(f"wrench axes mode {mode!r}: must be one of {', '.join(MODES)}")
        self.mode = mode
        self.world_frames = tuple(world_frames)
        self.body_frame = body_frame
        self._static: dict[str, tuple[str, Rotation]] = {}
        self._resolved: dict[str, tuple[bool, tuple[float, ...] | None, str]] = {}

    def add_static(self, parent: str, child: str, rotation: Any) -> bool:
        """Take one static transform (the rotation ``(x, y, z, w)`` of ``child`` in
        ``parent``); ``False`` (and ignored) if the quaternion is not finite and non-zero."""
        q = np.asarray(rotation, dtype=float)
        if q.shape != (4,) or not np.isfinite(q).all() or not np.linalg.norm(q) > 0:
            return False
        self._static[child] = (parent, Rotation.from_quat(q))
        self._resolved.clear()
        return True

    def set_body_frame(self, frame: str) -> None:
        """Use ``frame`` (an odometry ``child_frame_id``) as the robot body frame."""
        if frame and frame != self.body_frame:
            self.body_frame = frame
            self._resolved.clear()

    def _resolve(self, frame: str) -> tuple[bool, tuple[float, ...] | None, str] | None:
        """``(needs attitude, static rotation or None, note)`` for ``frame``, or ``None``."""
        if frame in self._resolved:
            return self._resolved[frame]
        found = None
        if self.mode == "world" or (self.mode == "auto" and frame in self.world_frames):
            found = (False, None, f"{frame} (world axes)")
        elif self.mode == "body":
            found = (True, None, f"{frame} (body axes), → world by the robot attitude")
        else:
            to_world = static_chain(frame, self.world_frames, self._static)
            if self.mode == "auto" and to_world is not None:
                stop, rot = to_world
                found = (False, tuple(rot.as_quat()), f"{frame} → {stop!r} by tf_static")
            elif (to_body := static_chain(frame, (self.body_frame,), self._static)) is not None:
                stop, rot = to_body
                note = f"{frame} → {stop!r} by tf_static, → world by the robot attitude"
                found = (True, tuple(rot.as_quat()), note)
        if found is not None:
            self._resolved[frame] = found
        return found

    def to_world(self, frame: str, force: Any, attitude: Any | None) -> np.ndarray | None:
        """The force (3,) [N] given in ``frame``, in world axes; ``None`` if unresolved.

        ``attitude`` is the robot body's orientation ``(x, y, z, w)`` in the world (the
        newest odometry), or ``None`` if none was received yet; it is normalised, and a zero
        or non-finite one resolves nothing.
        """
        found = self._resolve(frame)
        if found is None:
            return None
        needs_attitude, q_static, _ = found
        f = np.asarray(force, dtype=float)
        if q_static is not None:
            f = quat_rotate(q_static, f)  # type: ignore[arg-type]
        if needs_attitude:
            q = None if attitude is None else unit_quaternion(attitude)
            if q is None:
                return None
            f = quat_rotate(q, f)
        return f

    def describe(self) -> dict[str, str]:
        """How each frame seen so far was resolved (for reports)."""
        return {frame: note for frame, (_, _, note) in self._resolved.items()}
