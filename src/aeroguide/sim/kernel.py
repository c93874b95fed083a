"""The compiled closed loop: plant, cable, guidance law and saturation in one numba loop.

Nothing here calls back into Python per step, and nothing inside a step touches an array
but the parameter vectors: the state is a 12-tuple and every equation is an inlined function
of scalars (:func:`aeroguide.model.system.plant_rhs`, :func:`aeroguide.control.guidance.
guidance_law`), so the values stay in registers and the cost per step is that of the
arithmetic. The batch kernel, :mod:`aeroguide.sim.lanes`, inlines the same equations and
follows :func:`rk_step`'s order of operations stage by stage (keep the two in step: a test
compares their results bitwise).

Time grid: physics step ``dt``; the law is sampled every ``substeps`` steps and held
(zero-order hold), or, in continuous mode, evaluated inside every integrator stage. Goals
advance on arrival at control ticks. Samples ``k = 0..N`` are taken at ``t_k = k·dt`` before
the step from ``t_k``; the last one is the final state.
"""

from __future__ import annotations

import math

import numpy as np

from aeroguide._jit import inner, kernel
from aeroguide.control.guidance import guidance_law
from aeroguide.control.waypoints import advance_goal
from aeroguide.model.system import plant_rhs
from aeroguide.state import I_PH, I_PR, I_UA, I_VH, NX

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

# Running sums over the metrics window (definitions: aeroguide.sim.result.METRIC_NAMES).
ACC_N = 0  # samples in the window
ACC_SPEED = 1  # Σ ‖v_H,xy‖
ACC_SPEED2 = 2  # Σ ‖v_H,xy‖²
ACC_FORCE = 3  # Σ ‖f_c,xy‖
ACC_ERR = 4  # Σ ‖γ_xy - f_c,xy‖
ACC_ERR2 = 5  # Σ ‖γ_xy - f_c,xy‖²
ACC_SLACK = 6  # samples with zero tension
ACC_GAMMA = 7  # Σ ‖γ_xy‖ (the force scale of the convergence check)
# The same over the second half of the window (from sample half_start on), for the
# two-halves convergence check of a batch (aeroguide.sim.halves).
ACC_H_N = 8
ACC_H_SPEED = 9
ACC_H_FORCE = 10
ACC_H_ERR = 11
ACC_H_SLACK = 12
N_ACC = 13


def tableau(method: str) -> tuple[np.ndarray, np.ndarray]:
    """Coefficients ``(a, b)`` of a fixed-step explicit Runge–Kutta method of the form
    ``k_1 = f(x)``, ``k_s = f(x + a_s dt k_{s-1})``, ``x⁺ = x + dt Σ b_s k_s``.

    Euler, the explicit midpoint rule (RK2) and the classical RK4 all have this form, so one
    stage loop serves all three (and the equations are compiled into it once).

    Examples
    --------
    >>> a, b = tableau("rk4")
    >>> a.tolist(), float(b.sum())
    ([0.0, 0.5, 0.5, 1.0], 1.0)
    """
    a, b = {
        "euler": ([0.0], [1.0]),
        "rk2": ([0.0, 0.5], [0.0, 1.0]),
        "rk4": ([0.0, 0.5, 0.5, 1.0], [1 / 6, 1 / 3, 1 / 3, 1 / 6]),
    }[method]
    return np.array(a), np.array(b)


@inner
def _axpy(x, h, k):
    """``x + h·k`` for 12-tuples."""
    return (
        x[0] + h * k[0],
        x[1] + h * k[1],
        x[2] + h * k[2],
        x[3] + h * k[3],
        x[4] + h * k[4],
        x[5] + h * k[5],
        x[6] + h * k[6],
        x[7] + h * k[7],
        x[8] + h * k[8],
        x[9] + h * k[9],
        x[10] + h * k[10],
        x[11] + h * k[11],
    )


@inner
def _ideal_measurement(x):
    """Ideal sensing: the law reads the true ``y = [p_R, v_H]`` (:data:`aeroguide.state.NY`)."""
    return (x[I_PR], x[I_PR + 1], x[I_PR + 2], x[I_VH], x[I_VH + 1], x[I_VH + 2])


@inner
def _blend(u_held, c, u_a):
    """The input ``u_held + c·(u_A − u_held)`` on its u_A part (9-tuple).

    ``c = 0`` keeps the held (sampled) input, ``c = 1`` takes the law's ``u_a``: the blend
    selects without a branch.
    """
    return (
        u_held[0] + c * (u_a[0] - u_held[0]),
        u_held[1] + c * (u_a[1] - u_held[1]),
        u_held[2] + c * (u_a[2] - u_held[2]),
        u_held[3],
        u_held[4],
        u_held[5],
        u_held[6],
        u_held[7],
        u_held[8],
    )


@inner
def rk_step(x, dt, rk_a, rk_b, u_held, c_first, c, goal_x, goal_y, ctheta, theta):
    """One explicit Runge–Kutta step (coefficients of :func:`tableau`) from the sample ``x``.

    Parameters
    ----------
    x : tuple of 12 floats
        The state at the sample.
    u_held : tuple of 9 floats
        The input held so far, ``[u_A, u_H, δ]``.
    c_first : float
        1 if the law is sampled at ``x`` (a control tick, or continuous mode), else 0.
    c : float
        1 in continuous mode (the law is evaluated inside every stage), 0 for zero-order hold.

    Returns
    -------
    x_next : tuple of 12 floats
    u_held : tuple of 9 floats
        The input applied from the sample on (the new held input).
    gamma : tuple of 3 floats
        γ = Γ(x), the saturated robot-state law at the sample [N].
    f_c : tuple of 3 floats
        The cable force on the human at the sample [N].
    tension : float
        The cable tension at the sample [N].

    Notes
    -----
    The first stage is evaluated at the sample itself, so the law, the cable force and the
    tension it computes are the sample's: the loop records them instead of evaluating them
    twice.
    """
    gamma, u_a = guidance_law(_ideal_measurement(x), goal_x, goal_y, ctheta)
    u_held = _blend(u_held, c_first, u_a)
    k, tension, f_c = plant_rhs(x, u_held, theta)
    x_next = _axpy(x, rk_b[0] * dt, k)
    for st in range(1, rk_b.shape[0]):
        xt = _axpy(x, rk_a[st] * dt, k)
        _, u_a = guidance_law(_ideal_measurement(xt), goal_x, goal_y, ctheta)
        k, _, _ = plant_rhs(xt, _blend(u_held, c, u_a), theta)
        x_next = _axpy(x_next, rk_b[st] * dt, k)
    return x_next, u_held, gamma, f_c, tension


@inner
def _row12(a, j):
    """Row ``j`` of an (m, 12) array as a 12-tuple."""
    return (
        a[j, 0],
        a[j, 1],
        a[j, 2],
        a[j, 3],
        a[j, 4],
        a[j, 5],
        a[j, 6],
        a[j, 7],
        a[j, 8],
        a[j, 9],
        a[j, 10],
        a[j, 11],
    )


@kernel
def run_block(j0, j1, scen, grid, record_every, x_final, acc, rec):
    """Simulate scenarios ``j0..j1-1`` of a group sharing one time grid, one after another.

    A single run is a block of one. Batches run in :func:`aeroguide.sim.lanes.run_batch`,
    which vectorises the same step over scenarios.

    Parameters
    ----------
    j0, j1 : int
        Scenario range.
    scen : tuple
        The per-scenario arrays ``(x0, theta, ctheta, goals, n_goals, radius, u_h, delta,
        win_start, half_start)``, stacked along a leading axis of m scenarios
        (:func:`aeroguide.sim.simulate.scenario_arrays`):
    x0 : array, shape (m, 12)
        Initial states.
    theta, ctheta : array, shape (m, 32), (m, 13)
        Plant and controller parameter vectors (``pack_plant``, ``pack_controller``).
    goals : array, shape (m, g, 3)
        Goals per scenario; ``n_goals[j]`` rows are valid.
    n_goals : int array, shape (m,)
    radius : array, shape (m,)
        Arrival radius [m].
    u_h, delta : array, shape (m, 3)
        Constant human intent force and robot model error [N].
    win_start : int array, shape (m,)
        First sample index of each metrics window.
    half_start : int array, shape (m,)
        First sample index of the second half of each window (``ACC_H_*`` sums).
    grid : tuple
        The time grid ``(dt, substeps, n_ctrl, rk_a, rk_b, continuous)``
        (:meth:`aeroguide.sim.simulate.Grid.run_args`):
    dt : float
        Physics step [s].
    substeps, n_ctrl : int
        Physics steps per control period; number of control periods.
    rk_a, rk_b : array
        Integrator coefficients from :func:`tableau`.
    continuous : bool
        Evaluate the law in every stage instead of sample-and-hold.
    record_every : int
        Store every n-th sample (and the last) in ``rec``.
    x_final : array, shape (m, 12)
        Output: final states.
    acc : array, shape (m, N_ACC)
        Output: running sums over the metrics window.
    rec : array, shape (j1 - j0, n_rec, N_REC) or (0, 0, N_REC)
        Output: recorded samples of the block's scenarios; zero rows record nothing.
    """
    x0, theta, ctheta, goals, n_goals, radius, u_h, delta, win_start, half_start = scen
    dt, substeps, n_ctrl, rk_a, rk_b, continuous = grid
    n_steps = n_ctrl * substeps
    c = 1.0 if continuous else 0.0
    record = rec.shape[0] > 0
    for j in range(j0, j1):
        # Everything a step carries over lives in local scalars and tuples (registers).
        x = _row12(x0, j)
        u_held = (0.0, 0.0, 0.0, u_h[j, 0], u_h[j, 1], u_h[j, 2],
                  delta[j, 0], delta[j, 1], delta[j, 2])  # fmt: skip
        g_held = (0.0, 0.0, 0.0)  # γ sampled at the last control tick
        gi = 0  # goal index
        last_goal = n_goals[j] - 1
        n_win = s_speed = s_speed2 = s_force = s_err = s_err2 = n_slack = s_gamma = 0.0
        h_n = h_speed = h_force = h_err = h_slack = 0.0
        row = next_rec = 0  # next row of rec, and the sample index it is for
        k = 0
        for _ in range(n_ctrl + 1):
            gi = advance_goal(
                x[I_PH], x[I_PH + 1], goals[j, gi, 0], goals[j, gi, 1], gi, last_goal, radius[j]
            )
            goal_x, goal_y = goals[j, gi, 0], goals[j, gi, 1]
            for s in range(substeps):
                # The step also returns what holds at the sample x: the law sampled at a
                # control tick (held in zoh mode until the next one), f_c and the tension.
                # At k == n_steps it is taken only for those. (Row views of theta/ctheta are
                # taken where they are used: a view that lives across branches would be
                # reference-counted at every step.)
                c_first = 1.0 if (s == 0 or continuous) else 0.0
                x_next, u_held, g, f, tension = rk_step(
                    x, dt, rk_a, rk_b, u_held, c_first, c, goal_x, goal_y, ctheta[j], theta[j]
                )
                g_held = (
                    g_held[0] + c_first * (g[0] - g_held[0]),
                    g_held[1] + c_first * (g[1] - g_held[1]),
                    g_held[2] + c_first * (g[2] - g_held[2]),
                )
                if record and (k == next_rec or k == n_steps):
                    r = row
                    row += 1
                    next_rec += record_every
                    rec[j - j0, r, REC_T] = k * dt
                    for i in range(NX):
                        rec[j - j0, r, REC_X0 + i] = x[i]
                    for i in range(3):
                        rec[j - j0, r, REC_U0 + i] = u_held[I_UA + i]
                        rec[j - j0, r, REC_G0 + i] = g_held[i]
                        rec[j - j0, r, REC_F0 + i] = f[i]
                    rec[j - j0, r, REC_TENSION] = tension
                    rec[j - j0, r, REC_GOAL] = gi
                if k >= win_start[j]:
                    speed2 = x[I_VH] * x[I_VH] + x[I_VH + 1] * x[I_VH + 1]
                    ex = g_held[0] - f[0]
                    ey = g_held[1] - f[1]
                    err2 = ex * ex + ey * ey
                    speed = math.sqrt(speed2)
                    force = math.sqrt(f[0] * f[0] + f[1] * f[1])
                    err = math.sqrt(err2)
                    slack = 1.0 if tension == 0.0 else 0.0
                    n_win += 1.0
                    s_speed += speed
                    s_speed2 += speed2
                    s_force += force
                    s_err += err
                    s_err2 += err2
                    n_slack += slack
                    s_gamma += math.sqrt(g_held[0] * g_held[0] + g_held[1] * g_held[1])
                    if k >= half_start[j]:
                        h_n += 1.0
                        h_speed += speed
                        h_force += force
                        h_err += err
                        h_slack += slack
                if k == n_steps:
                    break
                x = x_next
                k += 1
        for i in range(NX):
            x_final[j, i] = x[i]
        acc[j, ACC_N] = n_win
        acc[j, ACC_SPEED] = s_speed
        acc[j, ACC_SPEED2] = s_speed2
        acc[j, ACC_FORCE] = s_force
        acc[j, ACC_ERR] = s_err
        acc[j, ACC_ERR2] = s_err2
        acc[j, ACC_SLACK] = n_slack
        acc[j, ACC_GAMMA] = s_gamma
        acc[j, ACC_H_N] = h_n
        acc[j, ACC_H_SPEED] = h_speed
        acc[j, ACC_H_FORCE] = h_force
        acc[j, ACC_H_ERR] = h_err
        acc[j, ACC_H_SLACK] = h_slack
