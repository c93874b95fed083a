"""The one fixed-step integrator of the simulators: explicit Runge–Kutta from a tableau.

Euler, the explicit midpoint rule (RK2) and the classical RK4 all have the form
``k_1 = f(x)``, ``k_s = f(x + a_s h k_{s-1})``, ``x⁺ = x + h Σ b_s k_s`` (:func:`tableau`),
so one stage loop, :func:`explicit_rk`, serves all three. It is specialised at import time
for a right-hand side (a factory: numba inlines the right-hand side into the loop) and used
by the single-run loop (:func:`aeroguide.sim.kernel.rk_step`), the SIL plant
(:func:`aeroguide.sim.plant.advance`) and the realistic loop's 21-state
(:mod:`aeroguide.sim.realistic_kernel`). The batch kernel (:mod:`aeroguide.sim.lanes`) runs the
same stages in the same order of operations over its lanes, stage by stage (a loop over
lanes inside each stage is what vectorises), with the same :func:`axpy`.

Examples
--------
>>> import numpy as np
>>> a, b = tableau("rk4")
>>> a.tolist(), float(b.sum())
([0.0, 0.5, 0.5, 1.0], 1.0)
"""

from __future__ import annotations

import numpy as np

from aeroguide._jit import inner, unrolled_tuple
from aeroguide.state import NX

__all__ = ["axpy", "axpy_of", "explicit_rk", "tableau"]

TABLEAUX = {
    "euler": ([0.0], [1.0]),
    "rk2": ([0.0, 0.5], [0.0, 1.0]),
    "rk4": ([0.0, 0.5, 0.5, 1.0], [1 / 6, 1 / 3, 1 / 3, 1 / 6]),
}
"""Coefficients ``(a, b)`` of each method (``a_s`` is also the stage's time offset / h)."""


def tableau(method: str) -> tuple[np.ndarray, np.ndarray]:
    """Coefficients ``(a, b)`` of a fixed-step explicit Runge–Kutta method (see the module
    notes): ``"euler"``, ``"rk2"`` or ``"rk4"``."""
    a, b = TABLEAUX[method]
    return np.array(a), np.array(b)


_AXPY = {}


def axpy_of(n: int):
    """``axpy(x, h, k) = x + h·k`` for tuples of ``n`` floats (one per size, generated)."""
    if n not in _AXPY:
        _AXPY[n] = unrolled_tuple("axpy", "x, h, k", "x[{i}] + h * k[{i}]", n)
    return _AXPY[n]


axpy = axpy_of(NX)
"""``x + h·k`` for state tuples (12 entries)."""


def explicit_rk(stage, n: int = NX, axpy=None):
    """The step of an explicit Runge–Kutta method of :func:`tableau` for ``stage``.

    Parameters
    ----------
    stage : inner function ``stage(x, tau, args) -> k``
        The right-hand side at the stage point ``x`` (an ``n``-tuple), a time ``tau`` [s]
        after the step's start, with the caller's ``args``; returns the derivative.
    n : int, default 12
        Length of the state tuple (the closed loop's ``NX``; another size for another ODE).
    axpy : inner function ``axpy(x, h, k)``, optional
        How the stage points and the sum are formed (default :func:`axpy_of` ``(n)``; the
        ideal loop passes :data:`aeroguide.model.fused.fma_axpy`).

    Returns
    -------
    inner function ``step(x, k1, h, rk_a, rk_b, args) -> x⁺``
        One step of ``h`` [s] from ``x``, given the first stage ``k1 = f(x)``: the caller
        evaluates the first stage itself, at the sample, where it also takes what it
        records (the law, the cable force).
    """

    axpy = axpy or axpy_of(n)

    @inner
    def step(x, k1, h, rk_a, rk_b, args):
        x_next = axpy(x, rk_b[0] * h, k1)
        k = k1
        for st in range(1, rk_b.shape[0]):
            k = stage(axpy(x, rk_a[st] * h, k), rk_a[st] * h, args)
            x_next = axpy(x_next, rk_b[st] * h, k)
        return x_next

    return step
