"""Validation of scenario parameters and the paper's default values."""

import itertools
import math

import numpy as np
import pytest
from pydantic import ValidationError

from aeroguide.params import G, Scenario, as_matrix, dotted_grid


def _error(data: dict) -> ValidationError:
    with pytest.raises(ValidationError) as info:
        Scenario.model_validate(data)
    return info.value


def _assert_names(err: ValidationError, path: str, value: str, rule: str) -> None:
    """The message names the dotted path, the offending value and the rule."""
    text = str(err)
    assert path in text, text
    assert value in text, text
    assert rule in text, text


@pytest.mark.parametrize(
    ("data", "path", "value", "rule"),
    [
        ({"human": {"m_h": -1.0}}, "human.m_h", "-1.0", "greater than 0"),
        ({"human": {"m_h": 0.0}}, "human.m_h", "0.0", "greater than 0"),
        ({"robot": {"M_a": -5.0}}, "robot.M_a", "-5.0", "positive definite"),
        ({"cable": {"k_c": -1.0}}, "cable.k_c", "-1.0", "greater than 0"),
        ({"cable": {"l_c": 0.0}}, "cable.l_c", "0.0", "greater than 0"),
        ({"sim": {"dt": -1e-3}}, "sim.dt", "-0.001", "greater than 0"),
    ],
)
def test_non_positive_quantities_are_rejected(data, path, value, rule):
    _assert_names(_error(data), path, value, rule)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize(
    ("section", "key"),
    [
        ("human", "m_h"),
        ("cable", "k_c"),
        ("controller", "k_h"),
        ("controller", "f_z"),
        ("human", "b_h"),
    ],
)
def test_nan_and_inf_are_rejected(section, key, bad):
    err = _error({section: {key: bad}})
    _assert_names(err, f"{section}.{key}", str(bad), "finite number")


def test_nan_inside_a_vector_is_rejected():
    err = _error({"human": {"u_h": [0.0, math.nan, 0.0]}})
    _assert_names(err, "human.u_h.1", "nan", "finite number")


@pytest.mark.parametrize(
    ("data", "path"),
    [
        ({"human": {"mh": 70.0}}, "human.mh"),
        ({"robot": {"mass": 5.0}}, "robot.mass"),
        ({"simulation": {"dt": 1e-3}}, "simulation"),
        ({"sim": {"control_period": 0.01}}, "sim.control_period"),
    ],
)
def test_unknown_keys_are_rejected(data, path):
    _assert_names(_error(data), path, "", "Extra inputs are not permitted")


def test_with_updates_rejects_unknown_keys():
    with pytest.raises(ValidationError, match="Extra inputs are not permitted"):
        Scenario().with_updates({"human.bh": 15.0})


def test_non_spd_matrix_is_rejected():
    err = _error({"robot": {"b_a": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -2.0]]}})
    _assert_names(err, "robot.b_a", "-2.0", "positive definite")
    err = _error({"human": {"b_h": [30.0, 0.0, 30.0]}})  # diagonal with a zero: semidefinite
    _assert_names(err, "human.b_h", "0.0", "positive definite")


def test_asymmetric_matrix_is_rejected():
    m = [[5.0, 1.0, 0.0], [0.0, 5.0, 0.0], [0.0, 0.0, 5.0]]
    err = _error({"robot": {"M_a": m}})
    _assert_names(err, "robot.M_a", "1.0", "symmetric")


def test_wrong_matrix_shape_is_rejected():
    err = _error({"human": {"b_h": [[1.0, 0.0], [0.0, 1.0]]}})
    assert "human.b_h" in str(err)


def test_scalar_diagonal_and_full_gains_agree():
    full = np.diag([13.0, 13.0, 13.0]).tolist()
    for value in (13.0, [13.0, 13.0, 13.0], full):
        s = Scenario().with_updates({"robot.b_a": value})
        np.testing.assert_array_equal(s.robot.B_A, 13.0 * np.eye(3))
    np.testing.assert_array_equal(as_matrix((1.0, 2.0, 3.0)), np.diag([1.0, 2.0, 3.0]))


@pytest.mark.parametrize("control_dt", [0.0015, 0.0005, 0.0101])
def test_control_period_must_be_a_multiple_of_dt(control_dt):
    err = _error({"sim": {"dt": 1e-3, "control_dt": control_dt}})
    _assert_names(err, "sim", str(control_dt), "integer multiple")


def test_control_period_multiple_accepted():
    sim = Scenario().with_updates({"sim.dt": 1e-3, "sim.control_dt": 0.01}).sim
    assert sim.substeps == 10
    assert sim.control_period == 0.01
    assert Scenario().sim.substeps == 1
    # ceil(duration / control period) whole periods
    sim = Scenario().with_updates({"sim.duration": 1.005, "sim.control_dt": 0.01}).sim
    assert sim.n_steps == 1010


def test_dt_larger_than_duration_is_rejected():
    _assert_names(_error({"sim": {"duration": 0.5, "dt": 1.0}}), "sim", "1.0", "must not exceed")


@pytest.mark.parametrize("z", [0.5, -0.1])
def test_goal_must_be_on_the_ground(z):
    _assert_names(_error({"reference": {"p_h": [1.0, 0.0, z]}}), "reference.p_h", str(z), "ground")
    err = _error({"reference": {"waypoints": [[1.0, 0.0, 0.0], [1.0, 1.0, z]]}})
    _assert_names(err, "reference.waypoints", "[1]", "ground")


def test_initial_human_must_be_on_the_ground():
    err = _error({"initial": {"p_h": [0.0, 0.0, 0.3]}})
    _assert_names(err, "initial.p_h", "0.3", "z component must be 0")


@pytest.mark.parametrize("f_z", [0.0, -1.0, 70.0 * G, 1000.0])
def test_f_z_outside_theorem_bounds_is_rejected(f_z):
    # Theorem thm:stability: 0 < f_z < m_H g.
    err = _error({"controller": {"f_z": f_z}})
    _assert_names(err, "controller.f_z", str(f_z), "0 < f_z < human.m_h * g")


def test_f_z_bound_follows_the_human_mass():
    Scenario.model_validate({"human": {"m_h": 200.0}, "controller": {"f_z": 1000.0}})


def test_all_faults_are_reported_at_once():
    err = _error({"human": {"m_h": -1.0, "b_h": math.nan}, "cable": {"k_c": 0.0}})
    locs = {".".join(map(str, e["loc"])) for e in err.errors()}
    assert {"human.m_h", "cable.k_c"} <= {loc.split(".float")[0] for loc in locs}
    assert any(loc.startswith("human.b_h") for loc in locs)


def test_scenarios_are_frozen():
    s = Scenario()
    with pytest.raises(ValidationError):
        s.human.m_h = 80.0  # type: ignore[misc]


def test_defaults_are_the_papers_values():
    # Section EXPERIMENTAL VALIDATION: cable rest length 1.5 m, virtual inertia 5 kg,
    # ‖γ_xy‖ = 3 N, B_A = 13 kg/s for Γ (section "Tuning of the Admittance Damping").
    s = Scenario()
    assert s.cable.l_c == 1.5
    assert s.robot.M_a == 5.0
    assert s.controller.gamma_max == 3.0
    assert s.robot.b_a == 13.0
    assert s.controller.law == "gamma"
    np.testing.assert_array_equal(s.robot.M_A, 5.0 * np.eye(3))
    # Theorem thm:stability holds for the defaults: 0 < f_z < m_H g.
    assert 0.0 < s.controller.f_z < s.human.m_h * G
    # Theorem thm:stability:velFeedback condition B_H − B_A/4 ≻ 0 holds for the defaults.
    assert np.linalg.eigvalsh(s.human.B_H - 0.25 * s.robot.B_A).min() > 0
    assert G == 9.81


def test_initial_state_hangs_the_robot_at_the_taut_height():
    # eqn:regulation:pRRef: robot above the human at l̄_c + f_z / k_c, tension f_z.
    s = Scenario()
    x0 = s.initial_state()
    assert x0.shape == (12,)
    np.testing.assert_allclose(x0[6:9], [0.0, 0.0, s.cable.l_c + s.controller.f_z / s.cable.k_c])
    given = s.with_updates({"initial.p_r": (0.5, 0.0, 1.2)}).initial_state()
    np.testing.assert_array_equal(given[6:9], [0.5, 0.0, 1.2])


def test_with_updates_returns_a_validated_copy():
    s = Scenario()
    t = s.with_updates({"human.b_h": 15.0, "controller.law": "gamma_h"})
    assert (t.human.b_h, t.controller.law) == (15.0, "gamma_h")
    assert s.human.b_h == 30.0
    with pytest.raises(ValidationError, match="greater than 0"):
        s.with_updates({"human.m_h": -3.0})
    with pytest.raises(ValueError, match="is a value, not a section"):
        s.with_updates({"human.m_h.x": 1.0})


def test_derived_matrices_are_read_only():
    s = Scenario()
    for m in (s.human.B_H, s.robot.M_A, s.robot.B_A):
        with pytest.raises(ValueError, match="read-only"):
            m[0, 0] = 1.0


GRID_AXES = {
    "name": ["a", "b"],
    "human.b_h": [15.0, [20.0, 25.0, 30.0]],  # scalar and diagonal gain
    "human.m_h": [70.0],
    "controller.law": ["gamma", "gamma_h"],
    "reference.p_h": [[5.0, 0.0, 0.0], (0.0, 3.0, 0.0)],  # a list is unhashable
    "sim.duration": [1.0, 2],
}


def test_dotted_grid_equals_one_update_per_member():
    base = Scenario()
    grid = dotted_grid(base, GRID_AXES)
    keys = list(GRID_AXES)
    combos = list(itertools.product(*GRID_AXES.values()))
    assert len(grid) == len(combos) == 2 * 2 * 1 * 2 * 2 * 2
    for member, values in zip(grid, combos, strict=True):
        assert member == base.with_updates(dict(zip(keys, values, strict=True)))
    assert grid[0].controller is grid[1].controller is grid[3].controller  # validated once
    assert grid[0].controller is not grid[4].controller  # the law changes every 4th
    assert dotted_grid(base, {}) == [base]


def test_dotted_grid_keeps_inputs_that_are_equal_but_not_the_same():
    grid = dotted_grid(Scenario(), {"human.u_h": [(0.0, 0.0, 0.0), (-0.0, 0.0, 0.0)]})
    assert [math.copysign(1.0, s.human.u_h[0]) for s in grid] == [1.0, -1.0]


def test_dotted_grid_takes_whole_sections_and_reports_full_paths():
    base = Scenario()
    grid = dotted_grid(base, {"cable": [{"k_c": 800.0}], "robot.b_a": [10.0]})
    assert grid == [base.with_updates({"cable": {"k_c": 800.0}, "robot.b_a": 10.0})]
    with pytest.raises(ValidationError, match=r"human\.m_h"):
        dotted_grid(base, {"human.m_h": [70.0, -1.0]})
    with pytest.raises(ValidationError, match=r"controller\.f_z"):  # the model-level check
        dotted_grid(base, {"human.m_h": [0.4]})
    with pytest.raises(ValidationError, match="humn"):
        dotted_grid(base, {"humn.b_h": [1.0]})
