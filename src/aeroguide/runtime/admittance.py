"""The admittance filter of the runtime: the reference the position controller tracks.

On the paper's robot the onboard PC runs "the admittance filter together with a MPC position
controller" (section ``sec:experimental_validation``), rendering ``eqn:admittance``::

    M_A a_ref = −B_A v_ref − f_c + u_A

with the *measured* force: the sensor between cable and drone measures the force on the robot,
``−f_c`` (``eqn:cableForce``: ``f_c`` acts on the human), so ``f_c = −(measured force)``.
The acceleration is :func:`aeroguide.model.robot.robot_accel`, the simulator's own equation
(δ = 0: the model error is what the real robot adds, not part of the filter).

**Integrator.** Between two set-points the force and u_A are *held* (zero-order hold: the
newest wrench at a step is used until the next step) and ``(p_ref, v_ref)`` is advanced by the
classical RK4 on ``ṗ = v, v̇ = a(v)``. With the input held the ODE is linear with time constant
``M_A/B_A`` (0.38 s for the paper's 5 kg, 13 kg/s), so at h = 1.25 ms RK4 is exact to round-off
(relative error ~ (h B_A/M_A)⁵/120 per step). An interval longer than one period (a late
step) is split into equal sub-steps of at most one period.

**Limits** (``OutputLimits``), applied per (sub-)step, counted and reported, never silent:

- acceleration: if the velocity change of a step exceeds ``max_accel · h`` in norm it is scaled
  to that norm (direction kept);
- speed: if ``‖v_ref‖ > max_speed`` it is scaled to ``max_speed``;
- if either acted, the position is re-integrated with the trapezoid rule on the limited velocity,
  ``p⁺ = p + h (v + v⁺)/2``, so that p, v stay consistent.

**Braking** (DEGRADED, :func:`brake_step`): the velocity ramps to zero at ``max_accel`` along
its own direction (``‖Δv‖ = min(‖v‖, max_accel · h)``), the position by the trapezoid rule; once
at rest the reference holds its position.

Examples
--------
With a constant input the filter settles at ``v = (u_A − f_c) / B_A``:

>>> import numpy as np
>>> from aeroguide import Scenario
>>> from aeroguide.model.system import pack_plant
>>> theta = pack_plant(Scenario())
>>> state = np.zeros(6)
>>> flags = advance_reference(state, (0.0, 0.0, 0.0), (13.0, 0.0, 0.0), theta, 10.0, 1e-3, 1e9, 1e9)
>>> np.round(state[3:], 6).tolist(), flags
([1.0, 0.0, 0.0], 0)
"""

from __future__ import annotations

import math

from aeroguide._jit import inner, kernel
from aeroguide.model.robot import robot_accel

LIMITED_ACCEL = 1
"""Flag: the acceleration limit acted in the step."""
LIMITED_SPEED = 2
"""Flag: the speed limit acted in the step."""


@inner
def reference_accel(v, f, u, theta):
    """``a = M_A⁻¹(−B_A v − f_c + u_A)`` [m/s²] (``eqn:admittance``) through ``robot_accel``.

    ``v``: reference velocity [m/s], ``f``: cable force on the human f_c [N], ``u``: u_A [N],
    all 3-tuples; ``theta`` from :func:`aeroguide.model.system.pack_plant`.
    """
    x = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, v[0], v[1], v[2])
    uu = (u[0], u[1], u[2], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # [u_A, u_H, δ], δ = 0
    return robot_accel(x, f, uu, theta)


@inner
def _add(a, h, b):
    return (a[0] + h * b[0], a[1] + h * b[1], a[2] + h * b[2])


@inner
def _norm(a):
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


@inner
def rk4_step(p, v, f, u, theta, h):
    """One classical RK4 step of ``ṗ = v, v̇ = a(v)`` with f, u held; returns ``(p⁺, v⁺)``."""
    a1 = reference_accel(v, f, u, theta)
    v2 = _add(v, 0.5 * h, a1)
    a2 = reference_accel(v2, f, u, theta)
    v3 = _add(v, 0.5 * h, a2)
    a3 = reference_accel(v3, f, u, theta)
    v4 = _add(v, h, a3)
    a4 = reference_accel(v4, f, u, theta)
    s = h / 6.0
    p_next = (
        p[0] + s * (v[0] + 2.0 * v2[0] + 2.0 * v3[0] + v4[0]),
        p[1] + s * (v[1] + 2.0 * v2[1] + 2.0 * v3[1] + v4[1]),
        p[2] + s * (v[2] + 2.0 * v2[2] + 2.0 * v3[2] + v4[2]),
    )
    v_next = (
        v[0] + s * (a1[0] + 2.0 * a2[0] + 2.0 * a3[0] + a4[0]),
        v[1] + s * (a1[1] + 2.0 * a2[1] + 2.0 * a3[1] + a4[1]),
        v[2] + s * (a1[2] + 2.0 * a2[2] + 2.0 * a3[2] + a4[2]),
    )
    return p_next, v_next


@inner
def limit_step(p, v, p_next, v_next, h, max_accel, max_speed):
    """Apply the acceleration and speed limits to a step; returns ``(p⁺, v⁺, flags)``."""
    flags = 0
    dv = (v_next[0] - v[0], v_next[1] - v[1], v_next[2] - v[2])
    n = _norm(dv)
    if n > max_accel * h:
        v_next = _add(v, max_accel * h / n, dv)
        flags |= LIMITED_ACCEL
    s = _norm(v_next)
    if s > max_speed:
        c = max_speed / s
        v_next = (c * v_next[0], c * v_next[1], c * v_next[2])
        flags |= LIMITED_SPEED
    if flags:
        p_next = (
            p[0] + 0.5 * h * (v[0] + v_next[0]),
            p[1] + 0.5 * h * (v[1] + v_next[1]),
            p[2] + 0.5 * h * (v[2] + v_next[2]),
        )
    return p_next, v_next, flags


@inner
def brake_step(p, v, h, max_accel):
    """Decelerate towards rest at ``max_accel`` for ``h`` [s]; returns ``(p⁺, v⁺)``."""
    s = _norm(v)
    if s == 0.0:
        return p, v
    c = 1.0 - min(s, max_accel * h) / s
    v_next = (c * v[0], c * v[1], c * v[2])
    p_next = (
        p[0] + 0.5 * h * (v[0] + v_next[0]),
        p[1] + 0.5 * h * (v[1] + v_next[1]),
        p[2] + 0.5 * h * (v[2] + v_next[2]),
    )
    return p_next, v_next


@inner
def substeps(h, period):
    """Number of equal sub-steps of at most ``period`` covering ``h`` [s] (0 for h ≤ 0)."""
    if not h > 0.0:
        return 0
    return max(1, math.ceil(h / period - 1e-9))


@inner
def integrate(p, v, f, u, theta, h, period, max_accel, max_speed, braking):
    """Advance the reference by ``h`` [s]: admittance (RK4, limits) or braking.

    Returns ``(p⁺, v⁺, flags)`` with the OR of the limit flags of the sub-steps.
    """
    n = substeps(h, period)
    flags = 0
    if n == 0:
        return p, v, flags
    hs = h / n
    for _ in range(n):
        if braking:
            p, v = brake_step(p, v, hs, max_accel)
        else:
            p_next, v_next = rk4_step(p, v, f, u, theta, hs)
            p, v, fl = limit_step(p, v, p_next, v_next, hs, max_accel, max_speed)
            flags |= fl
    return p, v, flags


@kernel
def advance_reference(state, f, u, theta, h, period, max_accel, max_speed, braking=False):
    """Array form of :func:`integrate` for tests and offline use.

    ``state`` = ``[p_ref, v_ref]`` (6,) is advanced in place by ``h`` [s] with the cable force
    on the human ``f`` and u_A ``u`` (3-tuples) held, or braking; returns the limit flags.
    """
    p = (state[0], state[1], state[2])
    v = (state[3], state[4], state[5])
    p, v, flags = integrate(p, v, f, u, theta, h, period, max_accel, max_speed, braking)
    for i in range(3):
        state[i] = p[i]
        state[3 + i] = v[i]
    return flags
