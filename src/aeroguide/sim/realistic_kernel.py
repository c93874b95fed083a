"""The compiled realistic loop: sensors, estimator, admittance filter, tracking, subject.

Same patterns as :mod:`aeroguide.sim.kernel`: the continuous state is a tuple in registers, the
equations are the inlined model functions (:func:`~aeroguide.model.cable.cable_force_of`,
:func:`~aeroguide.model.human.human_accel`, :func:`~aeroguide.model.robot.robot_accel`,
:func:`~aeroguide.control.guidance.guidance_law`, the estimators' ``*_update``), arrays are
indexed element-wise, and nothing calls back into Python. Runs are independent and go to
threads (``prange``), so a batch is deterministic.

Continuous state (21-tuple, offsets ``S_*``): body position and velocity ``p_B, v_B``, vehicle
``p_V, v_V``, admittance reference ``p_ref, v_ref`` and the handle offset ``d``
(:mod:`aeroguide.realism.subject`). The handle is ``p_H = p_B + d``; the cable
(``eqn:cableForce``) joins the handle and the vehicle (or the reference, with ideal tracking).

Per physics step ``k`` (time ``t_k = k dt``), in order: the true cable force at the sample;
every sensor whose tick it is samples (``true + bias + noise``) into its latency buffer and the
available (delayed, held) values are read; a newly available handle sample is fed to the
velocity estimator with its own time stamp; the subject perceives the delayed felt force; at
control ticks the guidance law reads ``y = [p_R measured, v_H estimated]``; the sample is
recorded and the metrics summed; then one Runge–Kutta step of the continuous state with the
held inputs (the admittance filter ``eqn:admittance`` driven by the measured force, the law's
u_A and the model error δ).
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from aeroguide._jit import inner, kernel, parallel_kernel
from aeroguide.control.guidance import guidance_law
from aeroguide.control.waypoints import advance_goal
from aeroguide.estimation.finite_difference import fd_init, fd_update
from aeroguide.estimation.kalman import kalman_init, kalman_update
from aeroguide.estimation.savgol import savgol_init, savgol_update
from aeroguide.model.cable import cable_force_of
from aeroguide.model.human import human_accel
from aeroguide.model.layout import TH_K_C, TH_L_C
from aeroguide.model.robot import robot_accel
from aeroguide.sim import realistic_layout as L
from aeroguide.sim.realistic_layout import S_D, S_PB, S_PREF, S_PV, S_VB, S_VREF, S_VV

_TINY = 1e-12


@inner
def _axpy21(x, h, k):
    return (
        x[0] + h * k[0], x[1] + h * k[1], x[2] + h * k[2], x[3] + h * k[3], x[4] + h * k[4],
        x[5] + h * k[5], x[6] + h * k[6], x[7] + h * k[7], x[8] + h * k[8], x[9] + h * k[9],
        x[10] + h * k[10], x[11] + h * k[11], x[12] + h * k[12], x[13] + h * k[13],
        x[14] + h * k[14], x[15] + h * k[15], x[16] + h * k[16], x[17] + h * k[17],
        x[18] + h * k[18], x[19] + h * k[19], x[20] + h * k[20],
    )  # fmt: skip


@inner
def _truth(s, t, rp, theta):
    """Handle position/velocity, effective robot state, cable force and tension at ``t``."""
    sn = rp[L.RP_ALPHA] * math.sin(rp[L.RP_OMEGA] * t + rp[L.RP_PHASE])
    il = rp[L.RP_LEAK]
    dd = (sn * s[S_VB] - il * s[S_D], sn * s[S_VB + 1] - il * s[S_D + 1],
          sn * s[S_VB + 2] - il * s[S_D + 2])  # fmt: skip
    c = rp[L.RP_TRK_IDEAL]
    x12 = (
        s[S_PB] + s[S_D], s[S_PB + 1] + s[S_D + 1], s[S_PB + 2] + s[S_D + 2],
        s[S_VB] + dd[0], s[S_VB + 1] + dd[1], s[S_VB + 2] + dd[2],
        s[S_PV] + c * (s[S_PREF] - s[S_PV]), s[S_PV + 1] + c * (s[S_PREF + 1] - s[S_PV + 1]),
        s[S_PV + 2] + c * (s[S_PREF + 2] - s[S_PV + 2]),
        s[S_VV] + c * (s[S_VREF] - s[S_VV]), s[S_VV + 1] + c * (s[S_VREF + 1] - s[S_VV + 1]),
        s[S_VV + 2] + c * (s[S_VREF + 2] - s[S_VV + 2]),
    )  # fmt: skip
    fx, fy, fz, ten = cable_force_of(x12, theta[TH_K_C], theta[TH_L_C])
    return x12, dd, (fx, fy, fz), ten


@inner
def _subject_force(s, sub, rp):
    """``u_H`` [N] for body velocity ``s[S_VB:]`` and the held perception ``sub``."""
    vx, vy, vz = s[S_VB], s[S_VB + 1], s[S_VB + 2]
    ex, ey, g, db, vt = sub
    speed = math.sqrt(vx * vx + vy * vy)
    r = rp[L.RP_REACTIVE]
    keep = g * rp[L.RP_KKEEP] * (vt - speed)
    damp = (1.0 - g) * rp[L.RP_KSTOP] + db
    return (
        rp[L.RP_UI0] + r * (keep * ex - damp * vx),
        rp[L.RP_UI0 + 1] + r * (keep * ey - damp * vy),
        rp[L.RP_UI0 + 2] - r * damp * vz,
    )


@inner
def _deriv(s, t, fm, ua, de, sub, rp, theta):
    """Time derivative of the 21-state (module docstring), the cable force and tension."""
    x12, dd, f, ten = _truth(s, t, rp, theta)
    uh = _subject_force(s, sub, rp)
    u9 = (ua[0], ua[1], ua[2], uh[0], uh[1], uh[2], de[0], de[1], de[2])
    xb = (0.0, 0.0, 0.0, s[S_VB], s[S_VB + 1], s[S_VB + 2], 0.0, 0.0, 0.0,
          s[S_VREF], s[S_VREF + 1], s[S_VREF + 2])  # fmt: skip
    ab = human_accel(xb, f, u9, theta)  # eqn:humanModel, on the body velocity
    ar = robot_accel(xb, fm, u9, theta)  # eqn:admittance, from the measured force
    kp, kv = rp[L.RP_KP], rp[L.RP_KV]
    cx = s[S_VREF] + kp * (s[S_PREF] - s[S_PV])
    cy = s[S_VREF + 1] + kp * (s[S_PREF + 1] - s[S_PV + 1])
    cz = s[S_VREF + 2] + kp * (s[S_PREF + 2] - s[S_PV + 2])
    sc = min(1.0, rp[L.RP_VMAX] / max(math.sqrt(cx * cx + cy * cy + cz * cz), _TINY))
    ax = kv * (sc * cx - s[S_VV])
    ay = kv * (sc * cy - s[S_VV + 1])
    az = kv * (sc * cz - s[S_VV + 2])
    sa = min(1.0, rp[L.RP_AMAX] / max(math.sqrt(ax * ax + ay * ay + az * az), _TINY))
    k = (
        s[S_VB], s[S_VB + 1], s[S_VB + 2], ab[0], ab[1], ab[2],
        s[S_VV], s[S_VV + 1], s[S_VV + 2], sa * ax, sa * ay, sa * az,
        s[S_VREF], s[S_VREF + 1], s[S_VREF + 2], ar[0], ar[1], ar[2],
        dd[0], dd[1], dd[2],
    )  # fmt: skip
    return k, f, ten, uh, x12


@inner
def _rk(s, t, dt, rk_a, rk_b, fm, ua, de, sub, rp, theta):
    k, _, _, _, _ = _deriv(s, t, fm, ua, de, sub, rp, theta)
    s_next = _axpy21(s, rk_b[0] * dt, k)
    for st in range(1, rk_b.shape[0]):
        st_x = _axpy21(s, rk_a[st] * dt, k)
        k, _, _, _, _ = _deriv(st_x, t + rk_a[st] * dt, fm, ua, de, sub, rp, theta)
        s_next = _axpy21(s_next, rk_b[st] * dt, k)
    return s_next


@kernel
def run_one(
    j, x0, theta, ctheta, goals, n_goals, radius, delta, rparams, est_par, n_est_par,
    noise_f, noise_m, noise_p, win_start, dt, substeps, n_steps, rk_a, rk_b, record_every,
    s_final, acc, rec, smp_f, smp_m, smp_p, smp_c,
):  # fmt: skip
    """Simulate run ``j`` (the arguments of :func:`run_realistic`)."""
    record = rec.shape[0] > 0
    keep_smp = smp_f.shape[0] > 0
    rp = rparams[j]
    th = theta[j]
    ct = ctheta[j]
    pf, lf = int(rp[L.RP_F_PER]), int(rp[L.RP_F_LAT])
    pm, lm = int(rp[L.RP_M_PER]), int(rp[L.RP_M_LAT])
    pp, lp = int(rp[L.RP_P_PER]), int(rp[L.RP_P_LAT])
    lr = int(rp[L.RP_REACT])
    code = int(rp[L.RP_EST])
    epar = np.empty(n_est_par[j])
    for i in range(n_est_par[j]):
        epar[i] = est_par[j, i]
    if code == 1:
        est = savgol_init(epar)
    elif code == 3:
        est = kalman_init(epar)
    else:
        est = fd_init(epar)
    z = np.empty(3)
    vout = np.empty(3)
    fbuf = np.empty((lf + 1, 3))
    mbuf = np.empty((lm + 1, 3))
    pbuf = np.empty((lp + 1, 6))
    rbuf = np.empty((lr + 1, 2))
    s = (
        x0[j, 0], x0[j, 1], x0[j, 2], x0[j, 3], x0[j, 4], x0[j, 5],
        x0[j, 6], x0[j, 7], x0[j, 8], x0[j, 9], x0[j, 10], x0[j, 11],
        x0[j, 6], x0[j, 7], x0[j, 8], x0[j, 9], x0[j, 10], x0[j, 11],
        0.0, 0.0, 0.0,
    )  # fmt: skip
    de = (delta[j, 0], delta[j, 1], delta[j, 2])
    # Held values: sensor samples, law outputs, subject perception.
    hf = (0.0, 0.0, 0.0)
    hm = (0.0, 0.0, 0.0)
    hp = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    ua = (0.0, 0.0, 0.0)
    gam = (0.0, 0.0, 0.0)
    ve = (0.0, 0.0, 0.0)
    sub = (0.0, 0.0, 0.0, 0.0, rp[L.RP_VT])
    oral = 0.0  # the oral feedback's correction of the commanded speed [m/s]
    mean_f = 0.0
    walking = False  # the subject stands at t = 0 and walks once it feels a pull
    var_f = 0.0
    status = 2
    gi = 0
    row = 0
    next_rec = 0
    for k in range(n_steps + 1):
        t = k * dt
        x12, _, f, ten = _truth(s, t, rp, th)
        # --- sensors: sample on their ticks, write the held value, read the delayed one
        if k % pf == 0:
            i = k // pf
            hf = (-f[0] + noise_f[j, i, 0], -f[1] + noise_f[j, i, 1],
                  -f[2] + noise_f[j, i, 2])  # fmt: skip
            if keep_smp:
                for a in range(3):
                    smp_f[j, i, a] = hf[a]
        if k % pm == 0:
            i = k // pm
            hm = (x12[0] + noise_m[j, i, 0], x12[1] + noise_m[j, i, 1],
                  x12[2] + noise_m[j, i, 2])  # fmt: skip
            if keep_smp:
                for a in range(3):
                    smp_m[j, i, a] = hm[a]
        if k % pp == 0:
            i = k // pp
            hp = (x12[6] + noise_p[j, i, 0], x12[7] + noise_p[j, i, 1],
                  x12[8] + noise_p[j, i, 2], x12[9] + noise_p[j, i, 3],
                  x12[10] + noise_p[j, i, 4], x12[11] + noise_p[j, i, 5])  # fmt: skip
            if keep_smp:
                for a in range(6):
                    smp_p[j, i, a] = hp[a]
        if k == 0:  # before t = 0 the system rested in its initial state
            for q in range(lf + 1):
                for a in range(3):
                    fbuf[q, a] = hf[a]
            for q in range(lm + 1):
                for a in range(3):
                    mbuf[q, a] = hm[a]
            for q in range(lp + 1):
                for a in range(6):
                    pbuf[q, a] = hp[a]
            for q in range(lr + 1):
                rbuf[q, 0] = f[0]
                rbuf[q, 1] = f[1]
        w = k % (lf + 1)
        r = (k + 1) % (lf + 1)  # slot of step k − latency
        for a in range(3):
            fbuf[w, a] = hf[a]
        fa = (fbuf[r, 0], fbuf[r, 1], fbuf[r, 2])
        w = k % (lm + 1)
        r = (k + 1) % (lm + 1)
        for a in range(3):
            mbuf[w, a] = hm[a]
        ma = (mbuf[r, 0], mbuf[r, 1], mbuf[r, 2])
        w = k % (lp + 1)
        r = (k + 1) % (lp + 1)
        for a in range(6):
            pbuf[w, a] = hp[a]
        pa = (pbuf[r, 0], pbuf[r, 1], pbuf[r, 2], pbuf[r, 3], pbuf[r, 4], pbuf[r, 5])
        # --- velocity estimator: a handle sample becomes available
        if k >= lm and (k - lm) % pm == 0 and code != 0:
            for a in range(3):
                z[a] = ma[a]
            ts = (k - lm) * dt
            if code == 1:
                status = savgol_update(est, epar, z, ts, vout)
            elif code == 2:
                status = fd_update(est, epar, z, ts, vout)
            else:
                status = kalman_update(est, epar, z, ts, vout)
            if math.isfinite(vout[0]) and math.isfinite(vout[1]) and math.isfinite(vout[2]):
                ve = (vout[0], vout[1], vout[2])
        # --- subject: delayed felt planar force, cue gate, oscillation detector
        w = k % (lr + 1)
        r = (k + 1) % (lr + 1)
        rbuf[w, 0] = f[0]
        rbuf[w, 1] = f[1]
        px, py = rbuf[r, 0], rbuf[r, 1]
        fn = math.sqrt(px * px + py * py)
        if k == 0:  # before t = 0 the subject felt the initial force, steadily
            mean_f = fn
        beta = rp[L.RP_OSCBETA]
        mean_f += beta * (fn - mean_f)
        var_f += beta * ((fn - mean_f) * (fn - mean_f) - var_f)
        osc = math.sqrt(max(var_f, 0.0))
        o = min(1.0, osc / rp[L.RP_OSCREF])
        # stop/go decision with hysteresis: stop below f_perceive, walk again above f_follow
        if walking and fn < rp[L.RP_FPER]:
            walking = False
        elif not walking and fn > rp[L.RP_FFOL]:
            walking = True
        g = 1.0 if walking else 0.0
        # oral feedback on the average speed: integral action on the commanded speed
        v_bar = rp[L.RP_VT]
        speed_b = math.sqrt(s[S_VB] * s[S_VB] + s[S_VB + 1] * s[S_VB + 1])
        oral = min(max(oral + rp[L.RP_ORAL] * (v_bar - speed_b), -v_bar), v_bar)
        inv = 1.0 / max(fn, _TINY)
        sub = (
            px * inv,
            py * inv,
            g,
            rp[L.RP_DBMAX] * o,
            (v_bar + oral) * (1.0 - rp[L.RP_SLOW] * o),
        )
        # --- control tick: goal and guidance law on measurements and estimates
        if k % substeps == 0:
            gi = advance_goal(ma[0], ma[1], goals[j, gi, 0], goals[j, gi, 1], gi,
                              n_goals[j] - 1, radius[j])  # fmt: skip
            if code == 0:
                ve = (x12[3], x12[4], x12[5])
            y = (pa[0], pa[1], pa[2], ve[0], ve[1], ve[2])
            gam, ua = guidance_law(y, goals[j, gi, 0], goals[j, gi, 1], ct)
            if keep_smp:
                i = k // substeps
                for a in range(3):
                    smp_c[j, i, L.SC_G + a] = gam[a]
                    smp_c[j, i, L.SC_UA + a] = ua[a]
                    smp_c[j, i, L.SC_VE + a] = ve[a]
                    smp_c[j, i, L.SC_PREF + a] = s[S_PREF + a]
                    smp_c[j, i, L.SC_VREF + a] = s[S_VREF + a]
                    smp_c[j, i, L.SC_FM + a] = fa[a]
                smp_c[j, i, L.SC_GOAL] = gi
        # --- record and metrics
        if record and (k == next_rec or k == n_steps):
            rec[j, row, L.RR_T] = t
            for a in range(3):
                rec[j, row, L.RR_PH + a] = x12[a]
                rec[j, row, L.RR_VH + a] = x12[3 + a]
                rec[j, row, L.RR_PV + a] = s[S_PV + a]
                rec[j, row, L.RR_VV + a] = s[S_VV + a]
                rec[j, row, L.RR_PREF + a] = s[S_PREF + a]
                rec[j, row, L.RR_VREF + a] = s[S_VREF + a]
                rec[j, row, L.RR_UA + a] = ua[a]
                rec[j, row, L.RR_G + a] = gam[a]
                rec[j, row, L.RR_F + a] = f[a]
                rec[j, row, L.RR_FM + a] = fa[a]
                rec[j, row, L.RR_MH + a] = ma[a]
                rec[j, row, L.RR_MP + a] = pa[a]
                rec[j, row, L.RR_MV + a] = pa[3 + a]
                rec[j, row, L.RR_VE + a] = ve[a]
            uh = _subject_force(s, sub, rp)
            for a in range(3):
                rec[j, row, L.RR_UH + a] = uh[a]
            rec[j, row, L.RR_TEN] = ten
            rec[j, row, L.RR_DB] = sub[3]
            rec[j, row, L.RR_VT] = sub[4]
            rec[j, row, L.RR_GATE] = sub[2]
            rec[j, row, L.RR_OSC] = osc
            rec[j, row, L.RR_EST] = status
            rec[j, row, L.RR_GOAL] = gi
            row += 1
            next_rec += record_every
        if k >= win_start[j]:
            sp2 = x12[3] * x12[3] + x12[4] * x12[4]
            fxy = math.sqrt(f[0] * f[0] + f[1] * f[1])
            ex = gam[0] - f[0]
            ey = gam[1] - f[1]
            e2 = ex * ex + ey * ey
            tx = s[S_PV] - s[S_PREF]
            ty = s[S_PV + 1] - s[S_PREF + 1]
            tz = s[S_PV + 2] - s[S_PREF + 2]
            vx = ve[0] - x12[3]
            vy = ve[1] - x12[4]
            acc[j, L.RA_N] += 1.0
            acc[j, L.RA_SPEED] += math.sqrt(sp2)
            acc[j, L.RA_SPEED2] += sp2
            acc[j, L.RA_FORCE] += fxy
            acc[j, L.RA_ERR] += math.sqrt(e2)
            acc[j, L.RA_ERR2] += e2
            acc[j, L.RA_SLACK] += ten == 0.0
            acc[j, L.RA_NEAR] += fxy < rp[L.RP_FNEAR]
            acc[j, L.RA_TRACK] += math.sqrt(tx * tx + ty * ty + tz * tz)
            acc[j, L.RA_VERR2] += vx * vx + vy * vy
        if k < n_steps:
            fm = (-fa[0], -fa[1], -fa[2])  # force on the human as the sensor reports it
            s = _rk(s, t, dt, rk_a, rk_b, fm, ua, de, sub, rp, th)
    for i in range(L.N_S):
        s_final[j, i] = s[i]


@parallel_kernel
def run_realistic(
    x0, theta, ctheta, goals, n_goals, radius, delta, rparams, est_par, n_est_par,
    noise_f, noise_m, noise_p, win_start, dt, substeps, n_steps, rk_a, rk_b, record_every,
    s_final, acc, rec, smp_f, smp_m, smp_p, smp_c,
):  # fmt: skip
    """Simulate independent runs ``j`` in parallel threads (module docstring).

    Parameters
    ----------
    x0 : array, shape (m, 12)
        Initial ``[p_H, v_H, p_R, v_R]``; the body starts at the handle (``d = 0``), vehicle
        and reference at the robot.
    theta, ctheta : arrays, shape (m, 32), (m, 13)
        Plant (subject mass and damping) and controller parameters.
    goals, n_goals, radius : goals per run (as :func:`aeroguide.sim.kernel.run_block`).
    delta : array, shape (m, 3)
        Robot model error δ [N] added to the admittance input.
    rparams : array, shape (m, L.N_RP)
        Realism parameters (``RP_*``).
    est_par : array, shape (m, p); n_est_par : int array, shape (m,)
        Estimator parameter vectors, ``n_est_par[j]`` valid entries.
    noise_f, noise_m, noise_p : arrays, shape (m, n, 3), (m, n, 3), (m, n, 6)
        Bias plus white noise of every sample of the force, handle and pose sensors.
    win_start : int array, shape (m,)
    dt : float; substeps, n_steps : int
        Physics step [s], steps per control period, number of steps.
    rk_a, rk_b : integrator tableau (:func:`aeroguide.sim.kernel.tableau`).
    record_every : int
    s_final : array, shape (m, 21); acc : array, shape (m, L.N_RA); rec : (m_rec, n_rec, L.N_RR)
        Outputs; ``m_rec = 0`` records nothing.
    smp_f, smp_m, smp_p, smp_c : arrays, shape (m_s, n_f, 3), (m_s, n_m, 3), (m_s, n_p, 6),
        (m_s, n_c, L.N_SC)
        Outputs: every force, handle and pose sample as taken (``true + bias + noise``, before
        latency) and the law's outputs at every control tick (``SC_*``); ``m_s = 0`` keeps none.
    """
    for j in prange(x0.shape[0]):
        # np.int64: the prange index may be unsigned; one specialisation of run_one
        run_one(
            np.int64(j), x0, theta, ctheta, goals, n_goals, radius, delta, rparams, est_par,
            n_est_par, noise_f, noise_m, noise_p, win_start, dt, substeps, n_steps, rk_a, rk_b,
            record_every, s_final, acc, rec, smp_f, smp_m, smp_p, smp_c,
        )  # fmt: skip
