"""Input streams of the runtime: validation, ordering, freshness and the velocity estimate.

The streams of the sensor list (:data:`aeroguide.sensor_table.SENSORS`), each with its own
rate and timeout: ``wrench`` (force on the robot, 800 Hz), ``handle_pose`` (p_H, ~100 Hz),
``odometry`` (p_R, v_R, ~100 Hz) and ``handle_velocity`` (v_H, optional). Every message is
time-stamped by the caller on the node's clock (the same clock as ``step(t)``; a transport
converts header stamps, or uses the arrival time).

**Acceptance.** :func:`ingest` checks a message in this order and stops at the first failure;
every message is counted in exactly one of the counters (:data:`~aeroguide.runtime.layout.
INGEST_NAMES`):

1. ``rejected_nonfinite``: NaN or inf in the stamp or any value;
2. ``rejected_future``: stamp later than the node clock (the last step's time, or the time of
   ``start()`` before the first step; no check before either) plus ``max_clock_skew`` (a
   stamp from a wrong clock would otherwise make every later message look out of order);
3. ``out_of_order``: stamp older than the stream's newest accepted stamp: dropped, not
   reordered (the newest value is what the law needs; the estimators need increasing stamps);
4. ``duplicate``: stamp equal to the newest accepted one: dropped (the first one wins);
5. ``rejected_range``: a part of the value breaks its sensor's range rule
   (``aeroguide.sensor_table.RANGE_RULES``): ``‖force‖ > input_limits.max_force``; a
   position (handle or robot) outside the workspace box; ``‖v‖ > input_limits.max_speed``
   (odometry, handle velocity);
6. else ``accepted``: the value becomes the stream's newest. A handle pose is also fed to the
   configured velocity estimator (:mod:`aeroguide.estimation`, compiled ``*_update``); a
   handle velocity is taken as the estimate when ``estimator.method == "measured"``.

Rejected messages never reach the law, the estimator or the admittance filter.

**Freshness** (:func:`freshness`, at each step ``t``): a stream is *waiting* before its first
accepted message, *stale* when ``t − stamp > timeout`` (its timeout in ``NodeConfig.timeouts``),
else fresh; the age discounts the node's own pauses (the self-pause rule,
:mod:`aeroguide.runtime.pause`). Each fresh → stale transition counts one ``stale_events``.
"""

from __future__ import annotations

import math

import numpy as np

from aeroguide._jit import inner, kernel, leaf
from aeroguide.estimation import GAP_RESET, estimator_update, initial_state
from aeroguide.runtime import layout as L
from aeroguide.runtime.pause import excuse


def estimator_state(source, est_par: np.ndarray) -> np.ndarray:
    """A fresh state vector for the estimator ``source`` (a method name of
    :data:`~aeroguide.estimation.ESTIMATOR_CODES` or its code) with parameters ``est_par``
    (a placeholder for "measured"); :func:`aeroguide.estimation.initial_state`."""
    code = L.SOURCE_CODES[source] if isinstance(source, str) else int(source)
    return initial_state(code, est_par)


def new_streams() -> np.ndarray:
    """A fresh stream table (:data:`~aeroguide.runtime.layout.N_STREAMS` × ``N_SC``)."""
    s = np.zeros((L.N_STREAMS, L.N_SC))
    s[:, L.SC_STAMP] = np.nan
    s[:, L.SC_VAL0 : L.SC_VAL0 + 6] = np.nan
    return s


@inner
def _norm3(x, y, z):
    return math.sqrt(x * x + y * y + z * z)


@inner
def _in_axis(par, axis, v):
    """Whether ``v`` lies in the workspace box along ``axis`` (−1: no check)."""
    return axis < 0 or par[L.PAR_WS_MIN0 + axis] <= v <= par[L.PAR_WS_MAX0 + axis]


@inner
def _part_in_range(par, stream, g, x, y, z):
    """Whether 3-vector part ``g`` (entries ``3g .. 3g+2``) of a value of ``stream`` keeps its
    range rule: a norm bound, or workspace axes (:data:`~aeroguide.runtime.layout.
    RANGE_NORM_BOUND`, ``RANGE_BOX_AXIS``; a part has one rule)."""
    bound = L.RANGE_NORM_BOUND[stream, g]
    if bound >= 0:
        limit = par[L.PAR_IN_MAX_FORCE] if bound == 0 else par[L.PAR_IN_MAX_SPEED]
        return _norm3(x, y, z) <= limit
    o = 3 * g
    return (
        _in_axis(par, L.RANGE_BOX_AXIS[stream, o], x)
        and _in_axis(par, L.RANGE_BOX_AXIS[stream, o + 1], y)
        and _in_axis(par, L.RANGE_BOX_AXIS[stream, o + 2], z)
    )


@inner
def in_range(par, stream, a0, a1, a2, a3, a4, a5):
    """Whether a finite message value lies within the input limits: the range rules of the
    stream's sensor (:data:`aeroguide.sensor_table.SENSORS`, see the module)."""
    if not _part_in_range(par, stream, 0, a0, a1, a2):
        return False
    return L.STREAM_PARTS[stream] < 2 or _part_in_range(par, stream, 1, a3, a4, a5)


@inner
def update_estimate(ns, ipar, est_state, est_par, t, x, y, z):
    """Feed an accepted handle position to the configured estimator; estimate into ``ns``."""
    src = ipar[L.IP_SOURCE]
    if src == L.SRC_MEASURED:
        return
    zv = np.empty(3)
    zv[0] = x
    zv[1] = y
    zv[2] = z
    status = estimator_update(src, est_state, est_par, zv, t, ns[L.NS_VH0 : L.NS_VH0 + 3])
    ns[L.NS_EST_STATUS] = status
    if status == GAP_RESET:
        ns[L.NS_GAP_RESETS] += 1.0


@kernel
def ingest(streams, ns, par, ipar, est_state, est_par, stream, t, a0, a1, a2, a3, a4, a5):
    """Check and take one message of ``stream`` stamped ``t`` [s] with value ``a0..a5``.

    Returns the code (:data:`~aeroguide.runtime.layout.ACCEPTED`, ``REJECTED_NONFINITE``,
    ``REJECTED_FUTURE``, ``OUT_OF_ORDER``, ``DUPLICATE``, ``REJECTED_RANGE``) and counts it in
    the stream's row. Streams with three values pass zeros for ``a3..a5``.
    """
    finite = (
        math.isfinite(t)
        and math.isfinite(a0)
        and math.isfinite(a1)
        and math.isfinite(a2)
        and math.isfinite(a3)
        and math.isfinite(a4)
        and math.isfinite(a5)
    )
    if not finite:
        streams[stream, L.SC_NONFINITE] += 1.0
        return L.REJECTED_NONFINITE
    clock = ns[L.NS_CLOCK]
    if not math.isfinite(clock):
        clock = ns[L.NS_START_T]
    if math.isfinite(clock) and t > clock + par[L.PAR_SKEW]:
        streams[stream, L.SC_FUTURE] += 1.0
        return L.REJECTED_FUTURE
    last = streams[stream, L.SC_STAMP]
    if t < last:  # False while last is NaN
        streams[stream, L.SC_OLD] += 1.0
        return L.OUT_OF_ORDER
    if t == last:
        streams[stream, L.SC_DUPLICATE] += 1.0
        return L.DUPLICATE
    if not in_range(par, stream, a0, a1, a2, a3, a4, a5):
        streams[stream, L.SC_RANGE] += 1.0
        return L.REJECTED_RANGE
    streams[stream, L.SC_STAMP] = t
    streams[stream, L.SC_VAL0] = a0
    streams[stream, L.SC_VAL0 + 1] = a1
    streams[stream, L.SC_VAL0 + 2] = a2
    streams[stream, L.SC_VAL0 + 3] = a3
    streams[stream, L.SC_VAL0 + 4] = a4
    streams[stream, L.SC_VAL0 + 5] = a5
    streams[stream, L.SC_ACCEPTED] += 1.0
    if stream == L.HANDLE_POSE:
        update_estimate(ns, ipar, est_state, est_par, t, a0, a1, a2)
    elif stream == L.HANDLE_VELOCITY and ipar[L.IP_SOURCE] == L.SRC_MEASURED:
        ns[L.NS_VH0] = a0
        ns[L.NS_VH0 + 1] = a1
        ns[L.NS_VH0 + 2] = a2
    return L.ACCEPTED


@inner
def freshness(streams, ns, par, ipar, t):
    """Bit masks ``(waiting, stale, excused)`` of the *required* streams at step time ``t`` [s].

    Bit ``i`` is stream row ``i``. ``excused``: older than the timeout on the wall clock but
    fresh by the node's awake time (:mod:`aeroguide.runtime.pause`). Counts fresh → stale
    transitions of every stream that has delivered (``stale_events``).
    """
    waiting = 0
    stale = 0
    excused = 0
    for i in range(L.N_STREAMS):
        stamp = streams[i, L.SC_STAMP]
        required = ipar[L.IP_REQUIRED0 + i] != 0
        if not math.isfinite(stamp):
            if required:
                waiting |= 1 << i
            continue
        age, timeout = t - stamp, par[L.PAR_TIMEOUT0 + i]
        is_stale = age > timeout
        if is_stale and age - excuse(ns, par, stamp) <= timeout:
            is_stale = False
            if required:
                excused |= 1 << i
        if is_stale and streams[i, L.SC_STALE] == 0.0:
            streams[i, L.SC_STALE_EVENTS] += 1.0
        streams[i, L.SC_STALE] = 1.0 if is_stale else 0.0
        if is_stale and required:
            stale |= 1 << i
    return waiting, stale, excused


@leaf
def valid_until(streams, ns, par, stale):
    """The earliest time [s] a stream of mask ``stale`` went stale; ``inf`` for ``stale = 0``.

    ``stamp + timeout + excuse``: the wall-clock timeout plus the own-pause time the rule of
    :mod:`aeroguide.runtime.pause` excuses after ``stamp`` (at most ``self_pause.max_pause``;
    the excuse as of this step, so the time is never earlier than the rule allows).
    """
    t_end = math.inf
    for i in range(L.N_STREAMS):
        if stale & (1 << i):
            stamp = streams[i, L.SC_STAMP]
            t_end = min(t_end, stamp + par[L.PAR_TIMEOUT0 + i] + excuse(ns, par, stamp))
    return t_end
