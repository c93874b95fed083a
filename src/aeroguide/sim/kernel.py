"""The compiled closed loop: plant, cable, guidance law and saturation in one numba loop.

Nothing here calls back into Python per step, and nothing inside a step touches an array:
the state is a 12-tuple, the parameters are tuples read once per run, and every equation is
a compiled function of scalars (:func:`closed_loop_rhs`, the plant of :mod:`aeroguide.model`
under the law of :func:`aeroguide.control.guidance.apply_law`), so the values stay in
registers and the cost per step is that of the arithmetic. The batch kernel,
:mod:`aeroguide.sim.lanes`, calls the same functions and follows :func:`rk_step`'s order of
operations stage by stage (keep the two in step: a test compares their results bitwise).

Speed (``docs/benchmarks.md``): every stage is one pass of :func:`closed_loop_rhs` (the law
and the plant fused, one damping product for both of the robot's terms), the products are
explicit fused multiply-adds (:mod:`aeroguide.model.fused`: the same bits wherever and
however compiled, unlike ``fastmath``), and scalar gains (diagonal B_H, B_A, M_A) multiply
by their diagonals alone.

Time grid: physics step ``dt``; the law is sampled every ``substeps`` steps and held
(zero-order hold), or, in continuous mode, evaluated inside every integrator stage. Goals
advance on arrival at control ticks. Samples ``k = 0..N`` are taken at ``t_k = k·dt`` before
the step from ``t_k``; the last one is the final state.
"""

from __future__ import annotations

import math

from aeroguide._jit import inner, kernel, leaf, unrolled_tuple
from aeroguide.analysis.metric_sums import SUMS, add_terms, sample_terms, store_sums
from aeroguide.control.guidance import N_CTHETA, apply_law, law_v_h_weight, saturated_gamma
from aeroguide.control.waypoints import advance_goal
from aeroguide.layout import Layout
from aeroguide.model.cable import cable_force_of
from aeroguide.model.fused import fma, fma_axpy, is_diagonal, mat3_vec_of
from aeroguide.model.layout import (
    N_THETA,
    TH_B_A0,
    TH_B_H0,
    TH_K_C,
    TH_L_C,
    TH_M_A_INV0,
    TH_M_H_INV,
)
from aeroguide.sim.integrator import explicit_rk
from aeroguide.sim.integrator import tableau as tableau  # re-exported (sim.realistic)
from aeroguide.state import I_DELTA, I_PH, I_PR, I_UA, I_UH, I_VH, I_VR, NX

METHOD_ORDER = {"euler": 1, "rk2": 2, "rk4": 4}

REC = Layout(
    "rec",
    [
        ("t", 1),  # time [s]
        ("x", NX),  # state
        ("u_a", 3),  # applied admittance input u_A [N]
        ("gamma", 3),  # saturated robot-state law γ [N]
        ("f_c", 3),  # cable force on the human f_c [N]
        ("tension", 1),  # cable tension t_c [N]
    ],
)
"""Columns of a recorded sample row (the goal index is recorded apart, as an integer)."""
REC_T = REC.offset("t")
REC_X0 = REC.offset("x")
REC_U0 = REC.offset("u_a")
REC_G0 = REC.offset("gamma")
REC_F0 = REC.offset("f_c")
REC_TENSION = REC.offset("tension")
N_REC = REC.size
REC_X = REC.slice("x")
REC_U_A = REC.slice("u_a")
REC_GAMMA = REC.slice("gamma")
REC_F_C = REC.slice("f_c")

ACC = Layout(
    "acc",
    [
        *SUMS.fields,  # the metrics table's sums (aeroguide.analysis.metric_sums.SUMS)
        ("gamma", 1),  # Σ ‖γ_xy‖ (the force scale of the convergence check)
        # The same sums over the second half of the window (from sample half_start on), for
        # the two-halves convergence check of a batch (aeroguide.sim.halves).
        *(("h_" + f, n) for f, n in SUMS.fields),
    ],
)
"""Running sums over the metrics window (definitions: aeroguide.analysis.metric_sums)."""
ACC_N = ACC.offset("n")
ACC_SPEED = ACC.offset("speed")
ACC_SPEED2 = ACC.offset("speed2")
ACC_FORCE = ACC.offset("force")
ACC_ERR = ACC.offset("err")
ACC_ERR2 = ACC.offset("err2")
ACC_SLACK = ACC.offset("slack")
ACC_GAMMA = ACC.offset("gamma")
ACC_H_N = ACC.offset("h_n")
ACC_H_SPEED = ACC.offset("h_speed")
ACC_H_FORCE = ACC.offset("h_force")
ACC_H_ERR = ACC.offset("h_err")
ACC_H_SLACK = ACC.offset("h_slack")
N_ACC = ACC.size


@inner
def _ideal_measurement(x):
    """Ideal sensing: the law reads the true ``y = [p_R, v_H]`` (:data:`aeroguide.state.NY`)."""
    return (x[I_PR], x[I_PR + 1], x[I_PR + 2], x[I_VH], x[I_VH + 1], x[I_VH + 2])


@inner
def _held(u_held, tick, u_a):
    """The input applied from a sample on (9-tuple): the law's ``u_a`` at a control tick
    (``tick``; every sample in continuous mode), else the held u_A; u_H and δ as held.

    A select, not a branch (and not a blend ``u + c·(u_a − u)``, which rounds): the applied
    input is exactly the law's output at a tick and exactly the held one between ticks.
    """
    return (
        u_a[0] if tick else u_held[0],
        u_a[1] if tick else u_held[1],
        u_a[2] if tick else u_held[2],
        u_held[3],
        u_held[4],
        u_held[5],
        u_held[6],
        u_held[7],
        u_held[8],
    )


@leaf
def closed_loop_rhs(x, goal_x, goal_y, w, continuous, diagonal, u_held, ctheta, theta):
    """``x_dot`` of the ideal closed loop: :func:`~aeroguide.model.system.plant_rhs` at
    ``u_A = Γ(x) + w B_A v_H`` (continuous mode: the law evaluated at ``x``) or at the held
    ``u_A = u_held[0:3]`` (zero-order hold), in one pass.

    ``w`` is the law's weight of v_H (:func:`aeroguide.control.guidance.law_v_h_weight`: 0
    for Γ, 1 for Γ_H), ``u_held`` supplies u_H and δ. The equations are those of
    :mod:`aeroguide.model` (``eqn:closedLoopSystemDyn``) with two changes of the arithmetic,
    not of the model:

    - the two damping terms of the robot, ``w B_A v_H`` from Γ_H and ``−B_A v_R`` from the
      admittance, are one product ``B_A (w v_H − v_R)`` (``w = 0`` between ticks: the held
      u_A already holds the law's B_A v_H);
    - the matrix products are explicit fused multiply-adds
      (:func:`~aeroguide.model.fused.fma_mat3_vec`), the same on every machine, or, where
      ``diagonal`` (:func:`diagonal_plant`: B_H, B_A and M_A⁻¹ are diagonal, as scalar
      parameters make them), the products of the diagonals alone.

    Both round differently from ``plant_rhs`` in the last bits (≈ 1e-16 relative) and save
    about a third of a stage's instructions. The single run and the SIMD lanes both use this
    function, so they keep giving the same bits.
    """
    fx, fy, fz, _ = cable_force_of(x, theta[TH_K_C], theta[TH_L_C])
    gx, gy, gz = saturated_gamma(x[I_PR], x[I_PR + 1], goal_x, goal_y, ctheta)
    ax = gx if continuous else u_held[I_UA]
    ay = gy if continuous else u_held[I_UA + 1]
    az = gz if continuous else u_held[I_UA + 2]
    wv = w if continuous else 0.0
    v, r, p = I_VH, I_VR, I_UH
    dh = mat3_vec_of(diagonal, theta, TH_B_H0, x[v], x[v + 1], x[v + 2])
    inv_m = theta[TH_M_H_INV]
    d = mat3_vec_of(
        diagonal, theta, TH_B_A0, fma(wv, x[v], -x[r]), fma(wv, x[v + 1], -x[r + 1]),
        fma(wv, x[v + 2], -x[r + 2]),
    )  # fmt: skip
    ar = mat3_vec_of(
        diagonal,
        theta,
        TH_M_A_INV0,
        ax + u_held[I_DELTA] - fx + d[0],
        ay + u_held[I_DELTA + 1] - fy + d[1],
        az + u_held[I_DELTA + 2] - fz + d[2],
    )
    return (x[v], x[v + 1], x[v + 2],
            inv_m * (fx + u_held[p] - dh[0]), inv_m * (fy + u_held[p + 1] - dh[1]), 0.0,
            x[r], x[r + 1], x[r + 2], ar[0], ar[1], ar[2])  # fmt: skip


@inner
def diagonal_plant(theta):
    """Whether the plant's matrices B_H, B_A and M_A⁻¹ in ``theta`` are all diagonal (the
    ``diagonal`` of :func:`closed_loop_rhs`)."""
    return (
        is_diagonal(theta, TH_B_H0) and is_diagonal(theta, TH_B_A0)
        and is_diagonal(theta, TH_M_A_INV0)
    )  # fmt: skip


@inner
def _stage(xt, tau, args):
    """A stage of the step: :func:`closed_loop_rhs` at the stage point."""
    u_held, continuous, diagonal, goal_x, goal_y, w, ctheta, theta = args
    return closed_loop_rhs(xt, goal_x, goal_y, w, continuous, diagonal, u_held, ctheta, theta)


_step = explicit_rk(_stage, axpy=fma_axpy)


@inner
def rk_step(
    x, dt, rk_a, rk_b, u_held, tick, continuous, diagonal, goal_x, goal_y, law, ctheta, theta
):
    """One explicit Runge–Kutta step (:func:`aeroguide.sim.integrator.explicit_rk`) of the
    closed loop from the sample ``x``.

    Parameters
    ----------
    x : tuple of 12 floats
        The state at the sample.
    u_held : tuple of 9 floats
        The input held so far, ``[u_A, u_H, δ]``.
    tick : bool
        Whether the law is sampled at ``x`` (a control tick, or continuous mode).
    continuous : bool
        Whether the law is evaluated inside every stage (else zero-order hold).
    diagonal : bool
        :func:`diagonal_plant` of ``theta``.
    goal_x, goal_y, law, ctheta, theta
        The goal [m] and the law's arguments (:func:`aeroguide.control.guidance.apply_law`).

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
    twice. Every stage is :func:`closed_loop_rhs` (in zero-order hold under the held u_A),
    the stage points and the sum fused multiply-adds (:data:`~aeroguide.model.fused.
    fma_axpy`).
    """
    gamma, u_a = apply_law(_ideal_measurement(x), goal_x, goal_y, law, ctheta, theta)
    u_held = _held(u_held, tick, u_a)
    fx, fy, fz, tension = cable_force_of(x, theta[TH_K_C], theta[TH_L_C])
    args = (u_held, continuous, diagonal, goal_x, goal_y, law_v_h_weight(law), ctheta, theta)
    k = _stage(x, 0.0, args)
    return _step(x, k, dt, rk_a, rk_b, args), u_held, gamma, (fx, fy, fz), tension


_row12 = unrolled_tuple("_row12", "a, j", "a[j, {i}]", NX)
"""Row ``j`` of an (m, 12) array as a 12-tuple."""
_theta_row = unrolled_tuple("_theta_row", "a, j", "a[j, {i}]", N_THETA)
"""Row ``j`` of the plant parameters as an ``N_THETA``-tuple."""
_ctheta_row = unrolled_tuple("_ctheta_row", "a, j", "a[j, {i}]", N_CTHETA)
"""Row ``j`` of the controller parameters as an ``N_CTHETA``-tuple."""


@kernel
def run_block(j0, j1, scen, grid, record_every, rec_first, x_final, acc, rec, rec_goal):
    """Simulate scenarios ``j0..j1-1`` of a group sharing one time grid, one after another.

    A single run is a block of one. Batches run in :func:`aeroguide.sim.lanes.run_batch`,
    which vectorises the same step over scenarios.

    Parameters
    ----------
    j0, j1 : int
        Scenario range.
    scen : aeroguide.sim.packing.ScenarioArrays
        The per-scenario arrays, stacked along a leading axis of m scenarios
        (:func:`aeroguide.sim.packing.scenario_arrays`; fields documented there).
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
    record_every, rec_first : int
        Store the samples ``rec_first + i·record_every`` (and the last) in ``rec``
        (:func:`aeroguide.sim.recording.record_plan`).
    x_final : array, shape (m, 12)
        Output: final states.
    acc : array, shape (m, N_ACC)
        Output: running sums over the metrics window.
    rec : array, shape (j1 - j0, n_rec, N_REC) or (0, 0, N_REC)
        Output: recorded samples of the block's scenarios; zero rows record nothing.
    rec_goal : int64 array, shape (j1 - j0, n_rec) or (0, 0)
        Output: index of the goal tracked at each recorded sample.
    """
    x0, theta, ctheta, law = scen.x0, scen.theta, scen.ctheta, scen.law
    goals, n_goals, radius = scen.goals, scen.n_goals, scen.radius
    u_h, delta, win_start, half_start = scen.u_h, scen.delta, scen.win_start, scen.half_start
    dt, substeps, n_ctrl, rk_a, rk_b, continuous = grid
    n_steps = n_ctrl * substeps
    record = rec.shape[0] > 0
    for j in range(j0, j1):
        # Everything a step carries over lives in local scalars and tuples (registers).
        x = _row12(x0, j)
        u_held = (0.0, 0.0, 0.0, u_h[j, 0], u_h[j, 1], u_h[j, 2],
                  delta[j, 0], delta[j, 1], delta[j, 2])  # fmt: skip
        g_held = (0.0, 0.0, 0.0)  # γ sampled at the last control tick
        gi = 0  # goal index
        last_goal = n_goals[j] - 1
        sums = h_sums = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # metric_sums.SUMS order
        s_gamma = 0.0
        # The parameters as tuples, read once: the compiled closed loop
        # (closed_loop_rhs, a separately compiled function that LLVM inlines) takes them
        # without reference counting, and they stay in registers over the steps.
        th, ct = _theta_row(theta, j), _ctheta_row(ctheta, j)
        diagonal = diagonal_plant(th)
        row = 0  # next row of rec
        next_rec = rec_first  # the sample index it is for
        k = 0
        for _ in range(n_ctrl + 1):
            gi = advance_goal(
                x[I_PH], x[I_PH + 1], goals[j, gi, 0], goals[j, gi, 1], gi, last_goal, radius[j]
            )
            goal_x, goal_y = goals[j, gi, 0], goals[j, gi, 1]
            for s in range(substeps):
                # The step also returns what holds at the sample x: the law sampled at a
                # control tick (held in zoh mode until the next one), f_c and the tension.
                # At k == n_steps it is taken only for those.
                tick = s == 0 or continuous
                x_next, u_held, g, f, tension = rk_step(
                    x,
                    dt,
                    rk_a,
                    rk_b,
                    u_held,
                    tick,
                    continuous,
                    diagonal,
                    goal_x,
                    goal_y,
                    law[j],
                    ct,
                    th,
                )
                g_held = (
                    g[0] if tick else g_held[0],
                    g[1] if tick else g_held[1],
                    g[2] if tick else g_held[2],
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
                    rec_goal[j - j0, r] = gi
                if k >= win_start[j]:
                    terms = sample_terms(
                        x[I_VH], x[I_VH + 1], f[0], f[1], g_held[0], g_held[1], tension
                    )
                    sums = add_terms(sums, terms)
                    s_gamma += math.sqrt(g_held[0] * g_held[0] + g_held[1] * g_held[1])
                    if k >= half_start[j]:
                        h_sums = add_terms(h_sums, terms)
                if k == n_steps:
                    break
                x = x_next
                k += 1
        for i in range(NX):
            x_final[j, i] = x[i]
        store_sums(acc, j, ACC_N, sums)
        acc[j, ACC_GAMMA] = s_gamma
        store_sums(acc, j, ACC_H_N, h_sums)
