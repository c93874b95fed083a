"""The paper's steady-state metrics from any ROS 2 bag with a wrench and a handle-pose topic.

:func:`evaluate_bag` computes :data:`METRICS` — :data:`aeroguide.analysis.metrics.METRIC_NAMES`
(the definitions of ``SimResult.metrics``) plus ``stop_and_go_cycles`` — over a time window:

- **Cable force** f_c (on the human) = −(wrench force), the sensor measuring the force of the
  cable on the robot. It is rotated into world axes: as is, if the wrench's frame is
  ``world_frame``/``odom_frame`` (or ``wrench_axes="world"``); else by the robot orientation
  (latest ``robot_odometry`` sample, assumed world-aligned parent frame) composed with the
  ``/tf_static`` chain from the wrench frame to the odometry child frame. Force metrics are
  means over the wrench samples in the window.
- **Desired force** γ: by default the ``guidance_force`` topic (WrenchStamped, world axes),
  held from each message to the next (a window may not start before the first one); the
  error is ``‖γ_xy − f_c,xy‖``. Real bags without it:
  ``gamma_max`` with ``direction`` gives a constant γ_xy = γ_max·d/‖d‖ (vector error);
  ``gamma_max`` alone takes γ along the *felt force's own direction* and gives the norm error
  ``|γ_max − ‖f_c,xy‖|``, a lower bound of the vector error (labelled so in ``sources``).
  Either option overrides the topic. Without any of them the force error is not computed
  (listed in ``BagMetrics.unavailable``); every other metric needs no desired force.
- **Slack**: a sample is slack if the tension ‖f‖ ≤ ``slack_tension`` (default 0.1 N, above
  a force sensor's noise; use 0 for a simulated bag, where slack tension is exactly 0).
- **Human speed** ‖v_H,xy‖: by default from the handle positions, by second-order central
  differences on the actual stamps (``numpy.gradient``; an offline estimate, so no delay),
  or, with ``speed_window > 0``, an offline Savitzky–Golay (order 2) derivative over that
  window on a uniform resampling at the median pose period (for noisy motion capture). With
  ``speed_topic`` a TwistStamped topic in world axes is read instead (e.g. the controller's
  estimate or ``/aeroguide/ground_truth/human_twist``). Means over the pose (or twist) samples
  in the window; ``stop_and_go_cycles`` uses
  :func:`aeroguide.analysis.metrics.stop_and_go_cycles` on them.

**Adaptation** (``BagMetrics.adaptation``): with an ``adaptation`` topic (given or default
name; :mod:`aeroguide.ros2.adaptation_topic`), what the adaptation of b_A did over the whole
bag: the final b̂_H, its sd and b_A, the time guiding on the fallback b_A, the tank's minimum;
a bag without it says so.

**Topics** are chosen by :func:`aeroguide.ros2.topic_choice.choose_topics`: a name given
in ``topics``, else the default name, else — for the wrench, the handle pose and the robot
odometry — the only topic of the role's type (``BagMetrics.topics`` says which and how); two
candidates raise :class:`~aeroguide.ros2.topic_choice.AmbiguousTopicError`, which lists
them. The odometry is read only to rotate a wrench from a sensor frame.

Time is the header stamps (``stamps="header"``, the measurement times) or the bag log times.
The window is ``[t_end − w, t_end]`` with ``t_end`` the last time both the wrench and the speed
series cover; by default ``w`` is the ``aeroguide.metrics_window`` a simulated bag records, else
half the common span. Bounds are compared in integer nanoseconds.

Examples
--------
>>> import tempfile, pathlib
>>> from aeroguide import Scenario, simulate
>>> from aeroguide.ros2.record import write_bag
>>> res = simulate(Scenario().with_updates({"sim.duration": 2.0, "sim.record_every": 10}))
>>> bag = write_bag(res, pathlib.Path(tempfile.mkdtemp()) / "run")
>>> m = evaluate_bag(bag, options=EvalOptions(slack_tension=0.0))
>>> m.window, m.n_samples, m["slack_fraction"], m["stop_and_go_cycles"]
((1.0, 2.0), {'force': 101, 'speed': 101}, 0.0, 0)
>>> abs(m["force_error_mean"] - res.metrics["force_error_mean"]) < 0.01
True
>>> evaluate_bag(bag, TopicMap(wrench="/ft"))
Traceback (most recent call last):
...
aeroguide.ros2.bag.BagError: no wrench topic '/ft' in the bag; it has:
  /aeroguide/controller/admittance_input (geometry_msgs/msg/WrenchStamped, 201 msgs)
...
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from aeroguide.analysis.metric_sums import finalise, sample_sums
from aeroguide.analysis.metrics import (
    GO_ABOVE,
    METRIC_NAMES,
    MIN_STOP_DURATION,
    STOP_BELOW,
    stop_and_go_cycles,
)
from aeroguide.params import NonNegative, Positive
from aeroguide.ros2.adaptation_topic import find_adaptation, read_adaptation, summary
from aeroguide.ros2.bag import Bag, BagError
from aeroguide.ros2.bag_signals import planar_speed, require_finite, world_force
from aeroguide.ros2.messages import NS_PER_S
from aeroguide.ros2.topic_choice import EVALUATE_ROLES, choose_topics
from aeroguide.ros2.topics import TWIST_STAMPED, TopicMap

METRICS = (*METRIC_NAMES, "stop_and_go_cycles")
"""Keys of :class:`BagMetrics`, the field names of ``aeroguide reproduce``."""
FORCE_ERROR_METRICS = ("force_error_mean", "force_error_std")
"""The metrics that need the desired force γ (absent from a bag without it)."""
NO_DESIRED_FORCE = (
    "no desired force γ: the bag has no guidance-force topic; give gamma_max with direction "
    "(a constant γ), or gamma_max alone (γ along the felt force's direction)"
)


class EvalOptions(BaseModel):
    """How :func:`evaluate_bag` reads a bag (see the module notes)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    gamma_max: Positive | None = Field(None, description="desired ‖γ_xy‖ [N] instead of the topic")
    direction: tuple[float, float] | None = Field(
        None, description="direction of a constant γ_xy in world axes (needs gamma_max)"
    )
    speed_topic: str | None = Field(None, description="TwistStamped topic for v_H")
    speed_window: NonNegative = Field(0.0, description="Savitzky–Golay window [s]; 0: central diff")
    slack_tension: NonNegative = Field(0.1, description="slack if tension ≤ this [N]")
    wrench_axes: Literal["auto", "world", "sensor"] = Field(
        "auto",
        description='"world": the wrench is in world axes; "sensor": rotate it by '
        'odometry and tf_static; "auto": world if its frame is world_frame or odom_frame',
    )
    stamps: Literal["header", "log"] = Field("header", description="header stamps or log times")
    stop_below: Positive = Field(STOP_BELOW, description="stopped below this speed [m/s]")
    go_above: Positive = Field(GO_ABOVE, description="walking again above this speed [m/s]")
    min_stop_duration: NonNegative = Field(MIN_STOP_DURATION, description="shortest stop [s]")

    @model_validator(mode="after")
    def _check(self) -> EvalOptions:
        if self.direction is not None:
            if self.gamma_max is None:
                raise ValueError("direction needs gamma_max (the desired planar force norm)")
            if not (all(map(math.isfinite, self.direction)) and math.hypot(*self.direction) > 0):
                raise ValueError(
                    f"direction must be a finite non-zero 2-vector, got {self.direction}"
                )
        if not self.stop_below < self.go_above:
            raise ValueError(
                f"stop_below = {self.stop_below} must be < go_above = {self.go_above} [m/s]"
            )
        return self


@dataclass(frozen=True)
class BagMetrics(Mapping[str, float]):
    """Metrics of a bag (a read-only mapping over :data:`METRICS`) and how they were made.

    Attributes
    ----------
    metrics : dict of str to float
    window : tuple of float
        Window [s] relative to ``origin_ns``, the first stamp of the series used.
    origin_ns : int
    n_samples : dict of str to int
        Force and speed samples in the window.
    sources : dict of str to str
        Topics and methods used for the force, the desired force and the speed.
    topics : dict of str to dict
        Per role read, ``{"topic": name or None, "chosen": how}``
        (:func:`aeroguide.ros2.topic_choice.choose_topics`).
    unavailable : dict of str to str
        Metrics of :data:`METRICS` not computed, and why (the force error without γ).
    adaptation : dict
        The adaptation of b_A over the whole bag, from its ``adaptation`` topic (given or
        default name, never chosen by type; :func:`aeroguide.ros2.adaptation_topic.summary`:
        final b̂_H, b_A, tank, time in fallback, tank minimum, ...), or
        ``{"available": False, "note": ...}`` for a bag without it.
    """

    metrics: dict[str, float]
    window: tuple[float, float]
    origin_ns: int
    n_samples: dict[str, int]
    sources: dict[str, str]
    topics: dict[str, dict[str, str | None]] = field(default_factory=dict)
    unavailable: dict[str, str] = field(default_factory=dict)
    adaptation: dict[str, object] = field(default_factory=dict)

    def __getitem__(self, key: str) -> float:
        return self.metrics[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self.metrics)

    def __len__(self) -> int:
        return len(self.metrics)

    def to_dict(self) -> dict[str, object]:
        """JSON-ready form: metrics plus window, sample counts and sources."""
        return {
            "metrics": dict(self.metrics),
            "window_s": list(self.window),
            "origin_ns": self.origin_ns,
            "n_samples": dict(self.n_samples),
            "sources": dict(self.sources),
            "topics": {k: dict(v) for k, v in self.topics.items()},
            "unavailable": dict(self.unavailable),
            "adaptation": dict(self.adaptation),
        }


def evaluate_bag(
    path: str | os.PathLike[str],
    topics: TopicMap | None = None,
    window: float | tuple[float, float] | None = None,
    options: EvalOptions | None = None,
) -> BagMetrics:
    """Compute :data:`METRICS` from a ROS 2 bag (directory or ``.mcap`` file).

    Parameters
    ----------
    path : path-like
    topics : TopicMap, optional
        Topic names (``wrench``, ``handle_pose`` needed; ``guidance_force``,
        ``robot_odometry``, ``tf_static`` used when present and needed). Roles left at
        their default name that the bag lacks are chosen by type (module notes).
    window : float or (float, float), optional
        Final window length [s], or ``(start, end)`` [s] relative to the first stamp of the
        series used. Default: the bag's ``aeroguide.metrics_window``, else half the span.
    options : EvalOptions, optional

    Returns
    -------
    BagMetrics

    Raises
    ------
    BagError
        A missing topic (the message lists the bag's topics), a topic of the wrong type, a
        wrench frame that cannot be rotated into world axes, non-finite samples or metrics
        (values so large that the metrics overflow), or an empty window;
        :class:`~aeroguide.ros2.topic_choice.AmbiguousTopicError` (a subclass) for several
        candidates of a role.
    """
    tm = TopicMap() if topics is None else topics
    opts = EvalOptions() if options is None else options
    # overflow of absurd values is reported below as a BagError, not as numpy warnings
    with Bag(path) as bag, np.errstate(over="ignore", invalid="ignore"):
        try:
            m = _evaluate(bag, tm, window, opts)
        except BagError:
            raise
        except ValueError as err:  # the series' own checks, e.g. a topic that mixes frames
            raise BagError(str(err)) from err
    if bad := [k for k, v in m.metrics.items() if not math.isfinite(v)]:  # found by fuzzing
        raise BagError(
            f"{', '.join(bad)} overflow to a non-finite number: the bag's forces or positions "
            "are too large to be in N and m"
        )
    return m


def _evaluate(
    bag: Bag, tm: TopicMap, window: float | tuple[float, float] | None, opts: EvalOptions
) -> BagMetrics:
    roles = dict(EVALUATE_ROLES)
    if opts.speed_topic:
        del roles["handle_pose"]
    if opts.gamma_max is not None:
        del roles["guidance_force"]
    tm, chosen = choose_topics(bag.info.topics, tm, roles, bag.info.counts)
    speed_topic = opts.speed_topic or tm.handle_pose
    if opts.speed_topic:
        bag.require(speed_topic, TWIST_STAMPED, "speed (twist)")
    use_gamma_topic = opts.gamma_max is None and chosen["guidance_force"].topic is not None
    wanted = [tm.wrench, speed_topic] + ([tm.guidance_force] if use_gamma_topic else [])
    data = bag.read(wanted)
    for name in wanted:
        if len(data[name]) == 0:
            raise BagError(f"topic {name!r} has no messages")

    wrench, sp = data[tm.wrench], data[speed_topic]
    t_w, fw = wrench.by_time(opts.stamps)
    t_s, fs = sp.by_time(opts.stamps)
    if opts.speed_topic:
        if sp.frame_id not in tm.world_frames:
            raise BagError(
                f"speed topic {speed_topic!r} is in frame {sp.frame_id!r}; world "
                f"axes ({sorted(tm.world_frames)}) are needed"
            )
        speed = np.hypot(fs["linear"][:, 0], fs["linear"][:, 1])
        speed_src = f"twist {speed_topic}"
    else:
        speed = planar_speed(t_s, fs["position"], opts.speed_window, speed_topic)
        speed_src = (
            f"central difference of {speed_topic}"
            if opts.speed_window == 0
            else f"Savitzky–Golay ({opts.speed_window} s, order 2) of {speed_topic}"
        )

    origin = int(min(t_w[0], t_s[0]))
    lo, hi = int(max(t_w[0], t_s[0])), int(min(t_w[-1], t_s[-1]))
    span_s = f"[{(lo - origin) / NS_PER_S:.9g}, {(hi - origin) / NS_PER_S:.9g}] s"
    if window is None and "aeroguide.metrics_window" in bag.info.custom_data:
        window = float(bag.info.custom_data["aeroguide.metrics_window"])
    if window is None:
        w0, w1 = lo + (hi - lo) // 2, hi
    elif isinstance(window, tuple | list):
        a, b = (float(x) for x in window)
        if not (math.isfinite(a) and math.isfinite(b) and b > a):
            raise BagError(f"window = {window}: need finite start < end [s]")
        w0, w1 = origin + round(a * NS_PER_S), origin + round(b * NS_PER_S)
    else:
        w = float(window)
        if not (math.isfinite(w) and w > 0):
            raise BagError(f"window = {window}: must be a finite length > 0 [s]")
        w0, w1 = hi - round(w * NS_PER_S), hi
        if w0 < lo:
            raise BagError(
                f"window = {w} s is longer than the span {span_s} that both "
                f"{tm.wrench!r} and {speed_topic!r} cover"
            )
    sel_w, sel_s = (t_w >= w0) & (t_w <= w1), (t_s >= w0) & (t_s <= w1)
    win = ((w0 - origin) / NS_PER_S, (w1 - origin) / NS_PER_S)
    if not sel_w.any() or not sel_s.any():
        raise BagError(
            f"empty window [{win[0]:.9g}, {win[1]:.9g}] s: {int(sel_w.sum())} "
            f"wrench and {int(sel_s.sum())} speed samples; both topics cover "
            f"{span_s} (relative to the first stamp)"
        )
    require_finite(tm.wrench, force=fw["force"][sel_w])
    require_finite(speed_topic, speed=speed[sel_s])

    f_world, force_src = world_force(
        bag, tm, wrench, t_w[sel_w], fw["force"][sel_w], opts.wrench_axes, opts.stamps
    )
    f_c = -f_world
    fxy = f_c[:, :2]
    if use_gamma_topic:
        g = data[tm.guidance_force]
        if g.frame_id not in tm.world_frames:
            raise BagError(
                f"guidance force {tm.guidance_force!r} is in frame {g.frame_id!r}; "
                f"world axes ({sorted(tm.world_frames)}) are needed"
            )
        t_g, fg = g.by_time(opts.stamps)
        i = np.searchsorted(t_g, t_w[sel_w], side="right") - 1
        if np.any(i < 0):
            raise BagError(
                f"the guidance force starts at {(t_g[0] - origin) / NS_PER_S:.9g} s,"
                f" after the window start {win[0]:.9g} s; choose a later window"
            )
        gxy = fg["force"][i, :2]
        require_finite(tm.guidance_force, force=gxy)
        err = np.hypot(*(gxy - fxy).T)
        desired_src = f"topic {tm.guidance_force} (held)"
    elif opts.direction is not None:
        d = np.asarray(opts.direction) / math.hypot(*opts.direction)
        err = np.hypot(*(opts.gamma_max * d - fxy).T)
        desired_src = (
            f"constant γ_xy = {opts.gamma_max} N along {tuple(float(x) for x in d.round(6))}"
        )
    elif opts.gamma_max is not None:
        err = np.abs(opts.gamma_max - np.hypot(*fxy.T))
        desired_src = (
            f"norm error against ‖γ_xy‖ = {opts.gamma_max} N along the felt force's own "
            "direction (the direction of γ is not known; a lower bound of the vector error)"
        )
    else:
        err = None
        desired_src = "none (no guidance-force topic, no gamma_max)"

    s_win = speed[sel_s]
    tension = np.linalg.norm(f_c, axis=1)
    # The metrics table's finalisation, on each stream's own samples (speed: odometry/pose;
    # forces: the wrench), so the counts of the two may differ.
    errs = {} if err is None else {"err": err}
    force_sums = sample_sums(force=np.hypot(*fxy.T), slack=tension <= opts.slack_tension, **errs)
    known = [m for m in METRIC_NAMES[2:] if err is not None or m not in FORCE_ERROR_METRICS]
    metrics = {
        **finalise(sample_sums(speed=s_win), METRIC_NAMES[:2]),
        **finalise(force_sums, known),
        "stop_and_go_cycles": stop_and_go_cycles(
            (t_s[sel_s] - origin) / NS_PER_S,
            s_win,
            opts.stop_below,
            opts.go_above,
            opts.min_stop_duration,
        ),
    }
    return BagMetrics(
        metrics,
        win,
        origin,
        {"force": int(sel_w.sum()), "speed": int(sel_s.sum())},
        {
            "force": force_src,
            "desired_force": desired_src,
            "speed": speed_src,
            "stamps": opts.stamps,
            "bag": str(bag.path),
        },
        {role: c.to_dict() for role, c in chosen.items()},
        {} if err is not None else dict.fromkeys(FORCE_ERROR_METRICS, NO_DESIRED_FORCE),
        _adaptation(bag, tm),
    )


def _adaptation(bag: Bag, tm: TopicMap) -> dict[str, object]:
    topic = find_adaptation(bag, tm)
    if topic is None:
        return {
            "topic": None,
            "available": False,
            "note": f"the bag has no adaptation topic {tm.adaptation!r} (a bag from before the "
            "topic, or a run without controller.adaptation)",
        }
    return summary(read_adaptation(bag, topic))
