"""Replay a bag's measurements through the guidance node: :func:`replay_bag`.

The bag's measurement topics — the ``wrench``, the ``handle_pose``, the ``robot_odometry``
and, with ``estimator.method="measured"``, the ``handle_velocity`` (``TwistStamped``, world
axes; given or default name, never chosen by type; its absence is an error) — are fed to
:class:`~aeroguide.runtime.GuidanceNode` as the node would have received them, and the
set-points it produces are returned (and written as a bag by :func:`write_setpoints`).
When the bag holds set-points too (bags written by aeroguide do), they are compared.

**Timing** (the contract of the realistic simulator, issue #9):

- node time ``t = (stamp_ns − start_ns) / 1e9``; ``start_ns`` is the bag's
  ``aeroguide.start_ns`` (custom data) if it has one, else its first log time — which is the
  ``start_ns`` of :func:`aeroguide.ros2.write_bag` (the ``t = 0`` samples are logged there);
- ``sim_clock=True`` (``--sim-clock``), for a bag of aeroguide's simulator: node time
  ``t = k · sim.dt`` (the bag's scenario), the simulator's own clock, with ``k`` the stamp's
  step — checked exact: every stamp must be ``k · sim.dt`` rounded to the nanosecond. The
  default time is that float rounded through integer nanoseconds, which differs from
  ``k · dt`` in the last bit at about one step in seven; so the replayed node then matches
  the simulated one to about 1e-16 m and 1e-13 kg/s, and with ``sim_clock`` bit for bit;
- ``node.start(0.0)``; a message is ingested with ``t`` = its header stamp at its bag *log
  time* (when it became available): before each step at ``t_k`` every message logged at
  ``≤ t_k`` is ingested, in log-time order, ties in stream order wrench, handle_pose,
  odometry, handle_velocity (then bag order);
- steps at the stamps of the bag's set-point topic when it has one, else every
  ``1 / config.rate_hz`` from ``t = 0`` to the last log time.

**Topics** are chosen as ``evaluate`` chooses them (:func:`aeroguide.ros2.topic_choice.
choose_topics`): a given name, else the default name, else the only topic of the role's type;
two candidates are an :class:`~aeroguide.ros2.topic_choice.AmbiguousTopicError`.

**Frames.** The wrench is put into world axes as ``aeroguide node`` does
(:class:`~aeroguide.ros2.frames.WrenchAxes`, ``/tf_static`` of the bag); where the attitude is
needed it is the orientation of the newest odometry *stamped* at or before the wrench (the
first odometry for earlier wrenches: offline, the whole bag is known). The odometry twist is
rotated from its child frame by its own orientation; an odometry without a valid orientation
is skipped and counted.

**Scenario and node settings.** The scenario (law, gains, goals) is the bag's
``aeroguide.scenario`` unless one is given; the node settings are the bag's
``aeroguide.node_config`` if it has one, else the defaults of
:class:`~aeroguide.runtime.NodeConfig` — with ``rate_hz`` set to the bag's set-point rate
(1 / median interval) when the set-points give the steps, so that the node's period (deadline
misses, integration sub-steps) matches the recorded loop; then ``node_set`` overrides.

Examples
--------
>>> import tempfile, pathlib
>>> from aeroguide import Scenario, simulate
>>> from aeroguide.ros2.record import write_bag
>>> res = simulate(Scenario().with_updates({"sim.duration": 0.5, "sim.record_every": 10}))
>>> bag = write_bag(res, pathlib.Path(tempfile.mkdtemp()) / "run")
>>> r = replay_bag(bag)
>>> r.steps, r.setpoints_compared, r.node_config.rate_hz
(51, 51, 100.0)
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from aeroguide.params import Scenario
from aeroguide.ros2.adaptation_topic import (
    adaptation_stream,
    compare_adaptation,
    find_adaptation,
    read_adaptation,
)
from aeroguide.ros2.bag import Bag, BagError, Stream, write_streams
from aeroguide.ros2.frames import MODES, WrenchAxes
from aeroguide.ros2.messages import NS_PER_S, seconds_to_ns
from aeroguide.ros2.series import TopicSeries
from aeroguide.ros2.topic_choice import AmbiguousTopicError, RoleSpec, choose_topics
from aeroguide.ros2.topics import (
    MULTI_DOF_TRAJECTORY,
    ODOMETRY,
    POSE_STAMPED,
    TWIST_STAMPED,
    WRENCH_STAMPED,
    TopicMap,
)
from aeroguide.runtime import GuidanceNode, NodeConfig, NodeState
from aeroguide.runtime.adaptation_state import N_FIELDS as N_AD_FIELDS

__all__ = [
    "HANDLE_VELOCITY_ROLE",
    "REPLAY_ROLES",
    "ReplayResult",
    "bag_scenario",
    "replay_bag",
    "write_setpoints",
]

REPLAY_ROLES: dict[str, RoleSpec] = {
    "wrench": RoleSpec(WRENCH_STAMPED, "wrench"),
    "handle_pose": RoleSpec(POSE_STAMPED, "handle pose"),
    "robot_odometry": RoleSpec(ODOMETRY, "robot odometry"),
    "setpoint": RoleSpec(MULTI_DOF_TRAJECTORY, "set-point", required=False),
}
"""The roles :func:`replay_bag` reads (the set-point: to step at and compare with)."""

HANDLE_VELOCITY_ROLE = RoleSpec(
    TWIST_STAMPED,
    "handle velocity",
    by_type=False,
    hint=" (estimator.method = 'measured' reads it)",
)
"""The role read in addition with ``estimator.method = "measured"``: the given or default
name only, never by type (a velocity estimate or a ground truth would silently become the
law's v_H)."""

_ORDER = ("wrench", "handle_pose", "odometry", "handle_velocity")
"""Stream order of messages logged at the same time (the contract)."""


@dataclass(frozen=True, eq=False)
class ReplayResult:
    """What :func:`replay_bag` produced.

    Attributes
    ----------
    t, stamp_ns : numpy.ndarray, shape (n,)
        Step times [s] (node clock) and their stamps [ns].
    p, v, a, u_a, gamma, v_h_estimate : numpy.ndarray, shape (n, 3)
        Set-points [m], [m/s], [m/s²], u_A and γ [N], the v_H read by the law [m/s]
        (as :class:`~aeroguide.runtime.node.Setpoint`; NaN position while IDLE without odometry).
    state : numpy.ndarray of int, shape (n,)
        :class:`~aeroguide.runtime.NodeState` codes.
    valid : numpy.ndarray of bool, shape (n,)
        Set-points the node would send (:attr:`Setpoint.valid`).
    setpoints_compared : int
        Steps where both the bag's set-point and the produced one are finite.
    setpoints_skipped : dict or None
        The bag's set-points not compared: ``before_first_setpoint`` (the node is IDLE until
        its first odometry: expected, no warning), ``replayed_idle`` (the node sent none after
        its first) and ``recorded_not_finite``; the last two are warned about.
    setpoint_max_abs_diff : dict or None
        Largest absolute component difference ``{"position": m, "velocity": m/s}``, and
        ``setpoint_max_abs_diff_at`` the node time [s] of each; ``None`` without set-points in
        the bag.
    b_a : numpy.ndarray, shape (n,)
        The planar b_A of each step [kg/s] (NaN without ``controller.adaptation``).
    adaptation_values : numpy.ndarray, shape (n, N_FIELDS), or None
        The adaptation's report of each step (columns :data:`aeroguide.runtime.
        adaptation_state.NAMES`); None when the node does not adapt.
    adaptation : dict
        The bag's adaptation topic against the replay (:mod:`aeroguide.ros2.adaptation_topic`):
        ``topic`` (None: the bag has none), ``recorded``, ``compared``, ``not_replayed``,
        ``max_abs_diff`` / ``max_abs_diff_at`` per numeric key, ``mismatched`` per key, or a
        ``note`` saying why nothing was compared. Headlines in :meth:`to_dict`:
        ``b_a_compared``, ``b_a_max_abs_diff`` [kg/s], ``b_h_estimate_max_abs_diff`` [kg/s].
    messages : dict
        Per stream: ``read``, ``accepted``, ``rejected`` by the node, and where they occur
        ``unresolved`` (wrench not in world axes), ``bad_attitude`` (odometry) and
        ``after_last_step`` (logged after the last step: never fed).
    """

    path: Path
    scenario: Scenario
    node_config: NodeConfig
    sources: dict[str, str]
    topics: dict[str, dict[str, str | None]]
    start_ns: int
    t: np.ndarray
    stamp_ns: np.ndarray
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    u_a: np.ndarray
    gamma: np.ndarray
    v_h_estimate: np.ndarray
    state: np.ndarray
    valid: np.ndarray
    messages: dict[str, dict[str, int]]
    diagnostics: dict[str, Any] = field(repr=False)
    setpoints_recorded: int = 0
    setpoints_compared: int = 0
    setpoints_skipped: dict[str, int] | None = None
    setpoint_max_abs_diff: dict[str, float] | None = None
    setpoint_max_abs_diff_at: dict[str, float] | None = None
    warnings: list[str] = field(default_factory=list)
    b_a: np.ndarray | None = None
    adaptation_values: np.ndarray | None = None
    adaptation: dict[str, Any] = field(default_factory=dict)

    @property
    def steps(self) -> int:
        """Number of node steps."""
        return int(self.t.shape[0])

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (no per-step arrays)."""
        states: dict[str, int] = {}
        for code, n in zip(*np.unique(self.state, return_counts=True), strict=True):
            states[str(NodeState(int(code)))] = int(n)
        return {
            "bag": str(self.path),
            "sources": dict(self.sources),
            "topics": {k: dict(v) for k, v in self.topics.items()},
            "start_ns": self.start_ns,
            "steps": self.steps,
            "setpoints_produced": int(self.valid.sum()),
            "setpoints_recorded": self.setpoints_recorded,
            "setpoints_compared": self.setpoints_compared,
            "setpoints_skipped": self.setpoints_skipped,
            "setpoint_max_abs_diff": self.setpoint_max_abs_diff,
            "setpoint_max_abs_diff_at": self.setpoint_max_abs_diff_at,
            "b_a_compared": self.adaptation.get("compared", 0),
            "b_a_max_abs_diff": self.adaptation.get("max_abs_diff", {}).get("b_a"),
            "b_h_estimate_max_abs_diff": self.adaptation.get("max_abs_diff", {}).get(
                "b_h_estimate"
            ),
            "adaptation": self.adaptation,
            "states": states,
            "messages": {k: dict(v) for k, v in self.messages.items()},
            "node_config": self.node_config.model_dump(mode="json"),
            "diagnostics": self.diagnostics,
            "warnings": list(self.warnings),
        }


def _choose(bag: Bag, tm: TopicMap, measured: bool) -> tuple[TopicMap, dict[str, Any]]:
    roles = {**REPLAY_ROLES, "handle_velocity": HANDLE_VELOCITY_ROLE} if measured else REPLAY_ROLES
    tm, chosen = choose_topics(bag.info.topics, tm, roles, bag.info.counts)
    if measured and chosen["handle_velocity"].topic is None:
        twists = sorted(t for t, m in bag.info.topics.items() if m == TWIST_STAMPED)
        raise BagError(
            f"estimator.method = 'measured' reads the handle velocity, and the bag has no "
            f"{TWIST_STAMPED} topic {tm.handle_velocity!r}; name one with --topics "
            f"handle_velocity=NAME (the bag's {TWIST_STAMPED} topics: "
            f"{', '.join(twists) or 'none'}), or replay with another estimator "
            "(--node-set estimator.method=...)"
        )
    how = chosen["setpoint"].how
    if chosen["setpoint"].topic is None and "candidates" in how:
        cands = sorted(t for t, m in bag.info.topics.items() if m == MULTI_DOF_TRAJECTORY)
        raise AmbiguousTopicError("setpoint", REPLAY_ROLES["setpoint"], cands)
    return tm, chosen


def _start_ns(bag: Bag) -> tuple[int, str]:
    raw = bag.info.custom_data.get("aeroguide.start_ns")
    if raw is not None:
        try:
            return int(raw), "bag custom data aeroguide.start_ns"
        except ValueError:
            raise BagError(f"aeroguide.start_ns = {raw!r} in the bag: not an integer") from None
    return int(bag.info.start_ns), "the bag's first log time"


def _scenario(bag: Bag, scenario: Scenario | None) -> tuple[Scenario, str]:
    if scenario is not None:
        return scenario, "given"
    raw = bag.info.custom_data.get("aeroguide.scenario")
    if raw is None:
        raise BagError(
            f"bag {str(bag.path)!r} holds no aeroguide.scenario (it was not written by "
            "aeroguide); give the scenario (goals, gains) with --scenario FILE"
        )
    try:
        return Scenario.model_validate_json(raw), "bag (aeroguide.scenario)"
    except ValueError as exc:
        raise BagError(f"the bag's aeroguide.scenario is not a valid scenario: {exc}") from None


def bag_scenario(path: str | os.PathLike[str]) -> Scenario:
    """The scenario a bag of aeroguide holds (``aeroguide.scenario``); :class:`BagError`
    for a bag without one."""
    with Bag(path) as bag:
        return _scenario(bag, None)[0]


def _node_config(
    bag: Bag, setpoints: TopicSeries | None, node_set: Mapping[str, Any]
) -> tuple[NodeConfig, str]:
    raw = bag.info.custom_data.get("aeroguide.node_config")
    if raw is not None:
        try:
            base, source = NodeConfig.model_validate_json(raw), "bag (aeroguide.node_config)"
        except ValueError as exc:
            raise BagError(f"the bag's aeroguide.node_config is not valid: {exc}") from None
    else:
        base, source = NodeConfig(), "defaults"
        if setpoints is not None and len(setpoints) > 1 and "rate_hz" not in node_set:
            period_ns = float(np.median(np.diff(np.sort(setpoints.stamp_ns))))
            if period_ns > 0:
                base = base.with_updates({"rate_hz": NS_PER_S / period_ns})
                source += f", rate_hz = {base.rate_hz:g} Hz from the bag's set-points"
    if node_set:
        source += " with overrides"
    return base.with_updates(dict(node_set)), source


def _rotated_odometry(odo: TopicSeries) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Odometry velocity in world axes, the unit orientations, and which rows are usable
    (an orientation that is finite and non-zero, as :func:`~aeroguide.ros2.frames.
    unit_quaternion`)."""
    q = odo["orientation"]
    norm = np.linalg.norm(q, axis=1)
    ok = np.isfinite(norm) & (norm > 0.0)
    q_unit = np.full(q.shape, np.nan)
    q_unit[ok] = q[ok] / norm[ok, None]
    v = np.full((len(odo), 3), np.nan)
    if ok.any():
        v[ok] = Rotation.from_quat(q_unit[ok]).apply(odo["linear"][ok])
    return v, q_unit, ok


def _world_wrench(
    bag: Bag, tm: TopicMap, w: TopicSeries, odo: TopicSeries, q: np.ndarray, ok: np.ndarray,
    mode: str,
) -> tuple[np.ndarray, str]:  # fmt: skip
    """The wrench forces in world axes (rows NaN where unresolved) and how."""
    axes = WrenchAxes(mode, tm.world_frames, tm.base_frame)  # type: ignore[arg-type]
    for tr in bag.transforms(tm.tf_static):
        axes.add_static(tr.parent, tr.child, tr.rotation)
    if odo.child_frame_ids:
        axes.set_body_frame(odo.child_frame_ids[0])
    frame = w.frame_id
    f = w["force"]
    found = axes._resolve(frame)  # the rule of WrenchAxes.to_world, applied to all rows
    if found is None:
        return np.full(f.shape, np.nan), f"{frame}: unresolved (no tf_static chain)"
    needs_attitude, q_static, note = found
    out = f if q_static is None else Rotation.from_quat(q_static).apply(f)
    if needs_attitude:
        if not ok.any():
            return np.full(f.shape, np.nan), f"{frame}: unresolved (no odometry attitude)"
        t_o, q_ok = odo.stamp_ns[ok], q[ok]
        j = np.clip(np.searchsorted(t_o, w.stamp_ns, side="right") - 1, 0, t_o.shape[0] - 1)
        out = Rotation.from_quat(q_ok[j]).apply(out)
    return np.asarray(out, dtype=float).reshape(f.shape), note


def replay_bag(
    path: str | os.PathLike[str],
    *,
    topics: TopicMap | None = None,
    scenario: Scenario | None = None,
    node_set: Mapping[str, Any] | None = None,
    wrench_axes: str = "auto",
    handle_velocity_topic: str | None = None,
    sim_clock: bool = False,
) -> ReplayResult:
    """Feed a bag's measurements through :class:`~aeroguide.runtime.GuidanceNode` (module notes).

    Parameters
    ----------
    path : path-like
        Bag directory or ``.mcap`` file.
    topics : TopicMap, optional
        Topic names (roles of :data:`REPLAY_ROLES`, and ``handle_velocity`` with
        ``estimator.method="measured"``; the others by default name or type).
    scenario : Scenario, optional
        Law, gains and goals; default the bag's ``aeroguide.scenario``.
    node_set : mapping of str to object, optional
        Dotted-path overrides of the node settings, e.g. ``{"limits.max_speed": 1.0}``.
    wrench_axes : {"auto", "world", "body", "sensor"}
        As ``aeroguide node --wrench-axes`` (:class:`~aeroguide.ros2.frames.WrenchAxes`).
    handle_velocity_topic : str, optional
        Same as ``topics.handle_velocity`` (kept for ``--handle-velocity-topic``): the
        ``TwistStamped`` topic (world axes) fed to ``on_handle_velocity``; only read, and
        only allowed, with ``estimator.method="measured"``, which reads the ``handle_velocity``
        role (default name ``/aeroguide/human/handle_velocity``, written by
        :func:`~aeroguide.ros2.record.write_bag` for such runs).
    sim_clock : bool
        Node times on the simulator's clock (module notes): ``t = k · sim.dt`` of the bag's
        ``aeroguide.scenario``, for a bag of aeroguide's simulator whose every stamp is on
        that grid; the replay is then bit for bit the simulated node.

    Returns
    -------
    ReplayResult

    Raises
    ------
    BagError
        No such bag, not a bag, a missing or empty topic, no scenario,
        ``handle_velocity_topic`` without ``estimator.method="measured"``, that estimator
        without a handle-velocity topic, a topic mixing frames, ``sim_clock`` on a bag
        without a scenario or with a stamp off its grid;
        :class:`~aeroguide.ros2.topic_choice.AmbiguousTopicError` for two candidates.
    pydantic.ValidationError
        Invalid ``node_set``.
    """
    if wrench_axes not in MODES:
        raise BagError(f"wrench_axes = {wrench_axes!r}: must be one of {', '.join(MODES)}")
    node_set = dict(node_set or {})
    tm = TopicMap() if topics is None else topics
    if handle_velocity_topic is not None:
        try:  # the name rules of TopicMap
            tm = TopicMap.model_validate(
                {**tm.model_dump(), "handle_velocity": handle_velocity_topic}
            )
        except ValueError:
            raise BagError(
                f"handle velocity topic {handle_velocity_topic!r}: must be an absolute ROS 2 "
                "name like '/a/b', distinct from the other topics"
            ) from None
    with Bag(path) as bag:
        measured = _node_config(bag, None, node_set)[0].estimator.method == "measured"
        if handle_velocity_topic is not None and not measured:
            raise BagError(
                f"a handle-velocity topic ({handle_velocity_topic!r}) is read only with "
                "estimator.method = 'measured' (the law's v_H is then that topic)"
            )
        tm, chosen = _choose(bag, tm, measured)
        names = {"wrench": tm.wrench, "handle_pose": tm.handle_pose, "odometry": tm.robot_odometry}
        if chosen["setpoint"].topic is not None:
            names["setpoint"] = tm.setpoint
        if measured:
            names["handle_velocity"] = tm.handle_velocity
        data = bag.read(list(names.values()))
        series = {k: data[t] for k, t in names.items()}
        for k in ("wrench", "handle_pose", "odometry"):
            if len(series[k]) == 0:
                raise BagError(f"topic {names[k]!r} ({k}) has no messages")
        sp_in = series.get("setpoint")
        if sp_in is not None and len(sp_in) == 0:
            sp_in = None
        scen, scen_src = _scenario(bag, scenario)
        config, cfg_src = _node_config(bag, sp_in, node_set)
        start_ns, start_src = _start_ns(bag)
        v_odo, q_odo, ok_odo = _rotated_odometry(series["odometry"])
        try:
            f_world, frame_note = _world_wrench(
                bag, tm, series["wrench"], series["odometry"], q_odo, ok_odo, wrench_axes
            )
        except ValueError as exc:  # a topic that mixes frames
            raise BagError(str(exc)) from None
        ad_topic = find_adaptation(bag, tm)
        ad_in = None if ad_topic is None else read_adaptation(bag, ad_topic)
        if "handle_velocity" in series:
            hv = series["handle_velocity"]
            if len(hv) and hv.frame_id not in tm.world_frames:
                raise BagError(
                    f"handle velocity {tm.handle_velocity!r} is in frame {hv.frame_id!r};"
                    f" world axes ({sorted(tm.world_frames)}) are needed"
                )
        clock, clock_src = _clock(bag, start_ns, sim_clock)
    node = GuidanceNode(scen, config)
    result = _run(
        node, series, f_world, v_odo, ok_odo, sp_in, start_ns, Path(path), scen, config,
        {"scenario": scen_src, "node_config": cfg_src, "start": start_src, "wrench": frame_note,
         "clock": clock_src},
        {role: c.to_dict() for role, c in chosen.items()}, clock,
    )  # fmt: skip
    return _with_adaptation(result, ad_in, tm.adaptation)


def _clock(bag: Bag, start_ns: int, sim_clock: bool) -> tuple[Any, str]:
    """The node time [s] of stamps [ns] ``clock(ns, what)``, and how: ``(stamp − start_ns) /
    1e9``, or with ``sim_clock`` the simulator's ``k · sim.dt`` (checked: every stamp must
    be on that grid)."""
    if not sim_clock:
        return (lambda ns, what: (ns - start_ns) / NS_PER_S), "(stamp − start_ns) / 1e9"
    if "aeroguide.scenario" not in bag.info.custom_data:
        raise BagError(
            "--sim-clock needs a bag of aeroguide's simulator: this one holds no "
            "aeroguide.scenario (its sim.dt is the clock)"
        )
    dt = _scenario(bag, None)[0].sim.dt

    def simulator(ns: np.ndarray, what: str) -> np.ndarray:
        t = np.rint((ns - start_ns) / (dt * NS_PER_S)) * dt
        off = seconds_to_ns(t, start_ns) != ns
        if off.any():
            raise BagError(
                f"--sim-clock: {int(off.sum())} {what} stamp(s) are not on the simulator's "
                f"grid k · sim.dt = k · {dt!r} s (the first: {int(ns[off][0])} ns); replay "
                "without --sim-clock"
            )
        return t

    return simulator, f"k · sim.dt = k · {dt!r} s (the simulator's clock; --sim-clock)"


def _with_adaptation(result: ReplayResult, ad_in: Any, topic: str) -> ReplayResult:
    """``result`` with the comparison of the bag's adaptation reports ``ad_in`` (or None)."""
    info: dict[str, Any] = {"topic": None if ad_in is None else ad_in.topic}
    info["method"] = result.scenario.controller.adaptation
    if ad_in is None:
        info["recorded"] = 0
        info["note"] = (
            f"the bag has no adaptation topic {topic!r} (a bag from before the topic, or a "
            "run without controller.adaptation): b_A not compared"
        )
    elif result.adaptation_values is None:
        info["recorded"] = len(ad_in)
        info["note"] = "the replayed node does not adapt (controller.adaptation = none)"
        result.warnings.append(
            f"the bag's {len(ad_in)} adaptation reports were not compared: {info['note']}"
        )
    else:
        info["recorded"] = len(ad_in)
        info["recorded_method"] = list(ad_in.methods)
        info |= compare_adaptation(ad_in, result.stamp_ns, result.t, result.adaptation_values)
    return replace(result, adaptation=info)


def _run(
    node: GuidanceNode, series: dict[str, TopicSeries], f_world: np.ndarray, v_odo: np.ndarray,
    ok_odo: np.ndarray, sp_in: TopicSeries | None, start_ns: int, path: Path, scen: Scenario,
    config: NodeConfig, sources: dict[str, str], topics: dict[str, Any], clock: Any,
) -> ReplayResult:  # fmt: skip
    streams = [k for k in _ORDER if k in series]
    log = np.concatenate([series[k].log_ns for k in streams])
    sid = np.concatenate([np.full(len(series[k]), _ORDER.index(k)) for k in streams])
    idx = np.concatenate([np.arange(len(series[k])) for k in streams])
    order = np.lexsort((idx, sid, log))
    log, sid, idx = log[order], sid[order], idx[order]
    stamps = {k: clock(series[k].stamp_ns, k) for k in streams}
    if sp_in is not None:
        step_ns = np.sort(sp_in.stamp_ns)
    else:
        n = int((int(log[-1]) - start_ns) / NS_PER_S * config.rate_hz) + 1
        step_ns = start_ns + np.round(np.arange(n) * (NS_PER_S / config.rate_hz)).astype(np.int64)
    t_steps = clock(step_ns, "step")
    n_steps = t_steps.shape[0]
    out = {k: np.full((n_steps, 3), np.nan) for k in ("p", "v", "a", "u_a", "gamma", "vh")}
    b_a = np.full(n_steps, np.nan)
    adapting = scen.controller.adaptation != "none"
    ad_values = np.full((n_steps, N_AD_FIELDS), np.nan) if adapting else None
    state = np.zeros(n_steps, dtype=np.int64)
    valid = np.zeros(n_steps, dtype=bool)
    counts = {k: {"read": len(series[k]), "accepted": 0, "rejected": 0} for k in streams}
    counts["wrench"]["unresolved"] = int((~np.isfinite(f_world).all(axis=1)).sum())
    counts["odometry"]["bad_attitude"] = int((~ok_odo).sum())
    counts.setdefault("handle_velocity", {"read": 0, "accepted": 0, "rejected": 0})
    w_res = np.isfinite(f_world).all(axis=1)
    p_h = series["handle_pose"]["position"]
    p_o = series["odometry"]["position"]
    hv = series["handle_velocity"]["linear"] if "handle_velocity" in series else None
    node.start(0.0)
    j, n_msg = 0, log.shape[0]
    log_s = (log - start_ns) / NS_PER_S
    w, hp, od, hvel = (_ORDER.index(k) for k in _ORDER)
    for k in range(n_steps):
        limit = step_ns[k]
        while j < n_msg and log[j] <= limit:
            s, i, now = int(sid[j]), int(idx[j]), float(log_s[j])
            j += 1
            if s == w:
                if not w_res[i]:
                    continue
                ok = node.on_wrench(stamps["wrench"][i], f_world[i], now)
                name = "wrench"
            elif s == hp:
                ok = node.on_handle_pose(stamps["handle_pose"][i], p_h[i], now)
                name = "handle_pose"
            elif s == od:
                if not ok_odo[i]:
                    continue
                ok = node.on_odometry(stamps["odometry"][i], p_o[i], v_odo[i], now)
                name = "odometry"
            else:
                assert s == hvel and hv is not None
                ok = node.on_handle_velocity(stamps["handle_velocity"][i], hv[i], now)
                name = "handle_velocity"
            counts[name]["accepted" if ok else "rejected"] += 1
        sp = node.step(t_steps[k], float(t_steps[k]))
        for key, val in (("p", sp.p), ("v", sp.v), ("a", sp.a), ("u_a", sp.u_a),
                         ("gamma", sp.gamma), ("vh", sp.v_h_estimate)):  # fmt: skip
            out[key][k] = val
        state[k], valid[k], b_a[k] = int(sp.state), sp.valid, sp.b_a
        if ad_values is not None:
            ad_values[k] = node.adaptation_values()
    for jj in range(j, n_msg):  # logged after the last step: they never reach the node
        name = _ORDER[int(sid[jj])]
        counts[name]["after_last_step"] = counts[name].get("after_last_step", 0) + 1
    result = {
        "path": path, "scenario": scen, "node_config": config, "sources": sources,
        "topics": topics, "start_ns": int(start_ns), "t": t_steps, "stamp_ns": step_ns,
        "p": out["p"], "v": out["v"], "a": out["a"], "u_a": out["u_a"], "gamma": out["gamma"],
        "v_h_estimate": out["vh"], "state": state, "valid": valid, "messages": counts,
        "diagnostics": node.diagnostics.to_dict(), "b_a": b_a, "adaptation_values": ad_values,
    }  # fmt: skip
    if sp_in is not None:
        result.update(_compare(sp_in, out["p"], out["v"], valid, t_steps))
    return ReplayResult(**result)


def _compare(
    sp_in: TopicSeries, p: np.ndarray, v: np.ndarray, valid: np.ndarray, t: np.ndarray
) -> dict[str, Any]:
    """Compare the recorded set-points (in stamp order, one per step) with the produced."""
    order = np.argsort(sp_in.stamp_ns, kind="stable")
    p_rec, v_rec = sp_in["position"][order], sp_in["linear"][order]
    finite = np.isfinite(p_rec).all(axis=1) & np.isfinite(v_rec).all(axis=1)
    both = valid & finite
    n = int(both.sum())
    # The node is IDLE until its first odometry (a start-up tick or two): expected, counted,
    # not warned about. A gap after the node first sent a set-point is worth a warning.
    first = int(np.argmax(valid)) if valid.any() else len(valid)
    skipped = {
        "before_first_setpoint": int((~valid[:first]).sum()),
        "replayed_idle": int((~valid[first:]).sum()),
        "recorded_not_finite": int((valid & ~finite).sum()),
    }
    warnings = []
    if skipped["replayed_idle"] or skipped["recorded_not_finite"]:
        warnings.append(
            f"{skipped['replayed_idle']} set-point(s) after the replayed node's first were not "
            f"sent by it and {skipped['recorded_not_finite']} recorded one(s) are not finite: "
            "those were not compared"
        )
    if n == 0:
        return {
            "setpoints_recorded": len(sp_in),
            "setpoints_compared": 0,
            "setpoints_skipped": skipped,
            "warnings": warnings,
        }
    diff, at = {}, {}
    for name, a, b in (("position", p, p_rec), ("velocity", v, v_rec)):
        d = np.where(both[:, None], np.abs(a - b), -np.inf).max(axis=1)
        k = int(np.argmax(d))
        diff[name], at[name] = float(d[k]), float(t[k])
    return {
        "setpoints_recorded": len(sp_in),
        "setpoints_compared": n,
        "setpoints_skipped": skipped,
        "setpoint_max_abs_diff": diff,
        "setpoint_max_abs_diff_at": at,
        "warnings": warnings,
    }


def write_setpoints(
    result: ReplayResult,
    path: str | os.PathLike[str],
    topics: TopicMap | None = None,
    *,
    overwrite: bool = False,
) -> Path:
    """Write the produced set-points as a bag, as ``aeroguide node`` publishes them.

    ``setpoint`` (``MultiDOFJointTrajectory`` in ``odom_frame``, joint ``base_frame``: p, v,
    a) for every valid set-point; ``guidance_force`` (γ) and ``admittance_input`` (u_A) in
    ``world_frame`` at every step; ``velocity_estimate`` where finite; with
    ``controller.adaptation``, ``adaptation`` (the adaptation's report) at every step. Stamped
    and logged at
    the step stamps. ``custom_data``: ``aeroguide.scenario``, ``aeroguide.node_config``,
    ``aeroguide.start_ns`` and ``aeroguide.replay_of`` (the source bag). Atomic and
    refusing as :func:`aeroguide.ros2.bag.write_streams`.
    """
    import aeroguide
    from aeroguide.ros2.topics import ROLE_TYPES

    tm = TopicMap() if topics is None else topics
    ok = result.valid
    fin = np.isfinite(result.v_h_estimate).all(axis=1)

    def stream(role: str, rows: np.ndarray, frame: str, child: str | None = None, **f):
        s = TopicSeries.build(
            ROLE_TYPES[role], result.stamp_ns[rows], frame, child,
            **{k: v[rows] for k, v in f.items()},
        )  # fmt: skip
        return Stream.of_series(getattr(tm, role), s)

    streams: list[Stream] = [
        stream(
            "setpoint",
            ok,
            tm.odom_frame,
            tm.base_frame,
            position=result.p,
            linear=result.v,
            linear_acceleration=result.a,
        ),
        stream("guidance_force", np.ones_like(ok), tm.world_frame, force=result.gamma),
        stream("admittance_input", np.ones_like(ok), tm.world_frame, force=result.u_a),
        stream("velocity_estimate", fin, tm.world_frame, linear=result.v_h_estimate),
    ]
    if result.adaptation_values is not None:
        states = [str(NodeState(int(c))) for c in result.state]
        streams.append(adaptation_stream(
            tm.adaptation, result.stamp_ns, result.stamp_ns,
            result.scenario.controller.adaptation, states, result.adaptation_values,
        ))  # fmt: skip
    custom = {
        "aeroguide.version": aeroguide.__version__,
        "aeroguide.scenario": result.scenario.model_dump_json(),
        "aeroguide.node_config": result.node_config.model_dump_json(),
        "aeroguide.start_ns": str(result.start_ns),
        "aeroguide.replay_of": str(result.path),
    }
    return write_streams(path, streams, custom_data=custom, overwrite=overwrite)
