"""The compiled realistic loop: sensors, the guidance node, vehicle tracking, subject.

Same patterns as :mod:`aeroguide.sim.kernel`: the continuous state is a tuple in registers, the
equations are the inlined model functions (:func:`~aeroguide.model.cable.cable_force_of`,
:func:`~aeroguide.model.human.human_accel`, :func:`~aeroguide.model.robot.robot_accel`), arrays
are indexed element-wise, and nothing calls back into Python. Runs are independent and go to
threads (``prange``), so a batch is deterministic.

**The controller is the node.** The loop has no controller of its own: it runs the runtime's
compiled functions, :func:`aeroguide.runtime.streams.ingest` for every sensor sample and
:func:`aeroguide.runtime.step.node_step` at every control tick, on the node's own arrays
(:mod:`aeroguide.runtime.arrays`, built as :class:`~aeroguide.runtime.GuidanceNode` builds
them, armed at t = 0). Estimator, goal switching, law, output limits, state machine and the
admittance reference are the node's, with its hold semantics (force and u_A sampled at the
set-point and held, :mod:`aeroguide.runtime.admittance`). Fed the same samples,
:class:`~aeroguide.runtime.GuidanceNode` returns the same set-points bit for bit
(``tests/sim/test_realistic_node.py``).

Continuous state (21-tuple, offsets ``S_*``): body position and velocity ``p_B, v_B``, vehicle
``p_V, v_V``, the admittance's rendering error ``p_e, v_e`` driven by the robot model error δ
(``M_A v̇_e = −B_A v_e + δ``, ``eqn:closedLoopSystemDynPassivity``: superposed on the node's
reference it renders ``M_A a = −B_A v − f_c + u_A + δ``, as the ideal simulator's plant) and
the handle offset ``d`` (:mod:`aeroguide.realism.subject`). The handle is ``p_H = p_B + d``;
the cable (``eqn:cableForce``) joins the handle and the robot.

**Set-point between ticks.** The node's set-point ``(p, v, a)`` at tick ``t_k`` is
extrapolated with its own velocity and acceleration, ``p(t) = p + v τ + a τ²/2``,
``v(t) = v + a τ`` (``τ = t − t_k``), as an MPC does with a reference; the vehicle's target is
this plus ``(p_e, v_e)``. It acts from ``t_k`` on (the integration step from ``t_k``); what
is recorded at ``t_k`` is the state the sensors sampled, before the new set-point. Tracking
``"model"``: the second-order model of :mod:`aeroguide.realism.tracking` follows the target;
``"ideal"``: the robot *is* the target. Before the node's first valid set-point (IDLE, no
odometry yet: NaN position) the set-point is the vehicle's initial state with zero
acceleration: the vehicle holds its state.

**A human who changes** (``human.b_h_steps``): the run's plant parameters are its own copy,
whose planar b_H takes each step's value from the first physics step ``t_k ≥ t_i``. The node's
adaptation outputs (b̂_H, its sd, b_A, the tank; :mod:`aeroguide.runtime.adaptation`) and the
true b_H are recorded with the other columns.

Per physics step ``k`` (time ``t_k = k dt``), in order: the true state and cable force (the
quantities of :data:`aeroguide.sensor_table.TRUTH`); one loop over the sensor list
(:data:`aeroguide.sensor_table.SENSORS`, periods and latencies in ``RI_PER0``/``RI_LAT0``):
a sensor whose tick it is samples (``true + bias + noise``) into its latency buffer; every
sample that becomes available at this step (taken at ``k − latency``) is ingested by the node
with its own stamp, in stream order (wrench, handle pose, odometry, and with the estimator
``"measured"`` the exact handle velocity at every control tick, stamp ``t_k``); at a control
tick ``node_step(t_k)``; the subject
perceives the delayed felt force; the sample is recorded and the metrics summed; then one
Runge–Kutta step of the continuous state (its first stage reads the step's true state unless
the tick moved the set-point).

**Segments.** :func:`run_realistic` runs the steps ``k0 ≤ k < k1`` of its runs; what a run
holds between steps (the continuous state, the held set-point and node outputs, the
subject's perception, the sensors' rings and counters) is carried in work arrays
(``realistic_layout.CARRY``, ``ICARRY``) from one segment to the next, so the caller can draw
the sensor noise a segment at a time (:mod:`aeroguide.sim.realistic_noise`). A run gives the
same bits in one segment or in many.
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from aeroguide._jit import inner, kernel, parallel_kernel, unrolled_tuple
from aeroguide.analysis.metric_sums import N_SUMS, add_terms, sample_terms, store_sums
from aeroguide.model.cable import cable_force_of
from aeroguide.model.human import human_accel
from aeroguide.model.layout import TH_B_A0, TH_B_H0, TH_K_C, TH_L_C
from aeroguide.model.robot import robot_accel
from aeroguide.realism.subject_model import (
    gait_rate,
    gate_stop,
    perceive,
    perception_start,
    reaction_steps,
    subject_force,
)
from aeroguide.runtime import layout as NL
from aeroguide.runtime.adaptation_state import adaptation_row
from aeroguide.runtime.step import node_step
from aeroguide.runtime.streams import ingest
from aeroguide.sensor_table import TRUTH
from aeroguide.sim import realistic_layout as L
from aeroguide.sim.integrator import explicit_rk
from aeroguide.sim.realistic_layout import N_S, S_D, S_PB, S_PE, S_PV, S_VB, S_VE, S_VV

# the true quantities the sensors sample (aeroguide.sensor_table.TRUTH), filled every step
TRUTH_F_ROBOT = TRUTH.offset("f_robot")
TRUTH_P_H = TRUTH.offset("p_h")
TRUTH_V_H = TRUTH.offset("v_h")
TRUTH_P_R = TRUTH.offset("p_r")
TRUTH_V_R = TRUTH.offset("v_r")

_TINY = 1e-12


@inner
def _target(s, t, sp):
    """The vehicle's target at ``t``: the set-point ``sp = (p, v, a, t_k)`` extrapolated
    (module docstring) plus the rendering error ``(p_e, v_e)``; returns a 6-tuple."""
    tau = t - sp[9]
    h = 0.5 * tau * tau
    return (
        sp[0] + tau * sp[3] + h * sp[6] + s[S_PE],
        sp[1] + tau * sp[4] + h * sp[7] + s[S_PE + 1],
        sp[2] + tau * sp[5] + h * sp[8] + s[S_PE + 2],
        sp[3] + tau * sp[6] + s[S_VE],
        sp[4] + tau * sp[7] + s[S_VE + 1],
        sp[5] + tau * sp[8] + s[S_VE + 2],
    )


@inner
def _robot(s, tg, ri):
    """Robot position and velocity: the target (ideal tracking) or the vehicle state."""
    if ri[L.RI_TRK_IDEAL] != 0:
        return tg
    return (s[S_PV], s[S_PV + 1], s[S_PV + 2], s[S_VV], s[S_VV + 1], s[S_VV + 2])


@inner
def _truth(s, t, sp, rp, ri, theta):
    """Handle and robot state, offset rate, cable force, tension and target at ``t``."""
    dd = gait_rate(t, s[S_VB], s[S_VB + 1], s[S_VB + 2], s[S_D], s[S_D + 1], s[S_D + 2],
                   rp, L.RP_SUBJECT)  # fmt: skip
    tg = _target(s, t, sp)
    r = _robot(s, tg, ri)
    x12 = (
        s[S_PB] + s[S_D], s[S_PB + 1] + s[S_D + 1], s[S_PB + 2] + s[S_D + 2],
        s[S_VB] + dd[0], s[S_VB + 1] + dd[1], s[S_VB + 2] + dd[2],
        r[0], r[1], r[2], r[3], r[4], r[5],
    )  # fmt: skip
    fx, fy, fz, ten = cable_force_of(x12, theta[TH_K_C], theta[TH_L_C])
    return x12, dd, (fx, fy, fz), ten, tg


@inner
def _deriv(s, t, sp, de, sub, rp, ri, theta):
    """Time derivative of the 21-state (module docstring)."""
    return _deriv_of(s, _truth(s, t, sp, rp, ri, theta), de, sub, rp, ri, theta)


@inner
def _deriv_of(s, truth, de, sub, rp, ri, theta):
    """:func:`_deriv` given ``truth = _truth(s, t, sp, rp, ri, theta)``."""
    _, dd, f, _, tg = truth
    uh = subject_force(s[S_VB], s[S_VB + 1], s[S_VB + 2], sub, rp, L.RP_SUBJECT)
    u9 = (0.0, 0.0, 0.0, uh[0], uh[1], uh[2], de[0], de[1], de[2])
    xb = (0.0, 0.0, 0.0, s[S_VB], s[S_VB + 1], s[S_VB + 2], 0.0, 0.0, 0.0,
          s[S_VE], s[S_VE + 1], s[S_VE + 2])  # fmt: skip
    ab = human_accel(xb, f, u9, theta)  # eqn:humanModel, on the body velocity
    ae = robot_accel(xb, (0.0, 0.0, 0.0), u9, theta)  # M_A v̇_e = −B_A v_e + δ
    if ri[L.RI_TRK_IDEAL] != 0:
        av = (0.0, 0.0, 0.0)  # the robot is the target; the vehicle state is not used
        vv = (0.0, 0.0, 0.0)
    else:
        kp, kv = rp[L.RP_KP], rp[L.RP_KV]
        cx = tg[3] + kp * (tg[0] - s[S_PV])
        cy = tg[4] + kp * (tg[1] - s[S_PV + 1])
        cz = tg[5] + kp * (tg[2] - s[S_PV + 2])
        sc = min(1.0, rp[L.RP_VMAX] / max(math.sqrt(cx * cx + cy * cy + cz * cz), _TINY))
        ax = kv * (sc * cx - s[S_VV])
        ay = kv * (sc * cy - s[S_VV + 1])
        az = kv * (sc * cz - s[S_VV + 2])
        sa = min(1.0, rp[L.RP_AMAX] / max(math.sqrt(ax * ax + ay * ay + az * az), _TINY))
        av = (sa * ax, sa * ay, sa * az)
        vv = (s[S_VV], s[S_VV + 1], s[S_VV + 2])
    return (
        s[S_VB], s[S_VB + 1], s[S_VB + 2], ab[0], ab[1], ab[2],
        vv[0], vv[1], vv[2], av[0], av[1], av[2],
        s[S_VE], s[S_VE + 1], s[S_VE + 2], ae[0], ae[1], ae[2],
        dd[0], dd[1], dd[2],
    )  # fmt: skip


@inner
def _later_stage(x, tau, args):
    """A later Runge–Kutta stage: the derivative at ``t + tau`` (inputs held over the step)."""
    t, sp, de, sub, rp, ri, theta = args
    return _deriv(x, t + tau, sp, de, sub, rp, ri, theta)


_rk_step = explicit_rk(_later_stage, n=N_S)


@inner
def _queue(msg, nq, stream, t, a0, a1, a2, a3, a4, a5):
    """Append one message to the step's queue ``msg``; returns the new length."""
    msg[nq, 0] = stream
    msg[nq, 1] = t
    msg[nq, 2] = a0
    msg[nq, 3] = a1
    msg[nq, 4] = a2
    msg[nq, 5] = a3
    msg[nq, 6] = a4
    msg[nq, 7] = a5
    return nq + 1


_load_state = unrolled_tuple("_load_state", "a, o", "a[o + {i}]", N_S)
_load_sp = unrolled_tuple("_load_sp", "a, o", "a[o + {i}]", 10)
_load_cue = unrolled_tuple("_load_cue", "a, o", "a[o + {i}]", 5)
_load_sums = unrolled_tuple("_load_sums", "a, o", "a[o + {i}]", N_SUMS)


@kernel
def run_one(
    j, k0, k1, x0, theta, ctheta, ntheta, ipar, goals, delta, rparams, riparams, par, est_par,
    est_state, streams, ns, out, noise, noff, win_start, dt, substeps, n_steps, rk_a, rk_b,
    record_every, rec_first, carry, icarry, counts, ring, avail, rbuf, s_final, acc, rec,
    smp, smp_c,
):  # fmt: skip
    """Simulate the steps ``k0 ≤ k < k1`` of run ``j`` (the arguments of
    :func:`run_realistic`)."""
    record = rec.shape[0] > 0
    keep_smp = smp_c.shape[0] > 0
    rp, ri = rparams[j], riparams[j]
    th = theta[j]  # the run's own row: b_H changes in place (human.b_h_steps)
    n_bh = ri[L.RI_N_B_H_STEPS]
    ct, nth = ctheta[j], ntheta[j]
    # the node's arrays (aeroguide.runtime.arrays), run j's rows, changed in place
    npar, nipar, nep, nes = par[j], ipar[j], est_par[j], est_state[j]
    nst, nns, nout, ngoals = streams[j], ns[j], out[j], goals[j]
    # the sensors (aeroguide.sensor_table.SENSORS): a ring of their last samples (long enough
    # for the latency, rows roff[q] ..), the value available to the node, the next sampling
    # and arrival steps
    roff = np.empty(L.N_SENSORS + 1, dtype=np.int64)
    ring_n = np.empty(L.N_SENSORS, dtype=np.int64)
    roff[0] = 0
    for q in range(L.N_SENSORS):
        ring_n[q] = ri[L.RI_LAT0 + q] // ri[L.RI_PER0 + q] + 1
        roff[q + 1] = roff[q] + ring_n[q]
    rg, av, cr, ic = ring[j], avail[j], carry[j], icarry[j]
    # per sensor (no divisions in the loop), count[q]: next sampling step, offset i·dim of
    # sample i in the noise and sample rows, ring slot it goes to, next arrival step, ring
    # slot it comes from
    count = counts[j]
    rb = rbuf[j, : reaction_steps(rp, L.RP_SUBJECT) + 1]  # the subject's reaction delay
    truth = np.empty(L.N_TRUTH)
    msg = np.empty((L.N_SENSORS, 8))  # messages of one step: stream, stamp, value
    de = (delta[j, 0], delta[j, 1], delta[j, 2])
    if k0 == 0:
        av[:] = 0.0  # entries past a sensor's dim stay 0
        count[:] = 0
        for q in range(L.N_SENSORS):
            count[q, 3] = ri[L.RI_LAT0 + q]
        s = (
            x0[j, 0], x0[j, 1], x0[j, 2], x0[j, 3], x0[j, 4], x0[j, 5],
            x0[j, 6], x0[j, 7], x0[j, 8], x0[j, 9], x0[j, 10], x0[j, 11],
            0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
            0.0, 0.0, 0.0,
        )  # fmt: skip
        # the set-point (p, v, a, t_k) the vehicle tracks; before the first: the initial state
        sp = (x0[j, 6], x0[j, 7], x0[j, 8], x0[j, 9], x0[j, 10], x0[j, 11], 0.0, 0.0, 0.0, 0.0)
        # Held values: the node's last output, subject perception.
        ua = (0.0, 0.0, 0.0)
        gam = (0.0, 0.0, 0.0)
        ve = (math.nan, math.nan, math.nan)
        state = 0.0
        gi = 0
        perception, sub = perception_start(rp, L.RP_SUBJECT)  # standing at t = 0
        next_bh = 0
        row = 0
        next_rec = rec_first
        next_tick = 0
    else:  # where the last segment stopped
        s = _load_state(cr, L.CR_S)
        sp = _load_sp(cr, L.CR_SP)
        ua = (cr[L.CR_UA], cr[L.CR_UA + 1], cr[L.CR_UA + 2])
        gam = (cr[L.CR_G], cr[L.CR_G + 1], cr[L.CR_G + 2])
        ve = (cr[L.CR_VE], cr[L.CR_VE + 1], cr[L.CR_VE + 2])
        state = cr[L.CR_STATE]
        gi = int(cr[L.CR_GOAL])
        o = L.CR_PERC
        perception = (cr[o], cr[o + 1], cr[o + 2] != 0.0, cr[o + 3])
        sub = _load_cue(cr, L.CR_CUE)
        next_bh = ic[L.CI_NEXT_BH]
        row = ic[L.CI_ROW]
        next_rec = ic[L.CI_NEXT_REC]
        next_tick = ic[L.CI_NEXT_TICK]
    # the running sums in registers (acc: zeros at the start, then the last segment's)
    sums = _load_sums(acc[j], L.RA_N)
    near, track, verr2 = acc[j, L.RA_NEAR], acc[j, L.RA_TRACK], acc[j, L.RA_VERR2]
    nve, gstop = acc[j, L.RA_NVE], acc[j, L.RA_GSTOP]
    for k in range(k0, k1):
        t = k * dt
        while next_bh < n_bh and t >= rp[L.RP_B_H_T + next_bh]:  # b_H from this step on
            th[TH_B_H0] = rp[L.RP_B_H_V + next_bh]
            th[TH_B_H0 + 4] = rp[L.RP_B_H_V + next_bh]
            next_bh += 1
        tr = _truth(s, t, sp, rp, ri, th)
        x12, _, f, ten, tg = tr
        # --- sensors, in stream order: sample on their ticks (true + bias + noise); the node
        # takes the samples that become available now (taken ``latency`` earlier), stamped
        # when taken (one call site of ingest: it is compiled into the loop once)
        for a in range(3):
            truth[TRUTH_F_ROBOT + a] = -f[a]
            truth[TRUTH_P_H + a] = x12[a]
            truth[TRUTH_V_H + a] = x12[3 + a]
            truth[TRUTH_P_R + a] = x12[6 + a]
            truth[TRUTH_V_R + a] = x12[9 + a]
        nq = 0
        for q in range(L.N_SENSORS):
            if k == count[q, 0]:  # a sample
                dim, o = L.SENSOR_DIM[q], count[q, 1]
                n0, s0, w = noff[j, q] + o, ri[L.RI_SMP0 + q] + o, roff[q] + count[q, 2]
                for a in range(dim):
                    v = truth[L.SENSOR_TRUTH[q, a]]
                    if L.SENSOR_NOISY[q] != 0:
                        v = v + noise[j, n0 + a]
                    rg[w, a] = v
                if keep_smp:
                    for a in range(dim):
                        smp[j, s0 + a] = rg[w, a]
                if k == 0:  # before t = 0 the system rested in its initial state
                    for a in range(dim):
                        av[q, a] = rg[w, a]
                count[q, 0] += ri[L.RI_PER0 + q]
                count[q, 1] = o + dim
                count[q, 2] = 0 if count[q, 2] + 1 == ring_n[q] else count[q, 2] + 1
            if k == count[q, 3]:  # an arrival: the sample taken at k − latency
                r = roff[q] + count[q, 4]
                for a in range(L.SENSOR_DIM[q]):
                    av[q, a] = rg[r, a]
                if ri[L.RI_FED0 + q] != 0:
                    nq = _queue(msg, nq, q, (k - ri[L.RI_LAT0 + q]) * dt, av[q, 0], av[q, 1],
                                av[q, 2], av[q, 3], av[q, 4], av[q, 5])  # fmt: skip
                count[q, 3] += ri[L.RI_PER0 + q]
                count[q, 4] = 0 if count[q, 4] + 1 == ring_n[q] else count[q, 4] + 1
        for q in range(nq):
            ingest(nst, nns, npar, nipar, nes, nep, int(msg[q, 0]), msg[q, 1], msg[q, 2],
                   msg[q, 3], msg[q, 4], msg[q, 5], msg[q, 6], msg[q, 7])  # fmt: skip
        # --- control tick: the node's set-point
        tr_k = tr  # the truth the first Runge–Kutta stage reads: this one, unless sp changes
        if k == next_tick:
            next_tick += substeps
            node_step(nst, nns, npar, nipar, ngoals, ct, nth, t, nout)
            if math.isfinite(nout[NL.O_P0]):  # IDLE before any odometry: NaN, keep the last
                sp = (
                    nout[NL.O_P0], nout[NL.O_P0 + 1], nout[NL.O_P0 + 2],
                    nout[NL.O_V0], nout[NL.O_V0 + 1], nout[NL.O_V0 + 2],
                    nout[NL.O_A0], nout[NL.O_A0 + 1], nout[NL.O_A0 + 2], t,
                )  # fmt: skip
                tr_k = _truth(s, t, sp, rp, ri, th)
            ua = (nout[NL.O_U0], nout[NL.O_U0 + 1], nout[NL.O_U0 + 2])
            gam = (nout[NL.O_G0], nout[NL.O_G0 + 1], nout[NL.O_G0 + 2])
            ve = (nout[NL.O_VH0], nout[NL.O_VH0 + 1], nout[NL.O_VH0 + 2])
            gi = int(nout[NL.O_GOAL_INDEX])
            state = nout[NL.O_STATE]
            if keep_smp:
                i = k // substeps
                ws = NL.SC_VAL0
                for a in range(3):
                    smp_c[j, i, L.SC_G + a] = gam[a]
                    smp_c[j, i, L.SC_UA + a] = ua[a]
                    smp_c[j, i, L.SC_VE + a] = ve[a]
                    smp_c[j, i, L.SC_PREF + a] = nout[NL.O_P0 + a]
                    smp_c[j, i, L.SC_VREF + a] = nout[NL.O_V0 + a]
                    smp_c[j, i, L.SC_AREF + a] = nout[NL.O_A0 + a]
                    smp_c[j, i, L.SC_FM + a] = nst[NL.WRENCH, ws + a]
                smp_c[j, i, L.SC_GOAL] = gi
                smp_c[j, i, L.SC_STATE] = state
                adaptation_row(nns, nout, smp_c[j, i, L.SC_AD : L.SC_AD_END])
        # --- subject: perceives the delayed felt planar force (aeroguide.realism.subject_model)
        g_prev = sub[2]
        perception, sub, osc = perceive(rb, k, f[0], f[1], s[S_VB], s[S_VB + 1], perception,
                                        rp, L.RP_SUBJECT)  # fmt: skip
        # --- record and metrics
        if record and (k == next_rec or k == n_steps):
            rec[j, row, L.RR_T] = t
            for a in range(3):
                rec[j, row, L.RR_PH + a] = x12[a]
                rec[j, row, L.RR_VH + a] = x12[3 + a]
                rec[j, row, L.RR_PV + a] = x12[6 + a]
                rec[j, row, L.RR_VV + a] = x12[9 + a]
                rec[j, row, L.RR_PREF + a] = tg[a] - s[S_PE + a]
                rec[j, row, L.RR_VREF + a] = tg[3 + a] - s[S_VE + a]
                rec[j, row, L.RR_UA + a] = ua[a]
                rec[j, row, L.RR_G + a] = gam[a]
                rec[j, row, L.RR_F + a] = f[a]
                rec[j, row, L.RR_VE + a] = ve[a]
            for q in range(L.N_SENSORS):
                c0 = L.MEAS_OFFSET[q]
                if c0 >= 0:
                    for a in range(L.SENSOR_DIM[q]):
                        rec[j, row, L.RR_MEAS0 + c0 + a] = av[q, a]
            uh = subject_force(s[S_VB], s[S_VB + 1], s[S_VB + 2], sub, rp, L.RP_SUBJECT)
            for a in range(3):
                rec[j, row, L.RR_UH + a] = uh[a]
            rec[j, row, L.RR_TEN] = ten
            rec[j, row, L.RR_DB] = sub[3]
            rec[j, row, L.RR_VT] = sub[4]
            rec[j, row, L.RR_GATE] = sub[2]
            rec[j, row, L.RR_OSC] = osc
            rec[j, row, L.RR_EST] = nns[NL.NS_EST_STATUS]
            rec[j, row, L.RR_GOAL] = gi
            rec[j, row, L.RR_STATE] = state
            rec[j, row, L.RR_B_H] = th[TH_B_H0]
            rec[j, row, L.RR_B_H_EST] = nout[NL.O_B_H_EST]
            rec[j, row, L.RR_B_H_SD] = nout[NL.O_B_H_SD]
            rec[j, row, L.RR_B_A] = nout[NL.O_B_A] if nipar[NL.IP_ADAPT] != 0 else nth[TH_B_A0]
            rec[j, row, L.RR_TANK] = nout[NL.O_TANK]
            row += 1
            next_rec += record_every
        if k >= win_start[j]:  # the metrics table's sums, then the realistic ones
            terms = sample_terms(x12[3], x12[4], f[0], f[1], gam[0], gam[1], ten)
            sums = add_terms(sums, terms)
            near += 1.0 if terms[3] < rp[L.RP_FNEAR] else 0.0
            tx = x12[6] - tg[0]
            ty = x12[7] - tg[1]
            tz = x12[8] - tg[2]
            track += math.sqrt(tx * tx + ty * ty + tz * tz)
            if math.isfinite(ve[0]) and math.isfinite(ve[1]):
                vx = ve[0] - x12[3]
                vy = ve[1] - x12[4]
                verr2 += vx * vx + vy * vy
                nve += 1.0
            gstop += gate_stop(g_prev, sub, rp, L.RP_SUBJECT)
        if k < n_steps:
            k1s = _deriv_of(s, tr_k, de, sub, rp, ri, th)
            s = _rk_step(s, k1s, dt, rk_a, rk_b, (t, sp, de, sub, rp, ri, th))
    store_sums(acc, j, L.RA_N, sums)
    acc[j, L.RA_NEAR], acc[j, L.RA_TRACK], acc[j, L.RA_VERR2] = near, track, verr2
    acc[j, L.RA_NVE], acc[j, L.RA_GSTOP] = nve, gstop
    if k1 > n_steps:  # the run's end
        r6 = _robot(s, _target(s, n_steps * dt, sp), ri)
        for i in range(L.N_S):
            s_final[j, i] = s[i]
        for a in range(6):  # the robot as simulated (with ideal tracking: the target)
            s_final[j, S_PV + a] = r6[a]
        return
    for i in range(L.N_S):  # carried to the next segment
        cr[L.CR_S + i] = s[i]
    for i in range(10):
        cr[L.CR_SP + i] = sp[i]
    for a in range(3):
        cr[L.CR_UA + a] = ua[a]
        cr[L.CR_G + a] = gam[a]
        cr[L.CR_VE + a] = ve[a]
    cr[L.CR_STATE] = state
    cr[L.CR_GOAL] = gi
    cr[L.CR_PERC] = perception[0]
    cr[L.CR_PERC + 1] = perception[1]
    cr[L.CR_PERC + 2] = 1.0 if perception[2] else 0.0
    cr[L.CR_PERC + 3] = perception[3]
    for i in range(5):
        cr[L.CR_CUE + i] = sub[i]
    ic[L.CI_NEXT_BH] = next_bh
    ic[L.CI_ROW] = row
    ic[L.CI_NEXT_REC] = next_rec
    ic[L.CI_NEXT_TICK] = next_tick


@parallel_kernel
def run_realistic(
    k0, k1, x0, theta, ctheta, ntheta, ipar, goals, delta, rparams, riparams, par, est_par,
    est_state, streams, ns, out, noise, noff, win_start, dt, substeps, n_steps, rk_a, rk_b,
    record_every, rec_first, carry, icarry, counts, ring, avail, rbuf, s_final, acc, rec,
    smp, smp_c,
):  # fmt: skip
    """Simulate the steps ``k0 ≤ k < k1`` of independent runs ``j`` in parallel threads
    (module docstring); a run is its segments in order, ``k0 = 0`` first, ``k1 = n_steps +
    1`` last, each segment going on from the state the previous one carried.

    Parameters
    ----------
    k0, k1 : int
        The segment of steps.
    x0 : array, shape (m, 12)
        Initial ``[p_H, v_H, p_R, v_R]``; the body starts at the handle (``d = 0``), the
        vehicle at the robot.
    theta : array, shape (m, N_THETA)
        Plant parameters (with the subject's mass and damping); a run's planar b_H changes
        in place at its ``human.b_h_steps``.
    ctheta, ntheta, ipar : arrays, shape (m, N_CTHETA), (m, N_THETA), (m, N_IPAR) int64
        The node's law and admittance parameters and its codes and flags (the law code among
        them) (:func:`aeroguide.runtime.arrays.pack` of the scenario passed in).
    goals : array, shape (m, g, 3)
        The node's goals (:func:`aeroguide.runtime.config.pack_goals`, zero-padded).
    delta : array, shape (m, 3)
        Robot model error δ [N] (module docstring).
    rparams, riparams : arrays, shape (m, L.N_RP), (m, L.N_RI) int64
        Realism parameters: real ones (``RP_*``), periods, latencies and flags (``RI_*``).
    par, est_par, est_state, streams, ns, out : arrays, shapes (m, N_PAR), (m, p), (m, q),
        (m, N_STREAMS, N_SC), (m, N_NS), (m, N_OUT)
        The node of each run (:mod:`aeroguide.runtime.arrays`, zero-padded rows), armed;
        changed in place (the node's final state and counters).
    noise, noff : arrays, shapes (m, n), (m, N_SENSORS) int64
        Bias plus white noise of the segment's samples of every modelled sensor, flat:
        sample ``i`` of sensor ``q`` (taken at step ``i · period``) at ``noff[j, q] + i ·
        SENSOR_DIM[q]``.
    win_start : int array, shape (m,)
    dt : float; substeps, n_steps : int
        Physics step [s], steps per control period, number of steps.
    rk_a, rk_b : integrator tableau (:func:`aeroguide.sim.kernel.tableau`).
    record_every, rec_first : int
        Record the steps ``rec_first + i · record_every`` and the last one.
    carry, icarry, counts, ring, avail, rbuf : arrays, shapes (m, L.N_CR), (m, L.N_CI),
        (m, N_SENSORS, 5), (m, r, MAX_VALUE), (m, N_SENSORS, MAX_VALUE), (m, b, 2)
        Work arrays, what a segment carries to the next: the held values (``CR_*``), the
        counters (``CI_*``), each sensor's counters, its ring of samples (``latency //
        period + 1`` rows each, in sensor order), the value available to the node, and the
        subject's reaction delay buffer (``reaction_steps + 1`` rows).
    s_final : array, shape (m, 21); acc : array, shape (m, L.N_RA); rec : (m_rec, n_rec, L.N_RR)
        Outputs (``s_final``'s vehicle slots: the robot as simulated); ``m_rec = 0`` records
        nothing.
    smp, smp_c : arrays, shape (m_s, n), (m_s, n_c, L.N_SC)
        Outputs: every sample of every sensor as taken (``true + bias + noise``, before
        latency; flat, sample ``i`` of sensor ``q`` at ``riparams[j, RI_SMP0 + q] + i ·
        SENSOR_DIM[q]``) and the node's output at every control tick (``SC_*``); ``m_s = 0``
        keeps none.
    """
    for j in prange(x0.shape[0]):
        # np.int64: the prange index may be unsigned; one specialisation of run_one
        run_one(
            np.int64(j), k0, k1, x0, theta, ctheta, ntheta, ipar, goals, delta, rparams,
            riparams, par, est_par, est_state, streams, ns, out, noise, noff, win_start, dt,
            substeps, n_steps, rk_a, rk_b, record_every, rec_first, carry, icarry, counts,
            ring, avail, rbuf, s_final, acc, rec, smp, smp_c,
        )  # fmt: skip
