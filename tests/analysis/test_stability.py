"""Stability conditions of aeroguide.analysis.stability on good and bad scenarios."""

import numpy as np
import pytest

from aeroguide.analysis.lyapunov import dissipation_matrix
from aeroguide.analysis.stability import (
    gamma_h_damping_limit,
    is_stable,
    stability_conditions,
    unstable_reasons,
)
from aeroguide.analysis.theory import TAB_DAMPING_SUMMARY
from aeroguide.params import G, Scenario


def by_name(scenario):
    return {c.name: c for c in stability_conditions(scenario)}


def test_gamma_needs_only_the_basic_conditions():
    """thm:stability and thm:stability:posCtrlSat: any b_A works for Γ."""
    for b_a in (1.0, 13.0, 500.0):
        s = Scenario().with_updates({"robot.b_a": b_a})
        conds = by_name(s)
        assert "B_H,xy − B_A,xy/4 ≻ 0" not in conds
        assert is_stable(s)
        assert unstable_reasons(s) == []
    c = by_name(Scenario())["0 < f_z < m_H g"]
    assert c.theorem == "thm:stability"
    assert c.value == pytest.approx(min(5.0, 70.0 * G - 5.0))
    assert by_name(Scenario())["B_A ≻ 0"].value == pytest.approx(13.0)


@pytest.mark.parametrize("row", TAB_DAMPING_SUMMARY, ids=lambda r: f"v={r.v_mean}")
def test_diagonal_limit_matches_table(row):
    """thm:stability:velFeedback:diagonalDamping, 0 < b_A < 4 b_H, at the b_H of Table
    tab:damping_summary; the paper's b_A = 180 kg/s at b_H = 40 kg/s lies above the limit
    (which the paper attributes to an underestimated human damping) and b_A = 60 at b_H = 15
    sits on it."""
    s = Scenario().with_updates({"controller.law": "gamma_h", "human.b_h": row.b_h})
    assert gamma_h_damping_limit(s) == pytest.approx(row.b_a_limit)
    below = by_name(s.with_updates({"robot.b_a": 0.99 * row.b_a_limit}))
    assert below["0 < b_A < 4 b_H"].holds and below["B_H,xy − B_A,xy/4 ≻ 0"].holds
    assert below["B_H,xy − B_A,xy/4 ≻ 0"].value == pytest.approx(0.0025 * row.b_a_limit)
    used = s.with_updates({"robot.b_a": row.b_a_used})
    assert is_stable(used) == (row.b_a_used < row.b_a_limit)


def test_gamma_h_above_limit_is_reported():
    s = Scenario().with_updates(
        {"controller.law": "gamma_h", "human.b_h": 15.0, "robot.b_a": 100.0}
    )
    conds = by_name(s)
    c = conds["B_H,xy − B_A,xy/4 ≻ 0"]
    assert not c.holds and c.required
    assert c.value == pytest.approx(15.0 - 25.0)
    assert "thm:stability:velFeedback" in c.theorem
    assert not conds["0 < b_A < 4 b_H"].holds
    assert conds["0 < b_A < 4 b_H"].value == pytest.approx(60.0 - 100.0)
    assert not is_stable(s)
    reasons = unstable_reasons(s)
    assert len(reasons) == 2
    assert any("-10" in r and "thm:stability:velFeedback" in r for r in reasons)
    # Same verdict as the Lyapunov damping matrix B (eqn:dampingLyapunov:schurComplement).
    assert np.linalg.eigvalsh(dissipation_matrix(s)).min() < 0


def test_planar_condition_is_the_binding_one_on_the_ground():
    """A small vertical human damping breaks the paper's 3×3 B_H − B_A/4 ≻ 0, but the vertical
    row never enters the ground-constrained dynamics: the planar condition holds and is the
    one required. The 3×3 one implies the planar one."""
    s = Scenario().with_updates(
        {"controller.law": "gamma_h", "human.b_h": [30.0, 30.0, 1.0], "robot.b_a": 60.0}
    )
    conds = by_name(s)
    assert not conds["B_H − B_A/4 ≻ 0"].holds
    assert not conds["B_H − B_A/4 ≻ 0"].required
    assert conds["B_H,xy − B_A,xy/4 ≻ 0"].holds
    assert is_stable(s)
    rng = np.random.default_rng(0)
    for _ in range(200):
        a = rng.normal(size=(3, 3))
        bh = a @ a.T + 0.1 * np.eye(3)
        b = rng.normal(size=(3, 3))
        ba = b @ b.T + 0.1 * np.eye(3)
        s = Scenario().with_updates(
            {"controller.law": "gamma_h", "human.b_h": bh.tolist(), "robot.b_a": ba.tolist()}
        )
        conds = by_name(s)
        if conds["B_H − B_A/4 ≻ 0"].holds:
            assert conds["B_H,xy − B_A,xy/4 ≻ 0"].holds
        assert "0 < b_A < 4 b_H" not in conds  # only for diagonal dampings


def test_nominal_inputs_flag_is_informational():
    s = Scenario().with_updates({"robot.delta": [0.0, 0.3, 0.0]})
    c = by_name(s)["u_H = δ = 0"]
    assert not c.holds and not c.required
    assert is_stable(s)


def test_describe_names_value_and_theorem():
    c = by_name(Scenario())["k_H > 0"]
    assert c.describe() == "k_H > 0 holds: k_H [N/m] = 1.5 (thm:stability)"
