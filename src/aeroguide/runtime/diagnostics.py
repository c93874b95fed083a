"""What the guidance node reports about itself: counters, state history and timing.

:attr:`aeroguide.runtime.node.GuidanceNode.diagnostics` returns a :class:`Diagnostics`, a frozen
snapshot; the node keeps counting after it is taken.

**Counters per stream** (:class:`StreamStats`): every message passed to an ``on_*`` method is
counted exactly once, as accepted or under the reason it was dropped (the order of the checks is
in :mod:`aeroguide.runtime.streams`); ``stale_events`` counts fresh → stale transitions.

**Node counters**: set-point steps, deadline misses (set-point periods skipped between two
steps), overruns (steps whose own processing took longer than one period), clock errors (a step
stamped before the previous one), and the steps in which each output limit acted. The node's
own pauses (:mod:`aeroguide.runtime.pause`): ``self_pauses`` (episodes in which the node kept
guiding because a stream was late only by the node's own pause), ``self_pause_steps`` (steps
of those episodes), ``self_pause_max_s`` (longest own pause seen [s], bridged or not, 0 if
none) and ``long_pauses`` (own pauses beyond ``self_pause.max_pause``, not bridged).

**Timing** (:class:`TimingStats`, in seconds, over the last :data:`TIMING_WINDOW` samples):

- ``latency``: from the arrival of the newest message accepted since the previous step to the
  set-point out (the end of ``step()``). Arrival and output times are the ``now`` arguments of
  ``on_*`` / ``step`` when given (one clock for all of them), else ``time.perf_counter()``.
  Steps without a new message since the previous one add no sample;
- ``step_time``: processing time of each ``step()`` call (``time.perf_counter``);
- ``message_time``: processing time of each ``on_*`` call.

Examples
--------
>>> b = TimingBuffer(capacity=4)
>>> for x in [1.0, 2.0, 3.0, 4.0, 5.0]:
...     b.add(x)
>>> s = b.stats()
>>> s.count, s.last, s.median, s.max  # the oldest sample has left the window
(4, 5.0, 3.5, 5.0)
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from aeroguide.runtime.step import NodeState

TIMING_WINDOW = 8192
"""Number of most recent samples the timing statistics are computed over."""


@dataclass(frozen=True)
class TimingStats:
    """Statistics of a duration [s]; NaN when there are no samples.

    Attributes
    ----------
    count : int
        Samples in the window.
    total : int
        Samples ever recorded.
    last, median, p99, max : float
        Newest sample, median, 99th percentile and maximum over the window [s].
    """

    count: int
    total: int
    last: float
    median: float
    p99: float
    max: float


class TimingBuffer:
    """Ring buffer of the last ``capacity`` durations [s] (cheap :meth:`add`)."""

    def __init__(self, capacity: int = TIMING_WINDOW) -> None:
        if capacity < 1:
            raise ValueError(f"capacity must be >= 1, got {capacity}")
        self._buf = np.empty(capacity)
        self._n = 0
        self._last = math.nan

    def add(self, x: float) -> None:
        """Record one duration [s]."""
        self._buf[self._n % self._buf.shape[0]] = x
        self._n += 1
        self._last = x

    def clear(self) -> None:
        """Forget all samples."""
        self._n = 0
        self._last = math.nan

    def samples(self) -> np.ndarray:
        """The samples in the window (unordered copy)."""
        return self._buf[: min(self._n, self._buf.shape[0])].copy()

    def stats(self) -> TimingStats:
        """Median, 99th percentile and maximum over the window."""
        s = self.samples()
        if s.size == 0:
            nan = math.nan
            return TimingStats(0, self._n, nan, nan, nan, nan)
        med, p99 = np.percentile(s, [50.0, 99.0])
        return TimingStats(s.size, self._n, self._last, float(med), float(p99), float(s.max()))


@dataclass(frozen=True)
class StreamStats:
    """Counters of one input stream (see :mod:`aeroguide.runtime.streams` for the rules).

    Attributes
    ----------
    name : str
    required : bool
        Whether the stream gates guidance.
    accepted, rejected_nonfinite, rejected_range, rejected_future : int
    out_of_order, duplicate : int
        Dropped for a stamp older than / equal to the newest accepted one.
    stale_events : int
        Fresh → stale transitions seen at steps.
    stale : bool
        Stale at the last step.
    last_stamp : float
        Stamp of the newest accepted message [s], NaN if none.
    """

    name: str
    required: bool
    accepted: int
    rejected_nonfinite: int
    rejected_range: int
    rejected_future: int
    out_of_order: int
    duplicate: int
    stale_events: int
    stale: bool
    last_stamp: float

    @property
    def received(self) -> int:
        """All messages passed to the stream's ``on_*`` method."""
        return (
            self.accepted
            + self.rejected_nonfinite
            + self.rejected_range
            + self.rejected_future
            + self.out_of_order
            + self.duplicate
        )

    @property
    def rejected(self) -> int:
        """Messages not used, for any reason."""
        return self.received - self.accepted


@dataclass(frozen=True)
class Transition:
    """A change of node state at a step (or at ``start``/``stop``/``reset``)."""

    t: float
    previous: NodeState
    state: NodeState
    reasons: tuple[str, ...]


@dataclass(frozen=True)
class AdaptationState:
    """The adaptation of b_A (:mod:`aeroguide.runtime.adaptation`) at the last step.

    ``method``: ``controller.adaptation``; ``b_h_estimate``, ``b_h_sd``: b̂_H and its
    standard deviation [kg/s]; ``b_a``: the planar b_A in use [kg/s]; ``tank``: energy of
    the passivity tank [J]; ``trusted``: whether the schedule uses the estimate (else the
    fallback b_A); ``gate_open``: whether the estimator's gate was open at the last step
    (taut cable, warm velocity estimate, enough speed); ``updates``, ``resets``,
    ``guarded_steps``: gated estimator updates, resets on (re-)engagement, steps at which the
    tank limited a change of b_A.
    """

    method: str
    b_h_estimate: float
    b_h_sd: float
    b_a: float
    tank: float
    trusted: bool
    gate_open: bool
    updates: int
    resets: int
    guarded_steps: int


@dataclass(frozen=True)
class Diagnostics:
    """Snapshot of a node's counters, state and timing (see the module docstring).

    Attributes
    ----------
    t : float
        Node clock: time of the last step [s] (NaN before the first).
    state : NodeState
    streams : Mapping[str, StreamStats]
        Per stream, keyed ``wrench``, ``handle_pose``, ``odometry``, ``handle_velocity``.
    steps, deadline_misses, overruns, clock_errors : int
    self_pauses, self_pause_steps, long_pauses : int
        The node's own pauses (module notes).
    self_pause_max_s : float
        Longest own pause seen: a step's gap minus one period [s] (0 if none).
    u_a_limited, speed_limited, accel_limited : int
        Steps in which ``‖u_A‖``, the set-point speed, the set-point acceleration was limited.
    velocity_source : str
    estimator_status : str
        Status of the last estimator update (:data:`aeroguide.estimation.STATUS_NAMES`),
        ``"none"`` before any (or with ``"measured"``).
    gap_resets : int
        Estimator restarts on a sampling gap.
    goal_index : int
    latency, step_time, message_time : TimingStats
    transitions : tuple of Transition
        The most recent state changes, oldest first.
    adaptation : AdaptationState or None
        The adaptation of b_A; None with ``controller.adaptation = "none"``.
    """

    t: float
    state: NodeState
    streams: MappingProxyType
    steps: int
    deadline_misses: int
    self_pauses: int
    self_pause_steps: int
    self_pause_max_s: float
    long_pauses: int
    overruns: int
    clock_errors: int
    u_a_limited: int
    speed_limited: int
    accel_limited: int
    velocity_source: str
    estimator_status: str
    gap_resets: int
    goal_index: int
    latency: TimingStats
    step_time: TimingStats
    message_time: TimingStats
    transitions: tuple[Transition, ...]
    adaptation: AdaptationState | None = None

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-friendly dict (states as names, NaN kept as float NaN)."""
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        d["state"] = str(self.state)
        d["streams"] = {k: asdict(v) for k, v in self.streams.items()}
        for k in ("latency", "step_time", "message_time"):
            d[k] = asdict(d[k])
        d["adaptation"] = None if self.adaptation is None else asdict(self.adaptation)
        d["transitions"] = [
            {"t": tr.t, "from": str(tr.previous), "to": str(tr.state), "reasons": list(tr.reasons)}
            for tr in self.transitions
        ]
        return d
