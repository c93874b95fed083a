"""The node's own pauses, told apart from stale sensors (the *self-pause rule*).

A computer that pauses the node's process (a busy or virtualised machine stalls a process
for tens of ms; this project's VMs up to ~43 ms) makes every input look old at the next
step: the messages sent during the pause were not taken yet (the transport's own threads
were paused too) or were taken at the wake-up with their old stamps. Judged on the wall
clock, every stream goes stale at once, the node brakes and holds, and the recovery costs
``recovery_time`` of guidance — for a pause of the node, not a fault of any sensor.

**The node knows its own lateness.** Steps are due every ``period = 1 / rate_hz``; a step at
``t`` after one at ``t_prev`` is *late* by ``d = t − t_prev − period``. A step later than half
a period (``d > period / 2``, the steps that count deadline misses) is an **own pause**: the
node was absent over ``[t_prev + period, t]``.

**Rule.** A stream's age is counted in time the node was present: its *awake age* is
``t − stamp − excuse``, where the excuse is the total own-pause time after ``stamp``
(overlap of ``[stamp, t]`` with the remembered pauses), at most ``self_pause.max_pause``.
A stream is stale when its awake age exceeds its timeout. So an input that was fresh when
the node last ran, and whose newer messages are held up by the node's own pause, stays
fresh; an input older than its timeout *before* the pause is stale as before; a stream that
stops while the node runs on time is stale as before (no pause, no excuse). The messages
queued in the transport are taken before each step (:mod:`aeroguide.ros2.node_loop`),
so a stream the transport delivers at the wake-up is fresh by its own stamp; the excuse
covers those still in flight, for as long as their stamps predate the pause.

**Safe**, and only then remembered, is a pause that

1. lasts at most ``self_pause.max_pause`` (default 0.1 s: the simulated plant's position
   controller extrapolates a set-point for as long, its ``setpoint_timeout``, before it stops
   the robot; the default stream timeouts are 50–100 ms);
2. starts from GUIDING: every required input fresh and v_H available at the step before;
3. finds the cable taut: ‖newest wrench‖ ≥ ``self_pause.min_tension`` at the wake-up (a
   slack cable gives the human no guidance and may snap taut while the node cannot watch).

A pause longer than ``max_pause`` is a *long pause*: counted, not bridged, and it forgets
the remembered pauses (every stream is judged by its wall-clock age again). An unsafe pause
(2, 3) is not remembered and leaves the remembered ones as they are. The rule never delays
the detection of a stale stream by more than ``max_pause``. During a bridged pause the node
guides with the last valid inputs: the reference is integrated over the gap with the held
force and u_A, exactly as between any two steps; over a gap that is not bridged, only until the
first required stream went stale (:mod:`aeroguide.runtime.step`, step 3), then it brakes.

**Counted** (:class:`~aeroguide.runtime.diagnostics.Diagnostics`): ``self_pauses`` (episodes:
runs of consecutive steps at which the rule kept a required stream fresh, reason
``"self_pause"``), ``self_pause_steps`` (such steps), ``self_pause_max_s`` (longest own pause
seen, bridged or not), ``long_pauses``; ``deadline_misses`` counts the skipped periods as
before. ``self_pause.enabled = False`` turns the rule off (every stream judged by its
wall-clock age, the behaviour of release 0.1); the counters other than ``self_pauses`` and
``self_pause_steps`` still count.

Examples
--------
>>> import numpy as np
>>> from aeroguide import Scenario
>>> from aeroguide.runtime import GuidanceNode
>>> node = GuidanceNode(Scenario())
>>> node.start(0.0)
>>> def feed(t):
...     node.on_odometry(t, [0, 0, 1.51], [0, 0, 0])
...     node.on_handle_pose(t, [0, 0, 0])
...     node.on_wrench(t, [0, 0, -5.0])
>>> for k in range(80):  # 0.1 s at 800 Hz, every stream fresh
...     feed(k / 800)
...     sp = node.step(k / 800)
>>> sp = node.step(79 / 800 + 0.06)  # the node itself was away 60 ms: wrench 60 ms old
>>> str(sp.state), sp.reasons, node.diagnostics.self_pauses
('guiding', ('deadline_miss', 'self_pause'), 1)
"""

from __future__ import annotations

import math

from aeroguide._jit import inner, leaf
from aeroguide.runtime import layout as L


@inner
def _forget(ns):
    for k in range(2 * L.PAUSE_RING):
        ns[L.NS_PAUSE0 + k] = math.nan


@leaf
def record_pause(ns, streams, par, ipar, clock, t, was_guiding):
    """Classify the own pause between the previous step at ``clock`` and this one at ``t``
    [s], a gap of more than 1.5 periods: remember it if safe (module notes), count it if
    long. ``was_guiding``: the state of the previous step was GUIDING.
    """
    period = par[L.PAR_PERIOD]
    d = t - clock - period
    if d > ns[L.NS_SELF_PAUSE_MAX]:
        ns[L.NS_SELF_PAUSE_MAX] = d
    if d > par[L.PAR_SP_MAX]:
        ns[L.NS_LONG_PAUSES] += 1.0
        _forget(ns)
        return
    if ipar[L.IP_SP_ENABLED] == 0 or not was_guiding:
        return
    w = L.SC_VAL0
    fx, fy, fz = streams[L.WRENCH, w], streams[L.WRENCH, w + 1], streams[L.WRENCH, w + 2]
    if not math.sqrt(fx * fx + fy * fy + fz * fz) >= par[L.PAR_SP_MIN_TENSION]:
        return
    i = int(ns[L.NS_PAUSE_NEXT])
    ns[L.NS_PAUSE0 + 2 * i] = clock + period
    ns[L.NS_PAUSE0 + 2 * i + 1] = t
    ns[L.NS_PAUSE_NEXT] = (i + 1) % L.PAUSE_RING


@inner
def excuse(ns, par, stamp):
    """Remembered own-pause time after ``stamp`` [s], at most ``self_pause.max_pause``."""
    e = 0.0
    for k in range(L.PAUSE_RING):
        start = ns[L.NS_PAUSE0 + 2 * k]
        wake = ns[L.NS_PAUSE0 + 2 * k + 1]
        if wake > stamp:  # False for an empty (NaN) entry
            e += wake - max(start, stamp)
    return min(e, par[L.PAR_SP_MAX])


@inner
def count_bridged(ns, excused):
    """Count a step at which the rule kept the required streams of mask ``excused`` fresh."""
    if excused == 0:
        ns[L.NS_PAUSE_ACTIVE] = 0.0
        return
    if ns[L.NS_PAUSE_ACTIVE] == 0.0:
        ns[L.NS_SELF_PAUSES] += 1.0
    ns[L.NS_PAUSE_ACTIVE] = 1.0
    ns[L.NS_SELF_PAUSE_STEPS] += 1.0
