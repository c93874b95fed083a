"""One gating rule: simulate(), simulate_batch() and the realistic simulator refuse what the
CLI refuses (UnstableScenarioError, CoarseStepError), unless allowed."""

from __future__ import annotations

import pytest

import aeroguide
from aeroguide.analysis.stability import unstable_reasons
from aeroguide.analysis.step_size import coarse_step_reasons
from aeroguide.params import Scenario
from aeroguide.realism import Realism
from aeroguide.sim import (
    CoarseStepError,
    UnstableScenarioError,
    simulate,
    simulate_batch,
    simulate_realistic,
)
from aeroguide.sim.gating import gate

SHORT = Scenario().with_updates({"sim.duration": 1.0})
UNSTABLE = SHORT.with_updates({"controller.law": "gamma_h", "robot.b_a": 150.0})  # > 4 b_H
COARSE = Scenario().with_updates({"sim.dt": 0.5, "sim.duration": 20.0})


def test_errors_are_value_errors_exported_from_the_package():
    assert issubclass(UnstableScenarioError, ValueError)
    assert issubclass(CoarseStepError, ValueError)
    assert aeroguide.UnstableScenarioError is UnstableScenarioError
    assert aeroguide.CoarseStepError is CoarseStepError


def test_simulate_refuses_an_unstable_scenario():
    with pytest.raises(UnstableScenarioError, match="thm:stability:velFeedback") as info:
        simulate(UNSTABLE)
    assert info.value.members == [0] and info.value.reasons[0] == tuple(unstable_reasons(UNSTABLE))
    assert "allow_unstable=True" in str(info.value)
    assert simulate(UNSTABLE, allow_unstable=True).t[-1] == pytest.approx(1.0)


def test_simulate_refuses_a_coarse_step():
    with pytest.raises(CoarseStepError, match=r"sim\.dt = 0\.5 s exceeds"):
        simulate(COARSE)
    assert simulate(COARSE, allow_coarse_step=True).t[-1] == pytest.approx(20.0)


def test_batch_refuses_if_any_member_fails_and_names_it():
    with pytest.raises(UnstableScenarioError, match="1 of 3 scenarios") as info:
        simulate_batch([SHORT, UNSTABLE, SHORT])
    assert info.value.members == [1]
    with pytest.raises(CoarseStepError, match="scenario 1"):
        simulate_batch([SHORT.with_updates({"sim.duration": 20.0}), COARSE])
    out = simulate_batch([SHORT, UNSTABLE], allow_unstable=True)
    assert out.final_state.shape == (2, 12)


def test_gate_checks_stability_first_and_warns_when_allowed():
    both = COARSE.with_updates({"controller.law": "gamma_h", "robot.b_a": 150.0})
    with pytest.raises(UnstableScenarioError):
        gate([both])
    with pytest.raises(CoarseStepError):
        gate([both], allow_unstable=True)
    warnings = gate([both], allow_unstable=True, allow_coarse_step=True)
    assert [w.split(":")[0] for w in warnings] == ["unstable", "unstable", "coarse step"]
    assert warnings[-1] == "coarse step: " + coarse_step_reasons(both)[0]


def test_realistic_uses_the_subjects_damping_and_the_tracking_modes():
    """A passive subject of b_H = 40 with Γ_H at b_A = 180 (the paper's slowest arm)."""
    from aeroguide.realism import Subject

    s = Scenario().with_updates(
        {"controller.law": "gamma_h", "robot.b_a": 180.0, "sim.duration": 0.5,
         "sim.dt": 0.00125, "sim.control_dt": 0.01}
    )  # fmt: skip
    with pytest.raises(UnstableScenarioError, match=r"b_H = \[40\.0, 40\.0\]"):
        simulate_realistic(s, Subject.passive(40.0), Realism())
    assert simulate_realistic(s, Subject.passive(40.0), Realism(), allow_unstable=True)
    # a step fine for the ideal loop but too coarse for a 30 Hz tracking model
    fast = Realism.ideal().model_copy(
        update={"tracking": Realism().tracking.model_copy(update={"omega_n": 2 * 3.1416 * 30})}
    )
    s = Scenario().with_updates({"sim.duration": 2.0, "sim.dt": 0.02})
    assert coarse_step_reasons(s) == []
    with pytest.raises(CoarseStepError):
        simulate_realistic(s, None, fast)


@pytest.mark.parametrize(
    "call",
    [lambda: aeroguide.simulate("default"), lambda: aeroguide.simulate_batch([SHORT, "s.toml"])],
    ids=["simulate", "simulate_batch"],
)
def test_a_name_instead_of_a_scenario_is_a_type_error(call):
    with pytest.raises(TypeError, match=r"expected a Scenario, got str '(default|s\.toml)'"):
        call()
