"""The batch kernel: scenarios advanced side by side, one per SIMD lane.

:func:`aeroguide.sim.kernel.run_block` runs one scenario after another: each step is a chain
of dependent operations (square roots and divisions in the cable and the saturation), so a
core spends most of its time waiting on latencies. Here ``LANES`` scenarios of a group (one
time grid) are advanced together: for every integrator stage, an innermost loop over the
lanes runs the same inlined equations (:func:`aeroguide.model.system.plant_rhs`,
:func:`aeroguide.control.guidance.guidance_law`) as the single-run loop. The body of that
loop is straight-line code over one work array, so LLVM compiles it to vector instructions
(four lanes per AVX2 instruction) and the independent lanes fill the pipelines.

The arithmetic per lane is that of :func:`~aeroguide.sim.kernel.rk_step`, operation for
operation, so a batch member equals its single run bitwise (``tests/sim/test_lanes.py``).

Work array
----------
One flat float array ``w`` of ``N_ROWS * LANES`` entries, lane-major: row ``r`` of lane
``ln`` is ``w[r * LANES + ln]``. Because ``LANES`` is a compile-time constant, the rows are
provably disjoint, which is what lets the loop vectorise without run-time alias checks. The
``W_*`` constants below name the first row of each block.

Tuples are read and written with explicit indices only: indexing a tuple with a loop
variable compiles to a switch, which stops the vectoriser.
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from aeroguide._jit import inner, kernel, parallel_kernel
from aeroguide.control.guidance import N_CTHETA, guidance_law
from aeroguide.control.waypoints import advance_goal
from aeroguide.model.layout import N_THETA
from aeroguide.model.system import plant_rhs
from aeroguide.sim.kernel import (
    ACC_ERR,
    ACC_ERR2,
    ACC_FORCE,
    ACC_GAMMA,
    ACC_H_ERR,
    ACC_H_FORCE,
    ACC_H_N,
    ACC_H_SLACK,
    ACC_H_SPEED,
    ACC_N,
    ACC_SLACK,
    ACC_SPEED,
    ACC_SPEED2,
    N_ACC,
    _axpy,
    _blend,
    _ideal_measurement,
)
from aeroguide.state import I_PH, I_VH, NU, NX

LANES = 16
"""Scenarios per work array (a multiple of the vector width; 8–64 measure the same)."""

W_X = 0  # state at the sample, 12 rows
W_XN = W_X + NX  # next state, accumulated over the stages, 12 rows
W_K = W_XN + NX  # derivative of the last stage, 12 rows
W_U = W_K + NX  # held input [u_A, u_H, δ], 9 rows
W_G = W_U + NU  # γ held since the last control tick, 3 rows
W_F = W_G + 3  # cable force on the human at the sample, 3 rows
W_T = W_F + 3  # cable tension at the sample
W_GOAL = W_T + 1  # planar goal being tracked, 2 rows
W_GI = W_GOAL + 2  # its index (as a float)
W_WIN = W_GI + 1  # first sample of the metrics window (as a float)
W_HALF = W_WIN + 1  # first sample of its second half (as a float)
W_TH = W_HALF + 1  # plant parameters theta, N_THETA rows
W_CT = W_TH + N_THETA  # controller parameters, N_CTHETA rows
W_ACC = W_CT + N_CTHETA  # running metric sums, N_ACC rows
N_ROWS = W_ACC + N_ACC
assert (N_THETA, N_CTHETA) == (32, 13), "update _theta and _ctheta to the parameter layout"


@inner
def _get4(w, r, ln):
    """Rows ``r..r+3`` of lane ``ln`` as a 4-tuple."""
    return (
        w[r * LANES + ln],
        w[(r + 1) * LANES + ln],
        w[(r + 2) * LANES + ln],
        w[(r + 3) * LANES + ln],
    )


@inner
def _get12(w, r, ln):
    """Rows ``r..r+11`` of lane ``ln`` as a 12-tuple (a state)."""
    return _get4(w, r, ln) + _get4(w, r + 4, ln) + _get4(w, r + 8, ln)


@inner
def _get9(w, r, ln):
    """Rows ``r..r+8`` of lane ``ln`` as a 9-tuple (an input)."""
    return _get4(w, r, ln) + _get4(w, r + 4, ln) + (w[(r + 8) * LANES + ln],)


@inner
def _theta(w, ln):
    """The plant parameters of lane ``ln`` as an ``N_THETA``-tuple."""
    r = W_TH
    return _get12(w, r, ln) + _get12(w, r + 12, ln) + _get4(w, r + 24, ln) + _get4(w, r + 28, ln)


@inner
def _ctheta(w, ln):
    """The controller parameters of lane ``ln`` as an ``N_CTHETA``-tuple."""
    return _get12(w, W_CT, ln) + (w[(W_CT + 12) * LANES + ln],)  # noqa: RUF005 (numba)


@inner
def _law(w, ln, x):
    """The guidance law of lane ``ln`` at the state ``x``: ``(γ, u_A)``, ideal sensing."""
    goal_x, goal_y = w[W_GOAL * LANES + ln], w[(W_GOAL + 1) * LANES + ln]
    return guidance_law(_ideal_measurement(x), goal_x, goal_y, _ctheta(w, ln))


@inner
def _put12(w, r, ln, t):
    """Store the 12-tuple ``t`` in rows ``r..r+11`` of lane ``ln``."""
    i0 = r * LANES + ln
    w[i0] = t[0]
    w[i0 + LANES] = t[1]
    w[i0 + 2 * LANES] = t[2]
    w[i0 + 3 * LANES] = t[3]
    w[i0 + 4 * LANES] = t[4]
    w[i0 + 5 * LANES] = t[5]
    w[i0 + 6 * LANES] = t[6]
    w[i0 + 7 * LANES] = t[7]
    w[i0 + 8 * LANES] = t[8]
    w[i0 + 9 * LANES] = t[9]
    w[i0 + 10 * LANES] = t[10]
    w[i0 + 11 * LANES] = t[11]


@inner
def _first_stage(w, h_b, c_first):
    """Stage 1 at the sample, every lane: the law (sampled if ``c_first`` is 1), the cable,
    ``x⁺ = x + h_b·k_1``; keeps what holds at the sample (γ, f_c, t_c, the applied input)."""
    for ln in range(LANES):
        x = _get12(w, W_X, ln)
        g, u_a = _law(w, ln, x)
        u = _blend(_get9(w, W_U, ln), c_first, u_a)
        k, tension, f = plant_rhs(x, u, _theta(w, ln))
        _put12(w, W_K, ln, k)
        _put12(w, W_XN, ln, _axpy(x, h_b, k))
        w[W_U * LANES + ln] = u[0]  # the applied u_A becomes the held one
        w[(W_U + 1) * LANES + ln] = u[1]
        w[(W_U + 2) * LANES + ln] = u[2]
        w[W_G * LANES + ln] += c_first * (g[0] - w[W_G * LANES + ln])
        w[(W_G + 1) * LANES + ln] += c_first * (g[1] - w[(W_G + 1) * LANES + ln])
        w[(W_G + 2) * LANES + ln] += c_first * (g[2] - w[(W_G + 2) * LANES + ln])
        w[W_F * LANES + ln] = f[0]
        w[(W_F + 1) * LANES + ln] = f[1]
        w[(W_F + 2) * LANES + ln] = f[2]
        w[W_T * LANES + ln] = tension


@inner
def _later_stage(w, h_a, h_b, c):
    """A later stage, every lane: ``k = f(x + h_a·k_prev)``, ``x⁺ += h_b·k``."""
    for ln in range(LANES):
        xt = _axpy(_get12(w, W_X, ln), h_a, _get12(w, W_K, ln))
        _, u_a = _law(w, ln, xt)
        k, _, _ = plant_rhs(xt, _blend(_get9(w, W_U, ln), c, u_a), _theta(w, ln))
        _put12(w, W_K, ln, k)
        _put12(w, W_XN, ln, _axpy(_get12(w, W_XN, ln), h_b, k))


@inner
def _accumulate(w, k):
    """Add sample ``k`` to the metric sums of the lanes whose window has begun (the same
    definitions and order of operations as :func:`aeroguide.sim.kernel.run_block`)."""
    for ln in range(LANES):
        on = k >= w[W_WIN * LANES + ln]
        on_h = k >= w[W_HALF * LANES + ln]
        vx, vy = w[(W_X + I_VH) * LANES + ln], w[(W_X + I_VH + 1) * LANES + ln]
        fx, fy = w[W_F * LANES + ln], w[(W_F + 1) * LANES + ln]
        gx, gy = w[W_G * LANES + ln], w[(W_G + 1) * LANES + ln]
        speed2 = vx * vx + vy * vy
        ex = gx - fx
        ey = gy - fy
        err2 = ex * ex + ey * ey
        speed = math.sqrt(speed2)
        force = math.sqrt(fx * fx + fy * fy)
        err = math.sqrt(err2)
        slack = 1.0 if w[W_T * LANES + ln] == 0.0 else 0.0
        a = W_ACC * LANES + ln
        w[a + ACC_N * LANES] += 1.0 if on else 0.0
        w[a + ACC_SPEED * LANES] += speed if on else 0.0
        w[a + ACC_SPEED2 * LANES] += speed2 if on else 0.0
        w[a + ACC_FORCE * LANES] += force if on else 0.0
        w[a + ACC_ERR * LANES] += err if on else 0.0
        w[a + ACC_ERR2 * LANES] += err2 if on else 0.0
        w[a + ACC_SLACK * LANES] += slack if on else 0.0
        w[a + ACC_GAMMA * LANES] += math.sqrt(gx * gx + gy * gy) if on else 0.0
        w[a + ACC_H_N * LANES] += 1.0 if on_h else 0.0
        w[a + ACC_H_SPEED * LANES] += speed if on_h else 0.0
        w[a + ACC_H_FORCE * LANES] += force if on_h else 0.0
        w[a + ACC_H_ERR * LANES] += err if on_h else 0.0
        w[a + ACC_H_SLACK * LANES] += slack if on_h else 0.0


@kernel
def run_lanes(j0, j1, scen, grid, x_final, acc):
    """Simulate scenarios ``j0..j1-1`` (at most ``LANES``) of a group side by side.

    The arguments are those of :func:`aeroguide.sim.kernel.run_block` (without recording).
    Lanes past ``j1`` repeat the last scenario and are discarded.
    """
    x0, theta, ctheta, goals, n_goals, radius, u_h, delta, win_start, half_start = scen
    dt, substeps, n_ctrl, rk_a, rk_b, continuous = grid
    w = np.zeros(N_ROWS * LANES)
    n = j1 - j0
    first_win = win_start[j0]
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
        w[W_WIN * LANES + ln] = win_start[j]
        w[W_HALF * LANES + ln] = half_start[j]
        first_win = min(first_win, win_start[j])
    n_steps = n_ctrl * substeps
    c = 1.0 if continuous else 0.0
    k = 0
    for _ in range(n_ctrl + 1):
        for ln in range(LANES):  # goals advance on arrival at control ticks
            j = j0 + min(ln, n - 1)
            gi = int(w[W_GI * LANES + ln])
            gi = advance_goal(
                w[(W_X + I_PH) * LANES + ln],
                w[(W_X + I_PH + 1) * LANES + ln],
                goals[j, gi, 0],
                goals[j, gi, 1],
                gi,
                n_goals[j] - 1,
                radius[j],
            )
            w[W_GI * LANES + ln] = gi
            w[W_GOAL * LANES + ln] = goals[j, gi, 0]
            w[(W_GOAL + 1) * LANES + ln] = goals[j, gi, 1]
        for s in range(substeps):
            c_first = 1.0 if (s == 0 or continuous) else 0.0
            _first_stage(w, rk_b[0] * dt, c_first)
            for st in range(1, rk_b.shape[0]):
                _later_stage(w, rk_a[st] * dt, rk_b[st] * dt, c)
            if k >= first_win:
                _accumulate(w, k)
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
