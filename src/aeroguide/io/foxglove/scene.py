"""What the live view shows of one instant: a :class:`Frame`, its 3-D scene (Foxglove
``SceneUpdate``) and its scalar signals.

Scene, in the ``world`` frame (REP 103, z up), entity ids ``human``, ``drone``, ``cable``,
``gamma``, ``felt_force``, ``human_velocity``, ``goals``, ``trail``:

- the human as a body cylinder with the handle as a sphere, the drone as a flat box;
- the cable from handle to drone, coloured by its tension (viridis over 0 … ``t_ref``) when
  taut, grey and drawn sagging (a parabola as long as the rest length) when slack;
- arrows from the handle: the guidance force γ (vermillion), the felt force f_c (green), both at
  :data:`FORCE_SCALE`, and the human velocity v_H (purple) at :data:`SPEED_SCALE`;
- the goals and waypoints (the current one larger), and the human's trail.

Signals (JSON, :data:`SIGNAL_SCHEMA`): time, force error, felt and desired planar force,
tension, slack, human and robot speed, b_A, the estimator's velocity, the node state.

Examples
--------
>>> import numpy as np
>>> f = Frame(t=1.0, p_h=np.zeros(3), p_r=np.array([0.5, 0.0, 1.5]), v_h=np.array([0.1, 0, 0]),
...           f_c=np.array([2.0, 0.0, 5.0]), gamma=np.array([3.0, 0.0, 5.0]), tension=5.4,
...           goals=np.array([[10.0, 0.0, 0.0]]))
>>> from foxglove.messages import SceneUpdate
>>> data = SceneUpdate(entities=scene_entities(f, l_c=1.5)).encode()  # protobuf
>>> all(name in data for name in (b"human", b"drone", b"cable", b"gamma", b"world"))
True
>>> signals(f)["force_error"]
1.0
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["FORCE_SCALE", "SIGNAL_SCHEMA", "SPEED_SCALE", "Frame", "scene_entities", "signals"]

FORCE_SCALE = 0.2
"""Arrow length per newton [m/N]."""
SPEED_SCALE = 2.0
"""Arrow length per m/s [m per m/s]."""
FRAME_ID = "world"

_RGB = {  # Okabe–Ito, as the figures (aeroguide.plots.style)
    "human": (0.0, 0.447, 0.698),
    "drone": (0.902, 0.624, 0.0),
    "gamma": (0.835, 0.369, 0.0),
    "felt_force": (0.0, 0.62, 0.451),
    "human_velocity": (0.8, 0.475, 0.655),
    "goal": (0.1, 0.1, 0.1),
    "slack": (0.55, 0.55, 0.55),
}


@dataclass(frozen=True)
class Frame:
    """One instant of a run or of the live loop (SI units, world frame).

    Attributes
    ----------
    t : time [s]
    p_h, p_r : handle and drone positions [m], shape (3,)
    v_h : human velocity [m/s]
    f_c, gamma : cable force on the human and guidance force γ [N]
    tension : cable tension [N], 0 when slack
    goals : goals and waypoints in order [m], shape (k, 3)
    goal_index : the current goal (-1: unknown)
    trail : recent handle positions [m], shape (n, 3)
    v_r : drone velocity [m/s]
    b_a : admittance damping b_A [kg/s] (NaN: unknown)
    v_h_est : the velocity the law reads (the estimator's output) [m/s]; NaN: not available
    node_state : the node's state name ("" outside the node)
    """

    t: float
    p_h: np.ndarray
    p_r: np.ndarray
    v_h: np.ndarray
    f_c: np.ndarray
    gamma: np.ndarray
    tension: float
    goals: np.ndarray
    goal_index: int = 0
    trail: np.ndarray = field(default_factory=lambda: np.empty((0, 3)))
    v_r: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    b_a: float = float("nan")
    v_h_est: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    node_state: str = ""


SIGNAL_SCHEMA: dict[str, Any] = {
    "type": "object",
    "title": "aeroguide.Signals",
    "properties": {
        "t": {"type": "number", "description": "time [s]"},
        "force_error": {"type": "number", "description": "‖γ_xy − f_c,xy‖ [N]"},
        "felt_force": {"type": "number", "description": "‖f_c,xy‖ [N]"},
        "gamma_xy": {"type": "number", "description": "‖γ_xy‖ [N]"},
        "tension": {"type": "number", "description": "cable tension [N]"},
        "slack": {"type": "integer", "description": "1 when the cable is slack"},
        "human_speed": {"type": "number", "description": "‖v_H,xy‖ [m/s]"},
        "robot_speed": {"type": "number", "description": "‖v_R‖ [m/s]"},
        "b_a": {"type": "number", "description": "admittance damping b_A [kg/s]"},
        "v_h_est_x": {"type": "number", "description": "estimated v_H, x [m/s]"},
        "v_h_est_y": {"type": "number", "description": "estimated v_H, y [m/s]"},
        "goal_index": {"type": "integer", "description": "current goal"},
        "node_state": {"type": "string", "description": "node state"},
    },
}
"""JSON schema of :func:`signals` (the ``/aeroguide/signals`` channel)."""


def _num(x: float) -> float | None:
    """JSON-safe number: NaN and ±inf become ``None`` (null)."""
    x = float(x)
    return x if np.isfinite(x) else None


def signals(f: Frame) -> dict[str, Any]:
    """The scalar signals of a frame (:data:`SIGNAL_SCHEMA`)."""
    return {
        "t": float(f.t),
        "force_error": _num(np.hypot(*(f.gamma[:2] - f.f_c[:2]))),
        "felt_force": _num(np.hypot(*f.f_c[:2])),
        "gamma_xy": _num(np.hypot(*f.gamma[:2])),
        "tension": _num(f.tension),
        "slack": int(f.tension <= 0.0),
        "human_speed": _num(np.hypot(*f.v_h[:2])),
        "robot_speed": _num(np.linalg.norm(f.v_r)),
        "b_a": _num(f.b_a),
        "v_h_est_x": _num(f.v_h_est[0]),
        "v_h_est_y": _num(f.v_h_est[1]),
        "goal_index": int(f.goal_index),
        "node_state": f.node_state,
    }


def _quat_x_to(v: np.ndarray) -> tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, w) turning the x axis onto ``v`` (identity for v = 0)."""
    n = float(np.linalg.norm(v))
    if n < 1e-12:
        return 0.0, 0.0, 0.0, 1.0
    u = v / n
    c = float(u[0])  # cos of the angle between x and u
    axis = np.array([0.0, -u[2], u[1]])  # x × u
    s = float(np.linalg.norm(axis))
    if s < 1e-12:
        return (0.0, 0.0, 0.0, 1.0) if c > 0 else (0.0, 0.0, 1.0, 0.0)
    half = 0.5 * np.arctan2(s, c)
    a = axis / s * np.sin(half)
    return float(a[0]), float(a[1]), float(a[2]), float(np.cos(half))


def _tension_rgb(tension: float, t_ref: float) -> tuple[float, float, float]:
    from matplotlib import colormaps

    r, g, b, _ = colormaps["viridis"](min(1.0, max(0.0, tension / t_ref)))
    return float(r), float(g), float(b)


def _sag(p0: np.ndarray, p1: np.ndarray, length: float, n: int = 16) -> np.ndarray:
    """Points of a slack cable from ``p0`` to ``p1``: a parabola bowed away from the chord
    (downwards, or sideways for a vertical chord) whose arc is ``length`` [m] (depth found by
    bisection), kept above the ground."""
    chord = p1 - p0
    c = float(np.linalg.norm(chord))
    down = np.array([0.0, 0.0, -1.0])
    normal = down - (down @ chord) / max(c * c, 1e-12) * chord if c > 0 else down
    if np.linalg.norm(normal) < 1e-6:  # vertical chord: bow along x
        normal = np.array([1.0, 0.0, 0.0])
    normal = normal / np.linalg.norm(normal)
    s = np.linspace(0.0, 1.0, n)[:, None]
    bow = 4.0 * s * (1.0 - s)

    def curve(depth: float) -> np.ndarray:
        return p0 + s * chord + depth * bow * normal

    lo, hi = 0.0, max(length, 1e-9)
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        arc = np.sum(np.linalg.norm(np.diff(curve(mid), axis=0), axis=1))
        lo, hi = (mid, hi) if arc < length else (lo, mid)
    pts = curve(lo)
    pts[:, 2] = np.maximum(pts[:, 2], 0.0)  # not below the ground
    return pts


def scene_entities(f: Frame, l_c: float, t_ref: float = 10.0) -> list[Any]:
    """The ``SceneEntity`` list of a frame (``foxglove.messages``); ``l_c`` is the cable's rest
    length [m] (for the slack sag), ``t_ref`` the tension at the top of the colour map [N]."""
    from foxglove.messages import (
        ArrowPrimitive,
        Color,
        CubePrimitive,
        CylinderPrimitive,
        LinePrimitive,
        LinePrimitiveLineType,
        Point3,
        Pose,
        Quaternion,
        SceneEntity,
        SpherePrimitive,
        Timestamp,
        Vector3,
    )

    def color(rgb, a=1.0):
        return Color(r=rgb[0], g=rgb[1], b=rgb[2], a=a)

    def pose(p, q=(0.0, 0.0, 0.0, 1.0)):
        return Pose(position=Vector3(x=float(p[0]), y=float(p[1]), z=float(p[2])),
                    orientation=Quaternion(x=q[0], y=q[1], z=q[2], w=q[3]))  # fmt: skip

    def points(arr):
        return [Point3(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in arr]

    sec = int(np.floor(f.t))
    stamp = Timestamp(sec, round((f.t - sec) * 1e9) % 1_000_000_000)

    def entity(eid, **prims):
        return SceneEntity(timestamp=stamp, frame_id=FRAME_ID, id=eid, **prims)

    def arrow(eid, vec, scale):
        if not np.all(np.isfinite(vec)):  # unknown (e.g. γ in the plant): no arrow
            vec = np.zeros(3)
        n = float(np.linalg.norm(vec)) * scale
        head = min(0.15, 0.4 * n)
        return entity(eid, arrows=[ArrowPrimitive(
            pose=pose(f.p_h, _quat_x_to(vec)), shaft_length=max(0.0, n - head),
            shaft_diameter=0.03, head_length=head, head_diameter=0.08, color=color(_RGB[eid]),
        )])  # fmt: skip

    ph, pr = np.asarray(f.p_h, float), np.asarray(f.p_r, float)
    slack = f.tension <= 0.0
    cable_pts = _sag(ph, pr, l_c) if slack else np.array([ph, pr])
    cable_rgb = _RGB["slack"] if slack else _tension_rgb(f.tension, t_ref)
    body = ph + np.array([0.0, 0.3, -0.15])  # beside the handle, feet on the ground
    goals = np.asarray(f.goals, float).reshape(-1, 3)
    out = [
        entity("human", cylinders=[CylinderPrimitive(
            pose=pose([body[0], body[1], 0.85]), size=Vector3(x=0.35, y=0.35, z=1.7),
            bottom_scale=1.0, top_scale=0.8, color=color(_RGB["human"], 0.8))],
            spheres=[SpherePrimitive(pose=pose(ph), size=Vector3(x=0.12, y=0.12, z=0.12),
                                     color=color(_RGB["human"]))]),
        entity("drone", cubes=[CubePrimitive(
            pose=pose(pr), size=Vector3(x=0.5, y=0.5, z=0.12), color=color(_RGB["drone"]))]),
        entity("cable", lines=[LinePrimitive(
            type=LinePrimitiveLineType.LineStrip, pose=pose([0, 0, 0]), thickness=0.03,
            points=points(cable_pts), color=color(cable_rgb))]),
        arrow("gamma", np.asarray(f.gamma, float), FORCE_SCALE),
        arrow("felt_force", np.asarray(f.f_c, float), FORCE_SCALE),
        arrow("human_velocity", np.asarray(f.v_h, float), SPEED_SCALE),
        entity("goals", spheres=[SpherePrimitive(
            pose=pose(g), size=Vector3(x=d, y=d, z=d), color=color(_RGB["goal"], 0.7))
            for i, g in enumerate(goals) for d in [0.35 if i == f.goal_index else 0.18]]),
    ]  # fmt: skip
    if len(f.trail) >= 2:
        out.append(entity("trail", lines=[LinePrimitive(
            type=LinePrimitiveLineType.LineStrip, pose=pose([0, 0, 0]), thickness=0.02,
            points=points(f.trail), color=color(_RGB["human"], 0.6))]))  # fmt: skip
    return out
