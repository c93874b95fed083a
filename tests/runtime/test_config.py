"""NodeConfig: defaults of the paper's experiment, validation errors, packing."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

from aeroguide import Scenario
from aeroguide.control.guidance import LAW_GAMMA, LAW_GAMMA_H, guidance_into
from aeroguide.runtime import NodeConfig, arrays
from aeroguide.runtime import layout as L
from aeroguide.runtime.config import estimator_params, pack_goals, pack_node
from aeroguide.sim.packing import scenario_arrays


def test_defaults_are_the_papers_rates():
    c = NodeConfig()
    # sec:experimental_validation: force at 800 Hz, motion capture and EKF at 100 Hz
    assert c.rate_hz == 800.0 and c.period == 1.0 / 800.0
    assert c.handle_rate_hz == 100.0
    assert (c.timeouts.wrench, c.timeouts.handle_pose, c.timeouts.odometry) == (0.05, 0.1, 0.1)
    assert c.required_streams == ("wrench", "handle_pose", "odometry")
    assert NodeConfig(estimator={"method": "measured"}).required_streams[-1] == "handle_velocity"


@pytest.mark.parametrize(
    ("data", "where", "rule"),
    [
        ({"rate_hz": 0.0}, "rate_hz", "greater than 0"),
        ({"timeouts": {"odometry": float("nan")}}, "timeouts.odometry", "finite"),
        ({"estimator": {"method": "vicon"}}, "estimator", "must be one of measured, savgol"),
        ({"estimator": {"window": 5, "order": 5}}, "estimator", "must be < window = 5"),
        ({"estimator": {"method": "kalman", "window": 5}}, "estimator.kalman.window", "Extra"),
        ({"limits": {"max_speed": -1.0}}, "limits.max_speed", "greater than 0"),
        ({"input_limits": {"workspace_min": (0, 0, 0), "workspace_max": (1, 1, 0)}},
         "input_limits", "not on ['z']"),
        ({"timeout": {"wrench": 0.1}}, "timeout", "Extra inputs are not permitted"),
    ],
)  # fmt: skip
def test_bad_values_name_the_field_and_the_rule(data, where, rule):
    with pytest.raises(ValidationError) as err:
        NodeConfig.model_validate(data)
    text = str(err.value)
    assert where in text and rule in text


def test_config_is_frozen_and_updates_by_dotted_path():
    c = NodeConfig()
    with pytest.raises(ValidationError):
        c.rate_hz = 100.0  # type: ignore[misc]
    d = c.with_updates({"timeouts.wrench": 0.02, "estimator.method": "kalman"})
    assert (d.timeouts.wrench, d.estimator.method, c.timeouts.wrench) == (0.02, "kalman", 0.05)
    with pytest.raises(ValueError, match="is a value"):
        c.with_updates({"rate_hz.x": 1.0})


def test_pack_node_layout():
    s = Scenario().with_updates({"reference.waypoints": [(1.0, 1.0, 0.0)]})
    c = NodeConfig(estimator={"method": "measured"}, law_position="reference")
    par, ipar = pack_node(c, s)
    assert par.shape == (L.N_PAR,) and ipar.shape == (L.N_IPAR,) and ipar.dtype == np.int64
    assert par[L.PAR_TIMEOUT0 + L.WRENCH] == 0.05 and par[L.PAR_RADIUS] == 0.25
    assert ipar[L.IP_REQUIRED0 + L.HANDLE_VELOCITY] == 1
    assert ipar[L.IP_SOURCE] == L.SRC_MEASURED and ipar[L.IP_LAW_POSITION] == 1
    assert ipar[L.IP_N_GOALS] == 2 and ipar[L.IP_LAW] == LAW_GAMMA
    np.testing.assert_array_equal(pack_goals(s), [[1.0, 1.0, 0.0], [10.0, 0.0, 0.0]])


def test_the_node_arrays_give_the_simulators_law():
    # The node packs the law code once (ipar), the simulators' ctheta and B_A in theta: the
    # same apply_law on the same arrays gives Γ_H = Γ + B_A v_H (eqn:controllerVelFeedback).
    s = Scenario().with_updates(
        {"controller.law": "gamma_h", "controller.k_h": 2.5, "robot.b_a": [10.0, 11.0, 12.0]}
    )
    node = arrays.pack(s, NodeConfig())
    sim = scenario_arrays([s])
    assert node.ipar[L.IP_LAW] == sim.law[0] == LAW_GAMMA_H
    np.testing.assert_array_equal(node.ctheta, sim.ctheta[0])
    np.testing.assert_array_equal(node.theta, sim.theta[0])
    y = np.array([0.3, -0.2, 1.5, 0.4, 0.1, 0.0])  # [p_R, v_H]
    goals = np.array([[0.5, 0.1, 0.0]])
    g, u = np.empty(3), np.empty(3)
    guidance_into(y, goals, 0, node.ipar[L.IP_LAW], node.ctheta, node.theta, g, u)
    np.testing.assert_allclose(g, [2.5 * 0.2, 2.5 * 0.3, 5.0], rtol=1e-15)  # unsaturated Γ
    np.testing.assert_allclose(u, g + np.diag([10.0, 11.0, 12.0]) @ y[3:], rtol=1e-15)


@pytest.mark.parametrize(
    ("source", "size"), [("savgol", 5 + 15**2), ("finite_difference", 1), ("kalman", 28)]
)
def test_estimator_params_per_source(source, size):
    assert estimator_params(NodeConfig(estimator={"method": source})).shape == (size,)
