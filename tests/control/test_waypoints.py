"""Goal sequencing through waypoints, in isolation and in closed loop."""

import numpy as np
import pytest

from aeroguide import Scenario, simulate
from aeroguide.control import advance_goal
from aeroguide.control.waypoints import goals_array

GOALS = np.array([[2.0, 0.0, 0.0], [2.0, 2.0, 0.0], [0.0, 2.0, 0.0]])


def _advance(p, goals, index, radius):
    """The compiled arrival test for a human at planar position ``p``."""
    return advance_goal(
        float(p[0]),
        float(p[1]),
        float(goals[index, 0]),
        float(goals[index, 1]),
        index,
        goals.shape[0] - 1,
        radius,
    )


def test_switches_only_inside_the_arrival_radius():
    r = 0.25
    assert _advance((2.0 - 0.26, 0.0), GOALS, 0, r) == 0
    assert _advance((2.0 - 0.24, 0.0), GOALS, 0, r) == 1
    assert _advance((2.0, 0.0), GOALS, 0, r) == 1
    assert _advance((2.0 - r, 0.0), GOALS, 0, r) == 0  # strict inequality
    assert _advance((2.1, 0.1), GOALS, 0, r) == 1  # planar distance sqrt(0.02) < r
    assert _advance((2.0, 0.3), GOALS, 0, r) == 0


def test_advances_one_goal_at_a_time_and_keeps_the_last():
    near_all = np.array([[0.0, 0.0, 0.0]] * 3)
    p = (0.0, 0.0)
    assert _advance(p, near_all, 0, 0.25) == 1
    assert _advance(p, near_all, 1, 0.25) == 2
    assert _advance(p, near_all, 2, 0.25) == 2  # the final goal is regulated to
    single = np.array([[0.0, 0.0, 0.0]])
    assert _advance(p, single, 0, 0.25) == 0


def test_goals_array_shape_and_order():
    s = Scenario().with_updates(
        {
            "reference.waypoints": [(1.0, 0.0, 0.0), (1.0, 1.0, 0.0)],
            "reference.p_h": (0.0, 1.0, 0.0),
        }
    )
    g = goals_array(s.reference.goals)
    assert g.shape == (3, 3) and g.flags.c_contiguous
    np.testing.assert_array_equal(g[-1], s.reference.p_h)
    assert goals_array([1.0, 2.0, 0.0]).shape == (1, 3)


def _route(law: str, mode: str) -> Scenario:
    return Scenario().with_updates(
        {
            "sim.duration": 30.0,
            "sim.control_mode": mode,
            "sim.control_dt": 0.01,
            "sim.record_dt": 0.0,  # every physics step: the switches are located per step
            "controller.law": law,
            "human.b_h": 15.0,
            "controller.gamma_max": 6.0,
            "controller.k_h": 6.0,
            "reference.waypoints": GOALS[:2].tolist(),
            "reference.p_h": GOALS[2].tolist(),
            "reference.arrival_radius": 0.5,
        }
    )


@pytest.mark.parametrize(("law", "mode"), [("gamma", "zoh"), ("gamma_h", "continuous")])
def test_simulation_passes_through_two_waypoints(law, mode):
    s = _route(law, mode)
    res = simulate(s)
    gi = res.goal_index
    assert gi[0] == 0 and gi[-1] == 2
    assert np.all(np.diff(gi) >= 0) and np.all(np.diff(gi) <= 1)
    steps = np.flatnonzero(np.diff(gi)) + 1  # first sample with the new goal
    assert steps.size == 2
    substeps = s.sim.substeps
    for k in steps:
        # switches happen at control ticks, when the human is inside the radius of the
        # goal it was tracking
        assert k % substeps == 0
        previous = GOALS[gi[k - 1]]
        assert np.hypot(*(res.p_h[k, :2] - previous[:2])) < s.reference.arrival_radius
        assert np.hypot(*(res.p_h[k - substeps, :2] - previous[:2])) >= (s.reference.arrival_radius)
    # the law tracks the current goal: far from it, γ points at it (saturated at 6 N)
    k = steps[0] + 100
    to_goal = GOALS[1][:2] - res.p_r[k, :2]
    assert res.gamma[k, :2] @ to_goal > 0
