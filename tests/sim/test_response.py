"""The one result type: named signal groups of the ideal, the reference and the realistic
simulators, their units, flat export and the read aliases of 0.1's attribute names."""

import copy
import pickle

import numpy as np
import pytest

from aeroguide import Scenario, simulate
from aeroguide.analysis.convergence import check_convergence
from aeroguide.realism import Subject
from aeroguide.sim.realistic import simulate_realistic
from aeroguide.sim.realistic_result import RealisticResult
from aeroguide.sim.reference import simulate_reference
from aeroguide.sim.response import GROUPS, SIGNALS, Signals, SimResult
from aeroguide.state import NX

IDEAL = Scenario().with_updates({"sim.duration": 1.0, "sim.record_every": 5})
REAL = Scenario().with_updates(
    {"sim.duration": 2.0, "sim.dt": 0.00125, "sim.control_dt": 0.01, "robot.b_a": 40.0,
     "reference.p_h": (60.0, 0.0, 0.0)}
)  # fmt: skip
WALKER = Subject(m_h=70.0, b_h=15.0, v_target=0.2, gait_ratio=0.3, step_frequency=0.7)


@pytest.fixture(scope="module")
def ideal() -> SimResult:
    return simulate(IDEAL)


@pytest.fixture(scope="module")
def realistic() -> SimResult:
    return simulate_realistic(REAL, WALKER, keep_samples=True)


def test_ideal_groups_are_views_of_the_state(ideal):
    r = ideal
    assert r.labels == {
        "states": ("p_h", "v_h", "p_r", "v_r"),
        "inputs": ("u_a", "gamma"),
        "outputs": ("f_c", "tension", "goal_index"),
    }
    assert r.measurements is None and r.estimates is None and not r.is_realistic
    assert r.x.shape == (r.t.size, NX)
    for name, cols in (("p_h", slice(0, 3)), ("v_h", slice(3, 6)), ("p_r", slice(6, 9))):
        np.testing.assert_array_equal(r.states[name], r.x[:, cols])
        assert r.signal(name) is r.states[name] is getattr(r, name)  # the 0.1 alias
    assert r.states.units == {"p_h": "m", "v_h": "m/s", "p_r": "m", "v_r": "m/s"}
    for s in r.groups.values():
        assert all(not a.flags.writeable for a in s.values())
    np.testing.assert_array_equal(r.final_state, r.x[-1])


def test_flat_columns_and_arrays(ideal):
    cols = ideal.columns()
    # t, seven 3-vectors as _x/_y/_z, tension and goal_index
    assert len(cols) == 1 + 7 * 3 + 2
    assert all(c.shape == ideal.t.shape for c in cols.values())
    np.testing.assert_array_equal(cols["v_r_y"], ideal.x[:, 10])
    assert list(ideal.arrays()) == ["t", "p_h", "v_h", "p_r", "v_r", "u_a", "gamma", "f_c",
                                    "tension", "goal_index"]  # fmt: skip


def test_unknown_names_are_errors(ideal):
    with pytest.raises(KeyError, match=r"'p_v'.*'p_h'"):
        ideal.signal("p_v")
    with pytest.raises(AttributeError, match="no attribute 'p_v'"):
        _ = ideal.p_v
    t = np.zeros(3)
    with pytest.raises(ValueError, match="'speed' is not documented"):
        Signals(t, {"speed": np.zeros(3)})
    with pytest.raises(ValueError, match="'f_c' has 2 samples, its time vector 3"):
        Signals(t, {"f_c": np.zeros((2, 3))})


def test_copies_and_pickles(ideal):
    for r in (copy.deepcopy(ideal), pickle.loads(pickle.dumps(ideal))):
        np.testing.assert_array_equal(r.x, ideal.x)
        assert r.metrics == ideal.metrics


def test_reference_simulator_returns_the_same_type(ideal):
    ref = simulate_reference(IDEAL, t_eval=ideal.t)
    assert type(ref) is SimResult and ref.labels == ideal.labels
    np.testing.assert_allclose(ref.p_h, ideal.p_h, atol=1e-6)


def test_realistic_groups(realistic):
    r = realistic
    assert RealisticResult is SimResult and r.is_realistic
    assert r.scenario is REAL  # the scenario passed in, not the simulated one
    assert r.simulated_scenario.human.b_h == WALKER.b_h != REAL.human.b_h
    assert set(r.groups) == set(GROUPS)
    assert r.labels["measurements"] == ("f_meas", "p_h_meas", "p_r_meas", "v_r_meas")
    assert r.labels["estimates"] == ("v_h_est", "est_status")
    assert {"p_v", "v_v", "p_ref", "v_ref", "cue_gate"} <= set(r.states)
    assert r.inputs.labels == ("u_a", "gamma", "u_h")
    assert all(name in SIGNALS for s in r.groups.values() for name in s)
    np.testing.assert_array_equal(r.v_h_est, r.estimates["v_h_est"])
    with pytest.raises(AttributeError, match="no 12-state x"):
        _ = r.x
    c = check_convergence(r.t, r.v_h, r.f_c, r.gamma, r.tension, r.window)
    assert r.convergence.flags == c.flags and r.warnings == c.warnings()


def test_sensors_each_on_its_own_time_vector(realistic):
    sm = realistic.samples
    sensors = sm.sensors()
    assert list(sensors) == ["force", "handle", "pose", "handle_velocity", "control"]
    n = REAL.sim.n_steps
    e = realistic.effective
    for name, key in (("force", "force_period_steps"), ("handle", "handle_period_steps"),
                      ("pose", "robot_period_steps")):  # fmt: skip
        t = sensors[name].t
        assert t.size == n // e[key] + 1
        np.testing.assert_allclose(np.diff(t), e[key] * REAL.sim.dt)
    assert sensors["force"]["force"] is sm.force
    assert sensors["control"].t is sm.t_control
    assert sensors["handle_velocity"].t.size == 0  # not the "measured" estimator
    assert sensors["pose"].units == {"position": "m", "velocity": "m/s"}
