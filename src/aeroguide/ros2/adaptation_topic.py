"""The adaptation of b_A on a ROS 2 topic (``diagnostic_msgs/msg/DiagnosticArray``).

Role ``adaptation`` of :class:`~aeroguide.ros2.topics.TopicMap`, default topic
``/aeroguide/controller/adaptation``, published only with ``controller.adaptation`` ``"rls"``
or ``"kalman"`` (:mod:`aeroguide.runtime.adaptation`): one message per node step, stamped at
the step's time — by ``aeroguide node`` at its rate (100 Hz by default, with the set-point,
after it is sent), in the bags of ``simulate --realistic --bag`` and ``reproduce --bag`` at
every control tick, and by ``replay --out``. A standard message, so every ROS 2 tool shows it
(``ros2 topic echo``, rqt's runtime monitor, Foxglove) without a package of ours. Each message
holds one ``DiagnosticStatus``:

- ``name`` ``"aeroguide: adaptation"`` (:data:`STATUS_NAME`; readers pick the status by its
  name, so the topic may also be merged into ``/diagnostics``), ``hardware_id``
  ``"aeroguide"``;
- ``level`` OK (0) while the estimate is trusted and b_A is adapted, WARN (1) while the
  schedule falls back to the fixed ``fallback_b_a``; ``message`` says which;
- ``values``, key → text:

================= ====== =============================================================
key               unit   value
================= ====== =============================================================
``method``        —      ``controller.adaptation``: ``rls`` or ``kalman``
``node_state``    —      ``idle``, ``guiding``, ``degraded`` or ``stopped``
``b_h_estimate``  kg/s   estimate of the human damping b̂_H
``b_h_sd``        kg/s   its standard deviation, ``sqrt(P · max(1, NIS))`` (confidence)
``b_a``           kg/s   planar b_A in use at this set-point (admittance and Γ_H)
``tank``          J      energy in the passivity tank
``trusted``       —      ``true``: b_A follows the estimate; ``false``: fallback b_A
``gate_open``     —      ``true`` while the estimator's gate is open (taut cable, warm
                         v_H, enough speed)
``updates``       1      gated estimator updates since the node started
``resets``        1      estimator resets on (re-)engagement
``guarded_steps`` 1      steps at which the tank limited a change of b_A
================= ====== =============================================================

The numeric keys are :data:`aeroguide.runtime.adaptation_state.FIELDS`, copied by the one
function the node and the realistic simulator share. Floats are written as Python's ``repr``,
the shortest text that reads back as the same double: a reader gets the node's numbers bit for
bit (``aeroguide replay`` compares them with ``==``-exact differences).

Examples
--------
>>> from aeroguide.ros2.messages import deserialize, serialize
>>> row = [40.25, 1.5, 60.0, 1.0, 1.0, 1.0, 120.0, 1.0, 0.0]
>>> m = adaptation_message(10_000_000, "rls", "guiding", row)
>>> st = m.status[0]
>>> st.name, st.level, [(kv.key, kv.value) for kv in st.values][:4]
('aeroguide: adaptation', 0, [('method', 'rls'), ('node_state', 'guiding'), \
('b_h_estimate', '40.25'), ('b_h_sd', '1.5')])
>>> back = deserialize(serialize(m), DIAGNOSTIC_ARRAY)
>>> parse_status(back.status[0])[2] == row
True
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from aeroguide.ros2.bag import Bag, BagError, Stream
from aeroguide.ros2.messages import NS_PER_S, diagnostic_array, time_ns
from aeroguide.ros2.topics import DIAGNOSTIC_ARRAY, TopicMap
from aeroguide.runtime.adaptation_state import COUNTERS, FIELDS, FLAGS, N_FIELDS, NAMES

__all__ = [
    "DIAGNOSTIC_ARRAY",
    "STATUS_NAME",
    "AdaptationSeries",
    "adaptation_message",
    "adaptation_sample",
    "adaptation_stream",
    "compare_adaptation",
    "find_adaptation",
    "parse_status",
    "read_adaptation",
    "summary",
]

STATUS_NAME = "aeroguide: adaptation"
"""``name`` of the ``DiagnosticStatus`` that carries the adaptation."""
HARDWARE_ID = "aeroguide"
OK, WARN = 0, 1
_MESSAGES = {True: "adapted b_A (estimate trusted)", False: "fallback b_A (estimate not trusted)"}
_UNITS = {name: unit for name, unit, _ in FIELDS}


def _text(name: str, x: float) -> str:
    if name in FLAGS:
        return "true" if x == 1.0 else "false"
    if name in COUNTERS and math.isfinite(x):
        return str(int(x))
    return repr(float(x))


def _status(method: str, state: str, row: Sequence[float]) -> tuple[Any, ...]:
    """``(level, message, name, hardware_id, values)`` of one report."""
    trusted = float(row[NAMES.index("trusted")]) == 1.0
    pairs = [("method", method), ("node_state", state)]
    pairs += [(name, _text(name, float(x))) for name, x in zip(NAMES, row, strict=True)]
    return OK if trusted else WARN, STATUS_NAME, _MESSAGES[trusted], HARDWARE_ID, pairs


def adaptation_message(stamp_ns: int, method: str, state: str, row: Sequence[float]) -> Any:
    """The typestore ``DiagnosticArray`` (bags) of one report: ``method``
    (``controller.adaptation``), the node ``state`` name and ``row``, the values of
    :data:`~aeroguide.runtime.adaptation_state.FIELDS` (``GuidanceNode.adaptation_values``)."""
    return diagnostic_array(int(stamp_ns), "", *_status(method, state, row))


def adaptation_sample(stamp_ns: int, method: str, state: str, row: Sequence[float]) -> Any:
    """The same report as a Cyclone DDS sample (``aeroguide node``; needs ``cyclonedds``)."""
    from aeroguide.ros2.dds_types import diagnostic_array as dds_diagnostic_array

    return dds_diagnostic_array(int(stamp_ns), "", *_status(method, state, row))


def adaptation_stream(
    topic: str,
    stamp_ns: np.ndarray,
    log_ns: np.ndarray,
    method: str,
    states: Sequence[str],
    values: np.ndarray,
) -> Stream:
    """A bag stream of reports (built lazily while writing): message ``i`` stamped
    ``stamp_ns[i]``, logged at ``log_ns[i]``, for node state ``states[i]`` and ``values[i]``."""
    stamps = np.asarray(stamp_ns, dtype=np.int64)

    def message(i: int) -> Any:
        return adaptation_message(int(stamps[i]), method, states[i], values[i].tolist())

    return Stream(topic, DIAGNOSTIC_ARRAY, np.asarray(log_ns, dtype=np.int64), message)


def parse_status(status: Any) -> tuple[str, str, list[float]]:
    """``(method, node_state, values)`` of a ``DiagnosticStatus`` named :data:`STATUS_NAME`
    (values in the order of ``FIELDS``; flags as 1.0 / 0.0).

    Raises
    ------
    ValueError
        A key missing, or a value that does not read as its type.
    """
    kv = {str(p.key): str(p.value) for p in status.values}
    missing = [k for k in ("method", "node_state", *NAMES) if k not in kv]
    if missing:
        raise ValueError(f"keys {missing} missing")
    row = []
    for name in NAMES:
        text = kv[name]
        if name in FLAGS:
            if text not in ("true", "false"):
                raise ValueError(f"{name} = {text!r}: must be 'true' or 'false'")
            row.append(1.0 if text == "true" else 0.0)
            continue
        try:
            row.append(float(text))
        except ValueError:
            raise ValueError(f"{name} = {text!r}: not a number [{_UNITS[name]}]") from None
    return kv["method"], kv["node_state"], row


@dataclass(frozen=True, eq=False)
class AdaptationSeries:
    """The reports of an adaptation topic, in stamp order.

    Attributes
    ----------
    topic : str
    stamp_ns, log_ns : numpy.ndarray of int64, shape (n,)
        Header stamps and bag log times [ns].
    methods : tuple of str
        The distinct ``method`` values, in order of appearance.
    node_state : tuple of str
        Per report.
    values : numpy.ndarray, shape (n, N_FIELDS)
        The numeric keys, columns :data:`~aeroguide.runtime.adaptation_state.NAMES`.
    """

    topic: str
    stamp_ns: np.ndarray
    log_ns: np.ndarray
    methods: tuple[str, ...]
    node_state: tuple[str, ...]
    values: np.ndarray

    def __len__(self) -> int:
        return int(self.stamp_ns.shape[0])

    def __getitem__(self, name: str) -> np.ndarray:
        return self.values[:, NAMES.index(name)]


def find_adaptation(bag: Bag, tm: TopicMap) -> str | None:
    """The adaptation topic of a bag: ``tm.adaptation`` (given or default name) if the bag has
    it, else None; never chosen by type (a bag's ``/diagnostics`` is something else).

    Raises
    ------
    BagError
        The topic is there with another type.
    """
    msgtype = bag.info.topics.get(tm.adaptation)
    if msgtype is None:
        return None
    if msgtype != DIAGNOSTIC_ARRAY:
        raise BagError(
            f"adaptation topic {tm.adaptation!r} has type {msgtype!r}, expected "
            f"{DIAGNOSTIC_ARRAY}; name the adaptation's topic with --topics adaptation=NAME"
        )
    return tm.adaptation


def read_adaptation(bag: Bag, topic: str) -> AdaptationSeries:
    """The reports on ``topic`` (messages without a status named :data:`STATUS_NAME` are
    skipped; :class:`BagError` for a report that does not parse, naming it)."""
    stamps, logs, methods, states, rows = [], [], [], [], []
    for k, (log_ns, msg) in enumerate(bag.messages(topic)):
        for status in getattr(msg, "status", ()):
            if status.name != STATUS_NAME:
                continue
            try:
                method, state, row = parse_status(status)
            except ValueError as err:
                raise BagError(f"topic {topic!r}, message {k}: {err}") from None
            stamps.append(time_ns(msg.header.stamp))
            logs.append(log_ns)
            methods.append(method)
            states.append(state)
            rows.append(row)
    stamp = np.asarray(stamps, dtype=np.int64)
    order = np.argsort(stamp, kind="stable")
    return AdaptationSeries(
        topic,
        stamp[order],
        np.asarray(logs, dtype=np.int64)[order],
        tuple(dict.fromkeys(methods)),
        tuple(states[i] for i in order),
        np.asarray(rows, dtype=float).reshape(-1, N_FIELDS)[order],
    )


def _json_value(name: str, x: float) -> Any:
    if name in FLAGS:
        return bool(x == 1.0)
    if name in COUNTERS and math.isfinite(x):
        return int(x)
    return float(x) if math.isfinite(x) else None


def summary(series: AdaptationSeries) -> dict[str, Any]:
    """What a run's adaptation did, from its reports (``aeroguide evaluate``).

    ``final``: every key of the last report; times [s], each report counting until the next
    (the last one: not at all): ``guiding_s`` (the node guiding), ``fallback_s`` (guiding with
    the fallback b_A, the estimate not trusted) and ``gate_open_s`` (guiding with the gate
    open); ``tank_min`` [J], ``b_a_min``, ``b_a_max`` [kg/s] over all reports.
    """
    n = len(series)
    out: dict[str, Any] = {"topic": series.topic, "available": True, "messages": n}
    if n == 0:
        out["note"] = "the topic holds no adaptation report"
        return out
    dt = np.append(np.diff(series.stamp_ns), 0) / NS_PER_S
    guiding = np.array([s == "guiding" for s in series.node_state])
    trusted, gate = series["trusted"] == 1.0, series["gate_open"] == 1.0
    tank, b_a = series["tank"], series["b_a"]
    out |= {
        "method": series.methods[0] if len(series.methods) == 1 else list(series.methods),
        "duration_s": float((series.stamp_ns[-1] - series.stamp_ns[0]) / NS_PER_S),
        "final": {
            "node_state": series.node_state[-1],
            **{k: _json_value(k, float(series[k][-1])) for k in NAMES},
        },
        "guiding_s": float(dt[guiding].sum()),
        "fallback_s": float(dt[guiding & ~trusted].sum()),
        "gate_open_s": float(dt[guiding & gate].sum()),
        "tank_min": float(np.nanmin(tank)) if np.isfinite(tank).any() else None,
        "b_a_min": float(np.nanmin(b_a)) if np.isfinite(b_a).any() else None,
        "b_a_max": float(np.nanmax(b_a)) if np.isfinite(b_a).any() else None,
    }
    return out


def compare_adaptation(
    series: AdaptationSeries, step_ns: np.ndarray, t: np.ndarray, values: np.ndarray
) -> dict[str, Any]:
    """Compare recorded reports with a replay's (``values[k]`` at step stamp ``step_ns[k]``,
    node time ``t[k]`` [s]): the reports whose stamp is a step's are compared.

    Returns ``compared``, ``not_replayed`` (recorded at a stamp the replay did not step at),
    ``max_abs_diff`` and ``max_abs_diff_at`` (node time [s]) of the numeric keys over the
    compared steps where both are finite, and ``mismatched``: per key, the compared steps at
    which the two differ in any way (a NaN against a number included).
    """
    k = np.searchsorted(step_ns, series.stamp_ns)
    k_ok = np.clip(k, 0, max(step_ns.shape[0] - 1, 0))
    hit = (k < step_ns.shape[0]) & (step_ns[k_ok] == series.stamp_ns if step_ns.size else False)
    rec, rep, at = series.values[hit], values[k_ok[hit]], t[k_ok[hit]]
    out: dict[str, Any] = {
        "compared": int(hit.sum()),
        "not_replayed": int((~hit).sum()),
        "max_abs_diff": {},
        "max_abs_diff_at": {},
        "mismatched": {},
    }
    for j, name in enumerate(NAMES):
        a, b = rec[:, j], rep[:, j]
        same = (a == b) | (np.isnan(a) & np.isnan(b))
        out["mismatched"][name] = int((~same).sum())
        if name in FLAGS or name in COUNTERS:
            continue
        both = np.isfinite(a) & np.isfinite(b)
        if both.any():
            d = np.where(both, np.abs(a - b), -np.inf)
            i = int(np.argmax(d))
            out["max_abs_diff"][name], out["max_abs_diff_at"][name] = float(d[i]), float(at[i])
        else:
            out["max_abs_diff"][name] = out["max_abs_diff_at"][name] = None
    return out
