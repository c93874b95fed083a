"""The one fixed-step integrator (aeroguide.sim.integrator): each tableau's step on the test
equation x' = λx is its stability polynomial R(hλ), exactly the Taylor polynomial of e^{hλ} of
the method's order (Euler 1, midpoint 2, classical RK4 4)."""

import math

import numba
import pytest

from aeroguide._jit import inner
from aeroguide.sim.integrator import explicit_rk, tableau


@inner
def _linear(x, tau, args):
    lam, _ = args
    return (lam * x[0], lam * x[1])


_step = explicit_rk(_linear, n=2)


@numba.njit
def _run(x0, lam, h, rk_a, rk_b, n):
    x = (x0, 2.0 * x0)
    for _ in range(n):
        x = _step(x, _linear(x, 0.0, (lam, 0.0)), h, rk_a, rk_b, (lam, 0.0))
    return x


@pytest.mark.parametrize(("method", "order"), [("euler", 1), ("rk2", 2), ("rk4", 4)])
@pytest.mark.parametrize("z", [-0.3, 0.1])
def test_a_step_is_the_stability_polynomial(method, order, z):
    r = sum(z**i / math.factorial(i) for i in range(order + 1))
    x = _run(1.5, z / 0.01, 0.01, *tableau(method), 1)
    assert x[0] == pytest.approx(1.5 * r, rel=1e-14)
    assert x[1] == pytest.approx(3.0 * r, rel=1e-14)


@pytest.mark.parametrize(("method", "order"), [("euler", 1), ("rk2", 2), ("rk4", 4)])
def test_the_global_error_falls_with_the_methods_order(method, order):
    # x' = -x on [0, 1]: halving h divides the error at t = 1 by about 2^order.
    errors = [
        abs(_run(1.0, -1.0, 1.0 / n, *tableau(method), n)[0] - math.exp(-1.0)) for n in (20, 40)
    ]
    assert errors[0] / errors[1] == pytest.approx(2.0**order, rel=0.1)
