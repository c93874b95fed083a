"""The stability conditions across members (analysis.stability_many) against the per-member
function they replace (analysis.stability.unstable_reasons), reason for reason."""

import numpy as np

from aeroguide.analysis.stability import unstable_reasons
from aeroguide.analysis.stability_many import unstable_reasons_many
from aeroguide.params import Scenario, dotted_grid
from aeroguide.sim.gating import unstable_reasons_of


def _per_member(grid):
    return [tuple(unstable_reasons(s)) for s in grid]


def test_the_gamma_h_bound_b_a_below_4_b_h_is_decided_member_by_member():
    # thm:stability:velFeedback:diagonalDamping: stable for 0 < b_A < 4 b_H; the grid holds
    # b_A = 4 b_H exactly (fails: the margin is zero), and points just either side of it.
    b_h = [10.0, 25.0, 60.0]
    b_a = sorted({*np.linspace(5.0, 250.0, 23).tolist(), 40.0, 100.0, 240.0, 39.999999, 40.000001})
    grid = dotted_grid(
        Scenario(),
        {"controller.law": ["gamma", "gamma_h"], "human.b_h": b_h, "robot.b_a": b_a},
    )
    got = unstable_reasons_many(grid)
    assert got == _per_member(grid)
    for s, reasons in zip(grid, got, strict=True):  # the closed form, independently
        expected_unstable = s.controller.law == "gamma_h" and s.robot.b_a >= 4 * s.human.b_h
        assert bool(reasons) == expected_unstable, (s.human.b_h, s.robot.b_a)


def test_full_matrices_use_the_planar_schur_complement():
    # Non-diagonal dampings: the diagonal test does not apply, the planar eigenvalue decides;
    # a small vertical human damping fails only the informational 3x3 form (not a reason).
    rng = np.random.default_rng(5)
    b_hs = []
    for _ in range(6):
        a = rng.normal(size=(3, 3))
        m = a @ a.T + np.diag([5.0, 5.0, 0.05])
        b_hs.append((10.0 * m).round(6).tolist())
    off_diagonal = [[300.0, 50.0, 0.0], [50.0, 300.0, 0.0], [0.0, 0.0, 300.0]]
    grid = dotted_grid(
        Scenario().with_updates({"controller.law": "gamma_h"}),
        {"human.b_h": b_hs, "robot.b_a": [5.0, 80.0, 300.0, 2000.0, off_diagonal]},
    )
    got = unstable_reasons_many(grid)
    assert got == _per_member(grid)
    assert any(got) and not all(got)


def test_the_gate_memo_gives_the_same_reasons_in_the_input_order():
    grid = dotted_grid(
        Scenario().with_updates({"controller.law": "gamma_h"}), {"robot.b_a": [13.0, 150.0]}
    )
    mixed = [grid[1], grid[0], grid[1]]
    assert unstable_reasons_of(mixed) == _per_member(mixed)
    assert unstable_reasons_many([]) == []
