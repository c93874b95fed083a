"""The batch kernel: scenarios advanced side by side, one per SIMD lane.

:func:`aeroguide.sim.kernel.run_block` runs one scenario after another: each step is a chain
of dependent operations (square roots and divisions in the cable and the saturation), so a
core spends most of its time waiting on latencies. Here ``LANES`` scenarios of a group (one
time grid) are advanced together: for every integrator stage, an innermost loop over the
lanes runs the same inlined equations (:func:`aeroguide.sim.kernel.closed_loop_rhs`,
:func:`aeroguide.control.guidance.apply_law`) as the single-run loop. The body of that
loop is straight-line code over one work array, so LLVM compiles it to vector instructions
(four lanes per AVX2 instruction) and the independent lanes fill the pipelines.

The arithmetic per lane is that of :func:`~aeroguide.sim.kernel.rk_step`, operation for
operation, so a batch member equals its single run bitwise (``tests/sim/test_lanes.py``): the
first stage samples the law (:func:`_first_stage`), every stage is
:func:`~aeroguide.sim.kernel.closed_loop_rhs` and the stage points and sums are the same
fused multiply-adds (:data:`~aeroguide.model.fused.fma_axpy`). Goals are switched by a vector
pass over the lanes (:func:`_advance_goals`), and gathered from the goal lists only when one
switched.

Work array
----------
One flat float array ``w`` of ``N_ROWS * LANES`` entries, lane-major: row ``r`` of lane
``ln`` is ``w[r * LANES + ln]``, and an integer one ``iw`` of ``N_IROWS * LANES`` entries laid
out the same way (goal index, law code, window starts). Because ``LANES`` is a compile-time
constant and both arrays are views of one buffer, the rows are provably disjoint, which is
what lets the loop vectorise without run-time alias checks. The rows are the fields of the
layouts :data:`WORK` and :data:`IWORK`; ``W_*`` and ``IW_*`` name the first row of each.

Tuples are read and written with explicit indices only: indexing a tuple with a loop
variable compiles to a switch, which stops the vectoriser.
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from aeroguide._jit import inner, kernel, parallel_kernel, unrolled_stores, unrolled_tuple
from aeroguide.analysis.metric_sums import N_SUMS, sample_terms
from aeroguide.control.guidance import N_CTHETA, apply_law, law_v_h_weight
from aeroguide.control.waypoints import advance_goal
from aeroguide.layout import Layout
from aeroguide.model.cable import cable_force_of
from aeroguide.model.fused import fma_axpy
from aeroguide.model.layout import N_THETA, TH_K_C, TH_L_C
from aeroguide.sim.kernel import (
    ACC_GAMMA,
    ACC_H_N,
    ACC_N,
    N_ACC,
    _held,
    _ideal_measurement,
    closed_loop_rhs,
    diagonal_plant,
)
from aeroguide.state import I_PH, I_VH, NU, NX

LANES = 16
"""Scenarios per work array (a multiple of the vector width; 8–64 measure the same)."""

WORK = Layout(
    "lanes work array",
    [
        ("x", NX),  # state at the sample
        ("xn", NX),  # next state, accumulated over the stages
        ("k", NX),  # derivative of the last stage
        ("u", NU),  # held input [u_A, u_H, δ]
        ("g", 3),  # γ held since the last control tick
        ("f", 3),  # cable force on the human at the sample
        ("t", 1),  # cable tension at the sample
        ("goal", 2),  # planar goal being tracked
        ("radius", 1),  # arrival radius [m]
        ("th", N_THETA),  # plant parameters theta
        ("ct", N_CTHETA),  # controller parameters
        ("acc", N_ACC),  # running metric sums
    ],
)
"""Rows of the float work array (``w[row * LANES + lane]``)."""
W_X = WORK.offset("x")
W_XN = WORK.offset("xn")
W_K = WORK.offset("k")
W_U = WORK.offset("u")
W_G = WORK.offset("g")
W_F = WORK.offset("f")
W_T = WORK.offset("t")
W_GOAL = WORK.offset("goal")
W_RADIUS = WORK.offset("radius")
W_TH = WORK.offset("th")
W_CT = WORK.offset("ct")
W_ACC = WORK.offset("acc")
N_ROWS = WORK.size

IWORK = Layout(
    "lanes integer work array",
    [
        ("gi", 1),  # index of the goal being tracked
        ("law", 1),  # law code (aeroguide.control.guidance.LAW_CODES)
        ("win", 1),  # first sample of the metrics window
        ("half", 1),  # first sample of its second half
        ("last", 1),  # index of the final goal
    ],
    dtype=np.int64,
)
"""Rows of the integer work array, laid out as the float one."""
IW_GI = IWORK.offset("gi")
IW_LAW = IWORK.offset("law")
IW_WIN = IWORK.offset("win")
IW_HALF = IWORK.offset("half")
IW_LAST = IWORK.offset("last")
N_IROWS = IWORK.size

_add_lane = unrolled_stores(
    "_add_lane", "w, a, terms, on", f"w[a + {{i}} * {LANES}] += terms[{{i}}] if on else 0.0", N_SUMS
)
"""Add a sample's :func:`~aeroguide.analysis.metric_sums.sample_terms` to one lane's sums
from row ``a`` on (in the metrics table's ``SUMS`` order) when ``on``."""


def _lane_getter(name: str, n: int):
    """``name(w, r, ln)``: rows ``r..r+n-1`` of lane ``ln`` as an n-tuple (generated)."""
    return unrolled_tuple(name, "w, r, ln", f"w[(r + {{i}}) * {LANES} + ln]", n)


_get12 = _lane_getter("_get12", NX)
_get9 = _lane_getter("_get9", NU)
_theta_of = _lane_getter("_theta_of", N_THETA)
_ctheta_of = _lane_getter("_ctheta_of", N_CTHETA)
_put12 = unrolled_stores("_put12", "w, r, ln, t", f"w[(r + {{i}}) * {LANES} + ln] = t[{{i}}]", NX)
"""``_put12(w, r, ln, t)``: store the 12-tuple ``t`` in rows ``r..r+11`` of lane ``ln``."""


@inner
def _theta(w, ln):
    """The plant parameters of lane ``ln`` as an ``N_THETA``-tuple."""
    return _theta_of(w, W_TH, ln)


@inner
def _ctheta(w, ln):
    """The controller parameters of lane ``ln`` as an ``N_CTHETA``-tuple."""
    return _ctheta_of(w, W_CT, ln)


@inner
def _law(w, iw, ln, x):
    """The guidance law of lane ``ln`` at the state ``x``: ``(γ, u_A)``, ideal sensing."""
    goal_x, goal_y = w[W_GOAL * LANES + ln], w[(W_GOAL + 1) * LANES + ln]
    law = iw[IW_LAW * LANES + ln]
    return apply_law(_ideal_measurement(x), goal_x, goal_y, law, _ctheta(w, ln), _theta(w, ln))


@inner
def _rhs(w, iw, ln, x, u, continuous, diagonal):
    """:func:`~aeroguide.sim.kernel.closed_loop_rhs` of lane ``ln`` at ``x`` under the
    held input ``u`` (9-tuple)."""
    goal_x, goal_y = w[W_GOAL * LANES + ln], w[(W_GOAL + 1) * LANES + ln]
    v_h_weight = law_v_h_weight(iw[IW_LAW * LANES + ln])
    th, ct = _theta(w, ln), _ctheta(w, ln)
    return closed_loop_rhs(x, goal_x, goal_y, v_h_weight, continuous, diagonal, u, ct, th)


@inner
def _first_stage(w, iw, h_b, tick, continuous, diagonal):
    """Stage 1 at the sample, every lane: the law (sampled if ``tick``), the cable,
    ``x⁺ = x + h_b·k_1``; keeps what holds at the sample (γ, f_c, t_c, the applied input).
    ``diagonal``: every lane's plant is (:func:`~aeroguide.sim.kernel.diagonal_plant`)."""
    for ln in range(LANES):
        x = _get12(w, W_X, ln)
        g, u_a = _law(w, iw, ln, x)
        u = _held(_get9(w, W_U, ln), tick, u_a)
        th = _theta(w, ln)
        fx, fy, fz, tension = cable_force_of(x, th[TH_K_C], th[TH_L_C])
        k = _rhs(w, iw, ln, x, u, continuous, diagonal)
        _put12(w, W_K, ln, k)
        _put12(w, W_XN, ln, fma_axpy(x, h_b, k))
        w[W_U * LANES + ln] = u[0]  # the applied u_A becomes the held one
        w[(W_U + 1) * LANES + ln] = u[1]
        w[(W_U + 2) * LANES + ln] = u[2]
        w[W_G * LANES + ln] = g[0] if tick else w[W_G * LANES + ln]
        w[(W_G + 1) * LANES + ln] = g[1] if tick else w[(W_G + 1) * LANES + ln]
        w[(W_G + 2) * LANES + ln] = g[2] if tick else w[(W_G + 2) * LANES + ln]
        w[W_F * LANES + ln] = fx
        w[(W_F + 1) * LANES + ln] = fy
        w[(W_F + 2) * LANES + ln] = fz
        w[W_T * LANES + ln] = tension


@inner
def _later_stage(w, iw, h_a, h_b, continuous, diagonal):
    """A later stage, every lane: ``k = f(x + h_a·k_prev)``, ``x⁺ += h_b·k`` (``diagonal``
    as :func:`_first_stage`)."""
    for ln in range(LANES):
        xt = fma_axpy(_get12(w, W_X, ln), h_a, _get12(w, W_K, ln))
        k = _rhs(w, iw, ln, xt, _get9(w, W_U, ln), continuous, diagonal)
        _put12(w, W_K, ln, k)
        _put12(w, W_XN, ln, fma_axpy(_get12(w, W_XN, ln), h_b, k))


@inner
def _accumulate(w, iw, k):
    """Add sample ``k`` to the metric sums of the lanes whose window has begun (the same
    definitions and order of operations as :func:`aeroguide.sim.kernel.run_block`)."""
    for ln in range(LANES):
        on = k >= iw[IW_WIN * LANES + ln]
        on_h = k >= iw[IW_HALF * LANES + ln]
        gx, gy = w[W_G * LANES + ln], w[(W_G + 1) * LANES + ln]
        terms = sample_terms(
            w[(W_X + I_VH) * LANES + ln],
            w[(W_X + I_VH + 1) * LANES + ln],
            w[W_F * LANES + ln],
            w[(W_F + 1) * LANES + ln],
            gx,
            gy,
            w[W_T * LANES + ln],
        )
        a = W_ACC * LANES + ln
        _add_lane(w, a + ACC_N * LANES, terms, on)
        w[a + ACC_GAMMA * LANES] += math.sqrt(gx * gx + gy * gy) if on else 0.0
        _add_lane(w, a + ACC_H_N * LANES, terms, on_h)


@inner
def _advance_goals(w, iw):
    """Goal switching at a control tick, every lane (:func:`~aeroguide.control.waypoints.
    advance_goal` on the goal held in the work array); returns how many lanes switched."""
    moved = 0
    for ln in range(LANES):
        gi = iw[IW_GI * LANES + ln]
        new = advance_goal(
            w[(W_X + I_PH) * LANES + ln],
            w[(W_X + I_PH + 1) * LANES + ln],
            w[W_GOAL * LANES + ln],
            w[(W_GOAL + 1) * LANES + ln],
            gi,
            iw[IW_LAST * LANES + ln],
            w[W_RADIUS * LANES + ln],
        )
        iw[IW_GI * LANES + ln] = new
        moved += new - gi
    return moved


@inner
def _load_goals(w, iw, goals, j0, n):
    """Copy each lane's current goal (index in the integer work array) from ``goals``."""
    for ln in range(LANES):
        j = j0 + min(ln, n - 1)
        gi = iw[IW_GI * LANES + ln]
        w[W_GOAL * LANES + ln] = goals[j, gi, 0]
        w[(W_GOAL + 1) * LANES + ln] = goals[j, gi, 1]


@kernel
def run_lanes(j0, j1, scen, grid, x_final, acc):
    """Simulate scenarios ``j0..j1-1`` (at most ``LANES``) of a group side by side.

    The arguments are those of :func:`aeroguide.sim.kernel.run_block` (without recording).
    Lanes past ``j1`` repeat the last scenario and are discarded.
    """
    x0, theta, ctheta, law = scen.x0, scen.theta, scen.ctheta, scen.law
    goals, n_goals, radius = scen.goals, scen.n_goals, scen.radius
    u_h, delta, win_start, half_start = scen.u_h, scen.delta, scen.win_start, scen.half_start
    dt, substeps, n_ctrl, rk_a, rk_b, continuous = grid
    # One buffer for both work arrays, so that the compiler sees that their rows are
    # disjoint (two allocations would need run-time alias checks in every lane loop).
    buf = np.zeros((N_ROWS + N_IROWS) * LANES)
    w = buf[: N_ROWS * LANES]
    iw = buf[N_ROWS * LANES :].view(np.int64)
    n = j1 - j0
    first_win = win_start[j0]
    diagonal = True
    for ln in range(LANES):
        j = j0 + min(ln, n - 1)
        for i in range(NX):
            w[(W_X + i) * LANES + ln] = x0[j, i]
        for i in range(3):
            w[(W_U + 3 + i) * LANES + ln] = u_h[j, i]
            w[(W_U + 6 + i) * LANES + ln] = delta[j, i]
        for i in range(N_THETA):
            w[(W_TH + i) * LANES + ln] = theta[j, i]
        for i in range(N_CTHETA):
            w[(W_CT + i) * LANES + ln] = ctheta[j, i]
        iw[IW_LAW * LANES + ln] = law[j]
        iw[IW_WIN * LANES + ln] = win_start[j]
        iw[IW_HALF * LANES + ln] = half_start[j]
        iw[IW_LAST * LANES + ln] = n_goals[j] - 1
        w[W_RADIUS * LANES + ln] = radius[j]
        first_win = min(first_win, win_start[j])
        diagonal = diagonal and diagonal_plant(theta[j])
    _load_goals(w, iw, goals, j0, n)
    n_steps = n_ctrl * substeps
    k = 0
    for _ in range(n_ctrl + 1):
        if _advance_goals(w, iw) > 0:  # goals advance on arrival at control ticks
            _load_goals(w, iw, goals, j0, n)
        for s in range(substeps):
            _first_stage(w, iw, rk_b[0] * dt, s == 0 or continuous, continuous, diagonal)
            for st in range(1, rk_b.shape[0]):
                _later_stage(w, iw, rk_a[st] * dt, rk_b[st] * dt, continuous, diagonal)
            if k >= first_win:
                _accumulate(w, iw, k)
            if k == n_steps:
                break
            for ln in range(LANES):
                _put12(w, W_X, ln, _get12(w, W_XN, ln))
            k += 1
    for ln in range(n):
        for i in range(NX):
            x_final[j0 + ln, i] = w[(W_X + i) * LANES + ln]
        for i in range(N_ACC):
            acc[j0 + ln, i] = w[(W_ACC + i) * LANES + ln]


@parallel_kernel
def run_batch(scen, grid, x_final, acc):
    """Simulate a group of scenarios sharing one time grid, ``LANES`` at a time per thread
    (:func:`run_lanes`; same arguments); final states and metric sums only."""
    m = scen[0].shape[0]
    for b in prange((m + LANES - 1) // LANES):
        run_lanes(b * LANES, min(m, (b + 1) * LANES), scen, grid, x_final, acc)
