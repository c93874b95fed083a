"""The b_A limit search of :func:`aeroguide.analysis.linear_report.b_a_limits` (secant rounds
on the stability margin, the walk boundary found on its own) against a plain geometric
bisection of the stable set on the same grid, to the search's documented tolerance RTOL."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aeroguide import Scenario
from aeroguide.analysis.linear_report import B_A_CAP, B_A_FLOOR, B_A_GRID, RTOL, b_a_limits
from aeroguide.analysis.node_loop import node_spectrum
from aeroguide.analysis.stop_go import walking_spectrum
from aeroguide.realism import Realism, Subject

GRID = {"sim.dt": 0.00125, "sim.control_dt": 0.01}


def bisection_limits(scenario, evaluate):
    """The reference: the grid, then one-point geometric bisection on ``stable`` to RTOL."""

    def stable(b):
        return bool(evaluate([scenario.with_updates({"robot.b_a": float(b)})]).stable[0])

    grid = np.geomspace(B_A_FLOOR, B_A_CAP, B_A_GRID)
    ok = evaluate([scenario.with_updates({"robot.b_a": float(b)}) for b in grid]).stable

    def refine(lo, hi, lo_stable):
        while hi / lo > 1.0 + RTOL:
            mid = math.sqrt(lo * hi)
            lo, hi = (mid, hi) if stable(mid) == lo_stable else (lo, mid)
        return lo if lo_stable else hi

    i_hi, i_lo = np.flatnonzero(ok)[-1], np.flatnonzero(ok)[0]
    b_max = None if i_hi == B_A_GRID - 1 else refine(grid[i_hi], grid[i_hi + 1], True)
    b_min = None if i_lo == 0 else refine(grid[i_lo - 1], grid[i_lo], False)
    return b_max, b_min


def _check(new, ref, stable_at):
    for b, r in zip(new, ref, strict=True):
        assert (b is None) == (r is None)
        if b is not None:
            assert b == pytest.approx(r, rel=RTOL)
            assert stable_at(b)  # the limit returned is on the stable side


@pytest.mark.parametrize("law", ["gamma", "gamma_h"])
def test_node_loop_limits_match_a_plain_bisection(law):
    s = Scenario().with_updates({**GRID, "controller.law": law})
    r = Realism()

    def ev(sc):
        return node_spectrum(sc, r, vectors=False)

    def stable_at(b):
        return bool(ev([s.with_updates({"robot.b_a": b})]).stable[0])

    new = b_a_limits(s, ev)
    assert new[0] is not None and new[1] is not None  # both ends are refined
    _check(new, bisection_limits(s, ev), stable_at)


def test_reactive_limits_match_a_plain_bisection_with_the_walk_boundary():
    # Γ's upper limit is where the subject stops walking (γ − b_A v̄ = f_perceive): found on
    # the cheap walk test, one spectrum at its walking end
    from aeroguide.analysis.linear_report import _walks

    s = Scenario().with_updates({**GRID, "robot.b_a": 13.0})
    sub = Subject(m_h=75.0, b_h=30.0, v_target=0.1, reaction_delay=0.02, f_perceive=0.3)
    s = s.with_updates({"human.m_h": sub.m_h, "human.b_h": sub.b_h})
    r = Realism()

    def ev(sc):
        return walking_spectrum(sc, r, sub, vectors=False)

    def stable_at(b):
        return bool(ev([s.with_updates({"robot.b_a": b})]).stable[0])

    new = b_a_limits(s, ev, admissible=_walks(s, sub))
    assert new[0] == pytest.approx((3.0 - 0.3) / 0.1, rel=RTOL)  # the walk boundary
    _check(new, bisection_limits(s, ev), stable_at)
