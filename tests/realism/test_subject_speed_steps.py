"""A subject whose instructed speed changes during the walk (``Subject.speed_steps``, issue #11):
validation, the compiled perception's target and the plant's damping steps."""

import numpy as np
import pytest

from aeroguide import Scenario
from aeroguide.realism import Realism, Subject, SubjectPopulation, draw_traits, make_subject
from aeroguide.realism.subject import MAX_SPEED_STEPS
from aeroguide.realism.subject_model import pack_subject, perceive, perception_start
from aeroguide.sim.realistic import simulate_realistic


def test_speed_steps_are_validated_and_name_the_field():
    with pytest.raises(ValueError, match="speed_steps: step times must increase"):
        Subject(v_target=0.1, speed_steps=((5.0, 0.2), (5.0, 0.1)))
    with pytest.raises(ValueError, match="needs a reactive subject"):
        Subject(speed_steps=((5.0, 0.2),))
    with pytest.raises(ValueError, match=f"at most {MAX_SPEED_STEPS}"):
        Subject(v_target=0.1, speed_steps=tuple((float(i), 0.1) for i in range(9)))
    with pytest.raises(ValueError, match="b_h_steps: step times must increase"):
        Subject(b_h_steps=((2.0, 10.0), (1.0, 20.0)))


def test_make_subject_steps_the_damping_with_the_speed():
    """b_H = ‖γ‖/v̄ · factor at every speed (Table tab:damping_summary's b_H ≈ ‖γ‖/v̄)."""
    tr = draw_traits(SubjectPopulation(), 1, np.random.default_rng(3))[0]
    s = make_subject(tr, SubjectPopulation(), 0.075, 3.0, ((60.0, 0.2), (120.0, 0.1)))
    f = tr.b_h_factor
    assert s.b_h == pytest.approx(40.0 * f)
    assert np.allclose(s.b_h_steps, [[60.0, 15.0 * f], [120.0, 30.0 * f]])
    assert [s.speed_at(t) for t in (0.0, 59.9, 60.0, 150.0)] == [0.075, 0.075, 0.2, 0.1]
    assert make_subject(tr, SubjectPopulation(), 0.1, 3.0).speed_steps == ()


def _target(sub: Subject, dt: float, k: int) -> float:
    """The compiled perception's target speed at physics step k (no oscillation, no oral
    correction: a single call from the standing state)."""
    p = pack_subject(sub, dt)
    state, _ = perception_start(p, 0)
    buf = np.zeros((round(sub.reaction_delay / dt) + 1, 2))
    return perceive(buf, k, 2.0, 0.0, 0.0, 0.0, state, p, 0)[1][4]


def test_the_compiled_target_switches_at_the_first_step_at_or_after_t_i():
    dt = 0.00125
    sub = Subject(v_target=0.075, tau_oral=None, speed_steps=((0.5, 0.2), (1.0, 0.1)))
    k1, k2 = 400, 800  # t = 0.5 s and 1.0 s exactly
    got = [_target(sub, dt, k) for k in (0, k1 - 1, k1, k2 - 1, k2, 5000)]
    assert got == [0.075, 0.075, 0.2, 0.2, 0.1, 0.1]


def test_the_plant_follows_the_subjects_damping_steps():
    """In the realistic loop the subject's b_h_steps replace the scenario's human.b_h_steps."""
    s = Scenario().with_updates(
        {"sim.duration": 2.0, "sim.dt": 0.00125, "sim.control_dt": 0.01,
         "human.b_h_steps": [[0.5, 99.0]]}
    )  # fmt: skip
    sub = Subject(v_target=0.1, b_h=40.0, speed_steps=((1.0, 0.2),), b_h_steps=((1.0, 15.0),))
    res = simulate_realistic(s, sub, Realism())
    b_h = res.states["b_h"].ravel()
    assert set(np.unique(b_h[res.t < 1.0 - 1e-9])) == {40.0}
    assert set(np.unique(b_h[res.t >= 1.0])) == {15.0}


def test_the_realism_subject_settings_carry_the_schedule():
    """``[realism.subject] speed_steps`` (``simulate --realistic -s realism.subject....``)."""
    from aeroguide.realism.settings import RealismSettings

    r = RealismSettings(subject={"kind": "reactive", "speed": 0.075,
                                 "speed_steps": [[60.0, 0.2]]})  # fmt: skip
    sub = r.subject.build(Scenario())
    assert sub.speed_steps == ((60.0, 0.2),) and sub.speed_at(61.0) == 0.2
    assert sub.b_h_steps[0][1] == pytest.approx(sub.b_h * 0.075 / 0.2)
