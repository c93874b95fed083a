"""The compiled closed loop: plant, cable, guidance law and saturation in one numba loop.

Nothing here calls back into Python per step: the state, the held input and every scratch
buffer live in preallocated arrays, so the cost per step is that of the arithmetic. The loop
is shared by the single-run and the batch simulators.

Time grid: physics step ``dt``; the law is sampled every ``substeps`` steps and held
(zero-order hold), or, in continuous mode, evaluated inside every integrator stage. Goals
advance on arrival at control ticks. Samples ``k = 0..N`` are taken at ``t_k = k·dt`` before
the step from ``t_k``; the last one is the final state.
"""

from __future__ import annotations

import numpy as np
from numba import prange

from aeroguide._jit import inner, kernel, parallel_kernel
from aeroguide.control.guidance import guidance_into
from aeroguide.control.waypoints import advance_goal
from aeroguide.model.cable import cable_force_into
from aeroguide.model.layout import TH_K_C, TH_L_C
from aeroguide.model.system import plant_rhs_into
from aeroguide.state import I_DELTA, I_PR, I_UH, I_VH, I_Y_PR, I_Y_VH, NU, NX, NY

EULER, RK2, RK4 = 0, 1, 2
METHOD_CODES = {"euler": EULER, "rk2": RK2, "rk4": RK4}
METHOD_ORDER = {"euler": 1, "rk2": 2, "rk4": 4}

# Columns of a recorded sample row: first column of each block, then the blocks as slices.
REC_T = 0  # time [s]
REC_X0 = 1  # state, 12 columns
REC_U0 = 13  # applied admittance input u_A [N], 3 columns
REC_G0 = 16  # saturated robot-state law γ [N], 3 columns
REC_F0 = 19  # cable force on the human f_c [N], 3 columns
REC_TENSION = 22  # cable tension t_c [N]
REC_GOAL = 23  # index of the goal being tracked
N_REC = 24
REC_X = slice(REC_X0, REC_X0 + 12)
REC_U_A = slice(REC_U0, REC_U0 + 3)
REC_GAMMA = slice(REC_G0, REC_G0 + 3)
REC_F_C = slice(REC_F0, REC_F0 + 3)

# Running sums over the metrics window (see aeroguide.analysis.metrics for definitions).
ACC_N = 0  # samples in the window
ACC_SPEED = 1  # Σ ‖v_H,xy‖
ACC_SPEED2 = 2  # Σ ‖v_H,xy‖²
ACC_FORCE = 3  # Σ ‖f_c,xy‖
ACC_ERR = 4  # Σ ‖γ_xy - f_c,xy‖
ACC_ERR2 = 5  # Σ ‖γ_xy - f_c,xy‖²
ACC_SLACK = 6  # samples with zero tension
N_ACC = 7


@inner
def _measure_ideal(x, y):
    """Ideal sensing: the law reads the true robot position and human velocity."""
    for i in range(3):
        y[I_Y_PR + i] = x[I_PR + i]
        y[I_Y_VH + i] = x[I_VH + i]


@inner
def _stage(x, u, continuous, goals, gi, ctheta, theta, y, f_c, gamma, out):
    if continuous:
        _measure_ideal(x, y)
        guidance_into(y, goals, gi, ctheta, gamma, u)
    plant_rhs_into(x, u, theta, f_c, out)


@inner
def step_into(
    x, u, dt, method, continuous, goals, gi, ctheta, theta, k1, k2, k3, k4, xt, y, f_c, gamma,
    x_next,
):
    """One fixed step of ``x_dot = f(x, u)`` into ``x_next`` (Euler, midpoint RK2 or RK4).

    ``k1..k4``, ``xt`` (shape (12,)), ``y`` (6,), ``f_c`` and ``gamma`` (3,) are scratch;
    ``u`` (shape (9,)) is held over the step unless ``continuous``, in which case its u_A
    part is re-evaluated at every stage. (The body is straight-line code on purpose: in a
    compiled loop, early returns from inlined functions keep array reference counting alive.)
    """
    n = x.shape[0]
    h = 0.5 * dt
    _stage(x, u, continuous, goals, gi, ctheta, theta, y, f_c, gamma, k1)
    if method == EULER:
        for i in range(n):
            x_next[i] = x[i] + dt * k1[i]
    else:
        for i in range(n):
            xt[i] = x[i] + h * k1[i]
        _stage(xt, u, continuous, goals, gi, ctheta, theta, y, f_c, gamma, k2)
        if method == RK2:
            for i in range(n):
                x_next[i] = x[i] + dt * k2[i]
        else:
            for i in range(n):
                xt[i] = x[i] + h * k2[i]
            _stage(xt, u, continuous, goals, gi, ctheta, theta, y, f_c, gamma, k3)
            for i in range(n):
                xt[i] = x[i] + dt * k3[i]
            _stage(xt, u, continuous, goals, gi, ctheta, theta, y, f_c, gamma, k4)
            c = dt / 6.0
            for i in range(n):
                x_next[i] = x[i] + c * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])


@inner
def _sample(k, dt, x, u, gamma, f_c, tension, gi, record_every, n_steps, rec, win_start, acc):
    if rec.shape[0] > 0 and (k % record_every == 0 or k == n_steps):
        r = k // record_every if k % record_every == 0 else rec.shape[0] - 1
        row = rec[r]
        row[REC_T] = k * dt
        for i in range(12):
            row[REC_X0 + i] = x[i]
        for i in range(3):
            row[REC_U0 + i] = u[i]
            row[REC_G0 + i] = gamma[i]
            row[REC_F0 + i] = f_c[i]
        row[REC_TENSION] = tension
        row[REC_GOAL] = gi
    if k >= win_start:
        speed2 = x[I_VH] * x[I_VH] + x[I_VH + 1] * x[I_VH + 1]
        ex = gamma[0] - f_c[0]
        ey = gamma[1] - f_c[1]
        err2 = ex * ex + ey * ey
        acc[ACC_N] += 1.0
        acc[ACC_SPEED] += np.sqrt(speed2)
        acc[ACC_SPEED2] += speed2
        acc[ACC_FORCE] += np.sqrt(f_c[0] * f_c[0] + f_c[1] * f_c[1])
        acc[ACC_ERR] += np.sqrt(err2)
        acc[ACC_ERR2] += err2
        if tension == 0.0:
            acc[ACC_SLACK] += 1.0


@kernel
def run_loop(
    x0, theta, ctheta, goals, radius, u_h, delta, dt, substeps, n_ctrl, method, continuous,
    record_every, win_start, rec, acc,
):
    """Simulate one scenario; fill ``rec`` (may have zero rows) and ``acc``; return x(T).

    Parameters
    ----------
    x0 : array, shape (12,)
    theta, ctheta : array
        Plant and controller parameter vectors (``pack_plant``, ``pack_controller``).
    goals : array, shape (n, 3)
    radius : float
        Arrival radius [m].
    u_h, delta : array, shape (3,)
        Human intent force and robot model error [N], constant.
    dt : float
        Physics step [s].
    substeps, n_ctrl : int
        Physics steps per control period; number of control periods.
    method : int
        ``EULER``, ``RK2`` or ``RK4``.
    continuous : bool
        Evaluate the law in every stage instead of sample-and-hold.
    record_every : int
        Store every n-th sample (and the last) in ``rec``.
    win_start : int
        First sample index of the metrics window.
    rec : array, shape (n_rec, N_REC)
    acc : array, shape (N_ACC,)
        Zeroed running sums, filled on return.
    """
    n_steps = n_ctrl * substeps
    x = x0.copy()
    x_next = np.empty(NX)
    u = np.zeros(NU)
    for i in range(3):
        u[I_UH + i] = u_h[i]
        u[I_DELTA + i] = delta[i]
    y = np.empty(NY)
    gamma = np.empty(3)
    f_c = np.empty(3)
    k1, k2, k3, k4, xt = np.empty(NX), np.empty(NX), np.empty(NX), np.empty(NX), np.empty(NX)
    k_c, l_c = theta[TH_K_C], theta[TH_L_C]
    gi = 0
    k = 0
    for _ in range(n_ctrl):
        gi = advance_goal(x, goals, gi, radius)
        for s in range(substeps):
            if s == 0 or continuous:
                _measure_ideal(x, y)
                guidance_into(y, goals, gi, ctheta, gamma, u)
            tension = cable_force_into(x, k_c, l_c, f_c)
            _sample(k, dt, x, u, gamma, f_c, tension, gi, record_every, n_steps, rec,
                    win_start, acc)
            step_into(x, u, dt, method, continuous, goals, gi, ctheta, theta,
                      k1, k2, k3, k4, xt, y, f_c, gamma, x_next)
            for i in range(NX):
                x[i] = x_next[i]
            k += 1
    gi = advance_goal(x, goals, gi, radius)
    _measure_ideal(x, y)
    guidance_into(y, goals, gi, ctheta, gamma, u)
    tension = cable_force_into(x, k_c, l_c, f_c)
    _sample(k, dt, x, u, gamma, f_c, tension, gi, record_every, n_steps, rec, win_start, acc)
    return x


@parallel_kernel
def run_batch(
    x0, theta, ctheta, goals, n_goals, radius, u_h, delta, dt, substeps, n_ctrl, method,
    continuous, win_start, x_final, acc,
):
    """Simulate many scenarios in parallel (one thread per scenario chunk), no trajectories.

    Arrays carry a leading scenario axis; ``goals`` has shape (m, g_max, 3) with ``n_goals``
    valid rows per scenario. Fills ``x_final`` (m, 12) and ``acc`` (m, N_ACC).
    """
    no_rec = np.empty((0, N_REC))
    for j in prange(x0.shape[0]):
        x_final[j] = run_loop(
            x0[j], theta[j], ctheta[j], goals[j, : n_goals[j]], radius[j], u_h[j], delta[j],
            dt[j], substeps[j], n_ctrl[j], method[j], continuous[j], 1, win_start[j], no_rec,
            acc[j],
        )
