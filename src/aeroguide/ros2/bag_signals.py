"""Signals derived from bag series for :func:`aeroguide.ros2.evaluate.evaluate_bag`: the
planar speed of the handle from its positions, and the measured wrench in world axes (through
``/tf_static`` and the robot odometry)."""

from __future__ import annotations

from typing import Literal

import numpy as np
from scipy.signal import savgol_filter
from scipy.spatial.transform import Rotation

from aeroguide.ros2.bag import Bag, BagError
from aeroguide.ros2.frames import static_chain
from aeroguide.ros2.messages import NS_PER_S
from aeroguide.ros2.series import TopicSeries
from aeroguide.ros2.topics import ODOMETRY, TopicMap

__all__ = ["planar_speed", "require_finite", "world_force"]


def planar_speed(t_ns: np.ndarray, p: np.ndarray, window: float, topic: str) -> np.ndarray:
    """Planar speed ‖v_xy‖ [m/s] at the stamps ``t_ns`` [ns] of positions ``p`` (n, 3) [m]:
    central differences on the stamps for ``window = 0``, else a Savitzky–Golay (order 2)
    derivative over ``window`` [s] on a uniform resampling at the median period."""
    if t_ns.size < 3:
        raise BagError(f"{topic}: {t_ns.size} pose samples; at least 3 are needed for a speed")
    if np.any(np.diff(t_ns) == 0):
        raise BagError(
            f"{topic}: {int(np.sum(np.diff(t_ns) == 0))} repeated stamps; a speed "
            "by differences needs distinct times (try stamps='log')"
        )
    t = (t_ns - t_ns[0]) / NS_PER_S
    xy = p[:, :2]
    if window == 0.0:
        v = np.gradient(xy, t, axis=0, edge_order=2)
    else:
        h = float(np.median(np.diff(t)))
        n_win = 2 * round(window / (2 * h)) + 1
        grid = np.arange(0.0, t[-1] + 0.5 * h, h)
        if n_win < 3 or n_win > grid.size:
            raise BagError(
                f"speed_window = {window} s is {n_win} samples at the pose period "
                f"{h:.6g} s; it needs 3..{grid.size}"
            )
        pu = np.column_stack([np.interp(grid, t, xy[:, j]) for j in range(2)])
        vu = savgol_filter(pu, n_win, 2, deriv=1, delta=h, axis=0, mode="interp")
        v = np.column_stack([np.interp(t, grid, vu[:, j]) for j in range(2)])
    return np.hypot(v[:, 0], v[:, 1])


def world_force(
    bag: Bag,
    tm: TopicMap,
    wrench: TopicSeries,
    t_w: np.ndarray,
    f: np.ndarray,
    wrench_axes: Literal["auto", "world", "sensor"],
    stamps: Literal["header", "log"],
) -> tuple[np.ndarray, str]:
    """Forces ``f`` (n, 3) of ``wrench`` at stamps ``t_w`` [ns] in world axes, and a note of
    how they were rotated (``EvalOptions.wrench_axes``): as they are, through the
    ``tf_static`` chain to a world frame, or through it to the robot frame and then by the
    robot orientation of the latest odometry sample."""
    frame = wrench.frame_id
    if wrench_axes == "world" or (wrench_axes == "auto" and frame in tm.world_frames):
        return f, f"{tm.wrench} (frame {frame!r}, world axes)"
    static = {
        tr.child: (tr.parent, Rotation.from_quat(tr.rotation))
        for tr in bag.transforms(tm.tf_static)
    }
    found = static_chain(frame, set(tm.world_frames), static)
    if found is not None:
        return found[1].apply(f), f"{tm.wrench} (frame {frame!r} → {found[0]!r} by tf_static)"
    bag.require(
        tm.robot_odometry,
        ODOMETRY,
        "robot odometry (to rotate the wrench)",
        " (or pass wrench_axes='world' if the sensor axes are world-aligned)",
    )
    odo = bag.read([tm.robot_odometry])[tm.robot_odometry]
    if len(odo) == 0:
        raise BagError(f"robot odometry topic {tm.robot_odometry!r} is empty")
    child = odo.child_frame_ids[0] if odo.child_frame_ids else tm.base_frame
    found = static_chain(frame, {child}, static)
    if found is None:
        raise BagError(
            f"cannot express wrench frame {frame!r} in the robot frame {child!r}: "
            f"no {tm.tf_static} chain; pass wrench_axes='world' if the sensor axes "
            "are world-aligned"
        )
    t_o, fo = odo.by_time(stamps)
    i = np.clip(np.searchsorted(t_o, t_w, side="right") - 1, 0, t_o.size - 1)
    rot = Rotation.from_quat(fo["orientation"][i]) * found[1]
    return rot.apply(f), (
        f"{tm.wrench} (frame {frame!r} → {child!r} by tf_static, → world by {tm.robot_odometry})"
    )


def require_finite(topic: str, **arrays: np.ndarray) -> None:
    """Raise :class:`BagError` naming the topic if any sample of an array is not finite."""
    for name, a in arrays.items():
        if bad := int(np.sum(~np.isfinite(a).reshape(a.shape[0], -1).all(axis=1))):
            raise BagError(f"{topic}: {bad} samples with non-finite {name} in the window")
