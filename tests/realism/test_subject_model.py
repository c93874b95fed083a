"""One subject model in every loop: the SIL plant's subject is the realistic simulator's.

The realistic loop with ideal sensing and tracking (the robot *is* the node's set-point,
extrapolated) and the SIL plant driven by that run's set-points integrate the same human on
the same grid with the same compiled subject functions
(:mod:`aeroguide.realism.subject_model`): their handle trajectories, u_H and perception must
agree bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from aeroguide import Scenario
from aeroguide.realism import Realism, Subject
from aeroguide.realism.subject_model import SUBJECT, pack_subject, subject_reaction_steps
from aeroguide.sim import simulate
from aeroguide.sim.plant import SimulatedPlant
from aeroguide.sim.realistic import simulate_realistic

DT = 1.0 / 800.0

REACTIVE = Subject(
    m_h=72.0, b_h=25.0, v_target=0.15, reaction_delay=0.05, gait_ratio=0.2, step_frequency=1.4,
    gait_phase=0.7,
)  # fmt: skip


def _scenario() -> Scenario:
    return Scenario().with_updates({"sim.dt": DT, "sim.duration": 4.0})


def _drive(scenario, subject, res):
    """The plant on ``res``'s control-tick set-points; its state, u_H and perception."""
    plant = SimulatedPlant(scenario, wrench_rate=1.0 / DT, pose_rate=1.0 / DT, subject=subject)
    smp = res.samples
    n = smp.t_control.shape[0] - 1
    x = np.empty((n, 12))
    perc = []
    for i in range(n):
        if np.all(np.isfinite(smp.p_ref[i])):
            assert plant.command(smp.t_control[i], smp.p_ref[i], smp.v_ref[i], smp.a_ref[i])
        plant.step()
        x[i] = plant.state
        perc.append(plant.perception)
    return plant, x, perc


@pytest.fixture(scope="module")
def reactive_pair():
    s = _scenario()
    res = simulate_realistic(s, REACTIVE, Realism.ideal(), keep_samples=True)
    return res, _drive(s, REACTIVE, res)


def test_plant_subject_is_the_realistic_subject(reactive_pair):
    """Same human, same u_H, same perception to ~1e-10 relative over 4 s of a reactive
    subject with gait. Not bit for bit, and that is the two loops' sampling, not the subject:
    the realistic loop's sensors (and the subject) sample the force before the node's new
    set-point acts (the robot on the previous set-point extrapolated to t_k), the plant after
    the set-point it received for t_k (``command`` then ``step``); the two robot positions
    differ by ~1e-21 m. A passive subject on the same set-points is off by 5e-2 m/s."""
    res, (_, x, perc) = reactive_pair
    assert res.samples.t_control.shape[0] == res.t.shape[0]  # one tick per physics step
    n = x.shape[0]
    np.testing.assert_allclose(x[:, 0:3], res.p_h[1 : n + 1], rtol=0, atol=1e-9)
    np.testing.assert_allclose(x[:, 3:6], res.v_h[1 : n + 1], rtol=0, atol=1e-9)
    # the perception held over step i is the one recorded at its start
    gate = np.array([p["g"] for p in perc])
    np.testing.assert_array_equal(gate, res.cue_gate[:n])
    np.testing.assert_allclose([p["v_t"] for p in perc], res.target_speed[:n], atol=1e-9)
    np.testing.assert_allclose([p["db"] for p in perc], res.extra_damping[:n], atol=1e-6)
    np.testing.assert_allclose([p["osc"] for p in perc], res.force_rms[:n], atol=1e-7)
    # the run means something: the subject stops and walks, stiffens, speeds up; gait ripple
    assert 0.3 < gate.mean() < 0.9 and res.extra_damping.max() > 10.0
    assert np.ptp(res.u_h[:, 0]) > 1.0 and res.p_h[-1, 0] > 0.1
    _, xp, _ = _drive(_scenario(), None, res)  # the scenario's passive human instead
    assert np.abs(xp[:, 3:6] - res.v_h[1 : n + 1]).max() > 1e-2


def test_passive_subject_is_the_scenarios_human_bit_for_bit():
    """``subject=Subject.passive(b_H, m_H)`` and ``subject=None`` (the scenario's human) give
    the same plant: a passive subject adds nothing to the paper's mass–damper."""
    s = _scenario().with_updates({"human.b_h": 30.0, "human.m_h": 70.0})
    a = SimulatedPlant(s)
    b = SimulatedPlant(s, subject=Subject.passive(30.0, m_h=70.0))
    p0, v = a.state[6:9], np.array([0.3, 0.1, 0.0])
    for _ in range(800):  # the robot pulls, moving at (0.3, 0.1) m/s for 1 s
        for p in (a, b):
            p.command(p.t, p0 + v * p.t, v, np.zeros(3))
        np.testing.assert_array_equal(a.step().v_h, b.step().v_h)
    np.testing.assert_array_equal(a.state, b.state)
    assert np.linalg.norm(a.state[3:5]) > 1e-3  # the pulled human moves
    assert a.perception["g"] == 1.0 and b.perception["db"] == 0.0


def test_pack_subject_names_every_parameter():
    p = SUBJECT.unpack(pack_subject(REACTIVE, DT))
    assert p["react_steps"] == subject_reaction_steps(REACTIVE, DT) == 40
    assert p["k_keep"] == pytest.approx(72.0 / 1.5)
    assert p["omega"] == pytest.approx(2 * math.pi * 1.4)
    assert p["db_max"] == pytest.approx(25.0)  # stiffening 1 × b_H
    passive = SUBJECT.unpack(pack_subject(Subject.passive(30.0), DT))
    assert passive["reactive"] == 0.0 and passive["react_steps"] == 0 and passive["db_max"] == 0


def test_simulate_with_a_subject_is_the_ideal_model_with_that_subject():
    """``aeroguide.simulate(s, subject=...)``: the realistic loop with ideal realism. A passive
    subject gives the ideal simulator's metrics (the paper's model); a reactive one walks."""
    s = Scenario().with_updates(
        {"sim.duration": 20.0, "sim.dt": DT, "controller.law": "gamma_h", "robot.b_a": 60.0,
         "human.b_h": 25.0, "human.m_h": 70.0, "sim.record_every": 100}
    )  # fmt: skip
    ideal = simulate(s).metrics
    passive = simulate(s, subject=Subject.passive(25.0, m_h=70.0))
    assert passive.realism == Realism.ideal() and passive.t[1] == pytest.approx(100 * DT)
    for k in ideal:
        assert passive.metrics[k] == pytest.approx(ideal[k], rel=2e-3, abs=1e-4), k
    walker = simulate(s, subject=REACTIVE)
    assert walker.metrics["human_speed_mean"] != pytest.approx(ideal["human_speed_mean"], rel=0.05)
    assert walker.cue_gate.min() == 0.0 and walker.cue_gate.max() == 1.0
    with pytest.raises(ValueError, match="x0 is not available with a subject"):
        simulate(s, s.initial_state(), subject=REACTIVE)
