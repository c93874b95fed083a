"""One set-point of the runtime as one compiled function, :func:`node_step`.

Called by :meth:`aeroguide.runtime.node.GuidanceNode.step` at the set-point rate. In order:

1. **Clock.** ``h = t − t_prev``; a negative ``h`` counts a ``clock_errors`` and is taken as
   0 (the clock stays monotone); ``h > 1.5`` periods counts ``round(h/period) − 1`` deadline
   misses (the skipped set-points) and is an own pause of the node, remembered when safe
   (:func:`aeroguide.runtime.pause.record_pause`).
2. **Inputs.** Which required streams are waiting or stale
   (:func:`aeroguide.runtime.streams.freshness`, ages counted in the node's awake time:
   the self-pause rule of :mod:`aeroguide.runtime.pause`, reason ``self_pause``), and whether
   the v_H estimate is available (needed by Γ_H only; Γ does not read it and gets 0 when
   there is none).
3. **Reference.** The reference ``(p_ref, v_ref)`` is advanced over ``[t_prev, t]`` under the
   motion decided at the previous step, with the force and u_A held since then
   (:mod:`aeroguide.runtime.admittance`): the admittance filter (GUIDING), braking (DEGRADED)
   or nothing (IDLE, STOPPED). **The held admittance motion is valid only while its inputs
   were:** when a required stream is stale at ``t``, the admittance runs only until the
   earliest time such a stream went stale, ``stamp + timeout + excuse``
   (:func:`aeroguide.runtime.streams.valid_until`; the excuse is the own-pause time the
   self-pause rule grants, at most ``self_pause.max_pause``, none after a long pause), and
   the rest of the interval brakes at ``max_accel`` as DEGRADED does. After a gap of any
   length the reference has thus moved at most ``max_speed · (timeout + max_pause)`` (plus
   ``max_clock_skew`` for a stamp ahead of the node clock) and the braking distance
   ``max_speed² / (2 max_accel)``; where no required stream is stale (every interval between
   punctual steps, a bridged own pause) nothing changes, bit for bit.
4. **State** (codes of :class:`aeroguide.runtime.node.NodeState`)::

       STOPPED   after stop(), until start()
       IDLE      before start(), or while a required stream has never delivered (for Γ_H
                 also until the first v_H estimate)
       GUIDING   every required stream fresh and v_H available (for Γ_H) — entered at once
                 from IDLE, from DEGRADED only after recovery_time of usable inputs
       DEGRADED  otherwise

   Leaving IDLE initialises the reference from the newest odometry ``(p_R, v_R)``.
5. **Output.**

   - GUIDING: goal switching on the measured handle position
     (:func:`aeroguide.control.waypoints.advance_goal`), then the law
     (:func:`aeroguide.control.guidance.apply_law`, the simulator's code) on
     ``y = [p_R, v_H]``; ``‖u_A‖`` is scaled to ``limits.max_force`` if above it. The newest
     wrench gives ``f_c = −(force on the robot)``; ``a_ref`` is ``eqn:admittance`` at the new
     input. Force and u_A are held until the next step. Goals advance only while GUIDING
     (a stale handle position must not switch them), at steps, as the simulator's control
     ticks.
   - DEGRADED: the safe output: u_A = γ = ``f_z z_W`` (no planar guidance), the reference
     brakes at ``max_accel`` and holds once at rest (reasons ``braking`` / ``holding``).
   - IDLE: position = newest odometry position (NaN before any), zero velocity and
     acceleration, u_A = γ = ``f_z z_W``.
   - STOPPED: the position of the last set-point (see ``stop()``), zero velocity and
     acceleration, u_A = γ = ``f_z z_W``.

   A reported acceleration above ``max_accel`` is scaled to it. Every limit that acts sets
   its reason bit and counts one step in its counter.

Returns the reason bit mask (:data:`aeroguide.runtime.layout.REASON_NAMES`); the set-point is
written into ``out`` (``O_*``) and the state into ``ns`` (``NS_*``).
"""

from __future__ import annotations

import enum
import math

import numpy as np

from aeroguide._jit import kernel
from aeroguide.control.guidance import CT_F_Z, LAW_READS_V_H, apply_law
from aeroguide.control.waypoints import advance_goal
from aeroguide.runtime import adaptation as AD
from aeroguide.runtime import layout as L
from aeroguide.runtime.admittance import (
    LIMITED_ACCEL,
    LIMITED_SPEED,
    integrate,
    reference_accel,
)
from aeroguide.runtime.pause import count_bridged, record_pause
from aeroguide.runtime.streams import freshness, valid_until

IDLE, GUIDING, DEGRADED, STOPPED = 0, 1, 2, 3
"""Node state codes, as compiled code sees them."""


class NodeState(enum.IntEnum):
    """State of the guidance node (transitions in the module docstring).

    Examples
    --------
    >>> NodeState(2), str(NodeState.GUIDING)
    (<NodeState.DEGRADED: 2>, 'guiding')
    """

    IDLE = IDLE
    GUIDING = GUIDING
    DEGRADED = DEGRADED
    STOPPED = STOPPED

    def __str__(self) -> str:
        return self.name.lower()


@kernel
def node_step(streams, ns, par, ipar, goals, ctheta, theta, t, out):
    """One set-point at time ``t`` [s]; see the module docstring. Returns the reason mask."""
    mask = 0
    period = par[L.PAR_PERIOD]
    max_accel = par[L.PAR_MAX_ACCEL]
    max_speed = par[L.PAR_MAX_SPEED]
    # 1. clock
    clock = ns[L.NS_CLOCK]
    h = 0.0
    if math.isfinite(clock):
        h = t - clock
        if h < 0.0:
            ns[L.NS_CLOCK_ERRORS] += 1.0
            mask |= 1 << L.R_CLOCK_BACKWARDS
            h = 0.0
            t = clock
        elif h > 1.5 * period:
            ns[L.NS_MISSES] += round(h / period) - 1.0
            mask |= 1 << L.R_DEADLINE_MISS
            record_pause(ns, streams, par, ipar, clock, t, int(ns[L.NS_STATE]) == GUIDING)
    ns[L.NS_CLOCK] = t
    ns[L.NS_STEPS] += 1.0
    # the B_A in use: theta's, or with adaptation the adapted planar one (a copy: theta is
    # read-only; aeroguide.runtime.adaptation)
    adapting = ipar[L.IP_ADAPT] != 0
    th = theta
    if adapting:
        if not math.isfinite(ns[L.NS_AD_B_A]):
            AD.start(ns, par)
        th = np.empty(theta.shape[0])
        AD.b_a_in_use(ns, theta, th)

    # 2. inputs
    waiting, stale, excused = freshness(streams, ns, par, ipar, t)
    mask |= waiting << L.R_WAITING0
    mask |= stale << L.R_STALE0
    count_bridged(ns, excused)
    if excused != 0:
        mask |= 1 << L.R_SELF_PAUSE
    vh = (ns[L.NS_VH0], ns[L.NS_VH0 + 1], ns[L.NS_VH0 + 2])
    if ipar[L.IP_PLANAR] != 0:
        vh = (vh[0], vh[1], 0.0)
    vh_ok = math.isfinite(vh[0]) and math.isfinite(vh[1]) and math.isfinite(vh[2])
    law = ipar[L.IP_LAW]
    needs_vh = LAW_READS_V_H[law]
    if not vh_ok:
        vh = (math.nan, math.nan, math.nan)
        if needs_vh:
            mask |= 1 << L.R_VH_UNAVAILABLE
    usable = stale == 0 and (vh_ok or not needs_vh)

    # 3. reference over [t_prev, t] under the held motion, while its inputs were valid
    p = (ns[L.NS_P0], ns[L.NS_P0 + 1], ns[L.NS_P0 + 2])
    v = (ns[L.NS_V0], ns[L.NS_V0 + 1], ns[L.NS_V0 + 2])
    mode = int(ns[L.NS_MODE])
    flags = 0
    if mode != L.MODE_HOLD:
        f = (ns[L.NS_F0], ns[L.NS_F0 + 1], ns[L.NS_F0 + 2])
        u = (ns[L.NS_U0], ns[L.NS_U0 + 1], ns[L.NS_U0 + 2])
        braking = mode == L.MODE_BRAKE
        h_held = h
        if not braking and stale != 0:
            h_held = min(h, max(0.0, valid_until(streams, ns, par, stale) - clock))
        # the held motion over h_held, then braking for the rest (one call site: the
        # integrator is compiled once)
        for seg in range(2 if h_held < h else 1):
            hs = h_held if seg == 0 else h - h_held
            br = braking or seg == 1
            p, v, fl = integrate(p, v, f, u, th, hs, period, max_accel, max_speed, br)
            if seg == 0:
                flags = fl

    # 4. state
    prev = int(ns[L.NS_STATE])
    if ns[L.NS_STOPPED] != 0.0:
        state = STOPPED
        mask |= 1 << L.R_STOPPED
    elif ns[L.NS_ARMED] == 0.0:
        state = IDLE
        mask |= 1 << L.R_NOT_STARTED
    elif waiting != 0 or (prev == IDLE and needs_vh and not vh_ok):
        state = IDLE
    elif usable:
        if not math.isfinite(ns[L.NS_FRESH_SINCE]):
            ns[L.NS_FRESH_SINCE] = t
        if prev == DEGRADED and t - ns[L.NS_FRESH_SINCE] < par[L.PAR_RECOVERY]:
            state = DEGRADED
            mask |= 1 << L.R_RECOVERING
        else:
            state = GUIDING
    else:
        state = DEGRADED
    if adapting and state != GUIDING:
        AD.gate_closed(ns, t)
    if not usable:
        ns[L.NS_FRESH_SINCE] = math.nan
    odo = L.SC_VAL0
    if (state == GUIDING or state == DEGRADED) and ns[L.NS_REF_INIT] == 0.0:
        p = (streams[L.ODOMETRY, odo], streams[L.ODOMETRY, odo + 1], streams[L.ODOMETRY, odo + 2])
        v = (
            streams[L.ODOMETRY, odo + 3],
            streams[L.ODOMETRY, odo + 4],
            streams[L.ODOMETRY, odo + 5],
        )
        ns[L.NS_REF_INIT] = 1.0

    # 5. output
    f_z = ctheta[CT_F_Z]
    gamma = (0.0, 0.0, f_z)
    u = (0.0, 0.0, f_z)
    a = (0.0, 0.0, 0.0)
    w = L.SC_VAL0
    f = (-streams[L.WRENCH, w], -streams[L.WRENCH, w + 1], -streams[L.WRENCH, w + 2])
    gi = int(ns[L.NS_GOAL])
    if state == GUIDING:
        p_hx = streams[L.HANDLE_POSE, L.SC_VAL0]
        p_hy = streams[L.HANDLE_POSE, L.SC_VAL0 + 1]
        last = ipar[L.IP_N_GOALS] - 1
        gi = advance_goal(p_hx, p_hy, goals[gi, 0], goals[gi, 1], gi, last, par[L.PAR_RADIUS])
        if ipar[L.IP_LAW_POSITION] != 0:
            pr = p
        else:
            pr = (streams[L.ODOMETRY, odo], streams[L.ODOMETRY, odo + 1],
                  streams[L.ODOMETRY, odo + 2])  # fmt: skip
        vl = vh if vh_ok else (0.0, 0.0, 0.0)
        if adapting:  # b̂_H, the schedule and the tank: the new B_A into th
            AD.adapt(ns, par, ipar, h, t, f, vl, v, th)
        y = (pr[0], pr[1], pr[2], vl[0], vl[1], vl[2])
        gamma, u = apply_law(y, goals[gi, 0], goals[gi, 1], law, ctheta, th)
        n = math.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
        if n > par[L.PAR_MAX_U]:
            c = par[L.PAR_MAX_U] / n
            u = (c * u[0], c * u[1], c * u[2])
            mask |= 1 << L.R_LIMIT_U
        a = reference_accel(v, f, u, th)
        new_mode = L.MODE_ADMITTANCE
    elif state == DEGRADED:
        s = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        if s > 0.0:
            c = -min(s, max_accel * period) / (s * period)
            a = (c * v[0], c * v[1], c * v[2])
            mask |= 1 << L.R_BRAKING
        else:
            mask |= 1 << L.R_HOLDING
        new_mode = L.MODE_BRAKE
    else:
        if state == IDLE:
            p = (streams[L.ODOMETRY, odo], streams[L.ODOMETRY, odo + 1],
                 streams[L.ODOMETRY, odo + 2])  # fmt: skip
        v = (0.0, 0.0, 0.0)
        new_mode = L.MODE_HOLD
    n = math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
    if n > max_accel:
        c = max_accel / n
        a = (c * a[0], c * a[1], c * a[2])
        flags |= LIMITED_ACCEL
    if flags & LIMITED_ACCEL:
        mask |= 1 << L.R_LIMIT_ACCEL
    if flags & LIMITED_SPEED:
        mask |= 1 << L.R_LIMIT_SPEED
    if mask & (1 << L.R_LIMIT_U):
        ns[L.NS_LIM_U] += 1.0
    if mask & (1 << L.R_LIMIT_SPEED):
        ns[L.NS_LIM_SPEED] += 1.0
    if mask & (1 << L.R_LIMIT_ACCEL):
        ns[L.NS_LIM_ACCEL] += 1.0

    ns[L.NS_STATE] = state
    ns[L.NS_MODE] = new_mode
    ns[L.NS_GOAL] = gi
    out[L.O_T] = t
    for i in range(3):
        ns[L.NS_P0 + i] = p[i]
        ns[L.NS_V0 + i] = v[i]
        ns[L.NS_A0 + i] = a[i]
        ns[L.NS_F0 + i] = f[i]
        ns[L.NS_U0 + i] = u[i]
        ns[L.NS_G0 + i] = gamma[i]
        out[L.O_P0 + i] = p[i]
        out[L.O_V0 + i] = v[i]
        out[L.O_A0 + i] = a[i]
        out[L.O_U0 + i] = u[i]
        out[L.O_G0 + i] = gamma[i]
        out[L.O_VH0 + i] = vh[i]
        out[L.O_GOAL0 + i] = goals[gi, i]
    out[L.O_STATE] = state
    out[L.O_GOAL_INDEX] = gi
    AD.write_outputs(ns, ipar, out)
    return mask
