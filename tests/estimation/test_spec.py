"""The one estimator spec: parsing from TOML, messages, one code table, one set of defaults,
the same compiled parameters for the node and the realistic simulation."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest
from pydantic import ValidationError

from aeroguide.estimation import (
    ESTIMATOR_CODES,
    FiniteDifference,
    FiniteDifferenceVelocity,
    GaitEKF,
    GaitVelocity,
    Kalman,
    KalmanVelocity,
    Measured,
    SavitzkyGolay,
    SavitzkyGolayVelocity,
    estimator_update,
    fd_params,
    gait_params,
    kalman_params,
    parse_estimator,
    savgol_params,
)
from aeroguide.params import Scenario, with_dotted_updates
from aeroguide.realism import Realism
from aeroguide.runtime import NodeConfig
from aeroguide.runtime import layout as L
from aeroguide.runtime.config import estimator_params, pack_node
from aeroguide.runtime.streams import estimator_state
from aeroguide.sim.realistic import _pack_run
from aeroguide.sim.realistic_node import node_batch
from aeroguide.sim.realistic_result import RealisticRun

DT = 0.01

SPECS = [
    SavitzkyGolay(),
    SavitzkyGolay(window=11, order=2, gap_tol=0.3),
    FiniteDifference(),
    FiniteDifference(tau=0.0),
    Kalman(),
    Kalman(q=0.5, r=1e-6, model="ca"),
    GaitEKF(),
    GaitEKF(q=1e-3, r=1e-6, f_min=0.5, f_max=1.5, f_init=0.7),
    Measured(),
]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ('method = "savgol"\nwindow = 21\norder = 3', SavitzkyGolay(window=21, order=3)),
        ("window = 9", SavitzkyGolay(window=9)),  # no method: Savitzky–Golay
        ('method = "finite_difference"\ntau = 0.02', FiniteDifference(tau=0.02)),
        ('method = "kalman"\nq = 0.1\nr = 1e-6\nmodel = "ca"', Kalman(q=0.1, r=1e-6, model="ca")),
        ('method = "gait_ekf"\nf_min = 1.0\nq = 1e-3', GaitEKF(f_min=1.0, q=1e-3)),
        ('method = "measured"', Measured()),
    ],
)
def test_every_method_parses_from_a_toml_table(text, expected):
    spec = parse_estimator(tomllib.loads(text))
    assert spec == expected and type(spec) is type(expected)
    assert spec.code == ESTIMATOR_CODES[spec.method]
    assert parse_estimator(spec) is spec  # a spec passes as is


@pytest.mark.parametrize(
    ("data", "needles"),
    [
        ({"method": "kalman", "window": 15}, ["kalman.window", "Extra inputs"]),
        ({"method": "savgol", "tau": 0.1}, ["savgol.tau", "Extra inputs"]),
        ({"method": "vicon"}, ["method = 'vicon'", "must be one of measured, savgol"]),
        ({"method": "fd"}, ["method = 'fd' was renamed", "'finite_difference'"]),
        ({"method": "ideal"}, ["method = 'ideal' was renamed", "'measured'"]),
        ({"kalman_q": 1.0}, ["kalman_q = 1.0 was renamed", "use q"]),
        ({"window": 5, "order": 5}, ["order = 5 must be < window = 5"]),
        ({"window": 1002}, ["window", "less than or equal to 1001"]),
        ({"method": "kalman", "q": 0.0}, ["kalman.q", "greater than 0"]),
        ({"method": "finite_difference", "tau": float("nan")}, ["tau", "finite"]),
    ],
)
def test_bad_specs_name_the_field_the_value_and_the_rule(data, needles):
    with pytest.raises(ValidationError) as err:
        parse_estimator(data)
    text = str(err.value)
    assert all(n in text for n in needles), text


def test_specs_are_frozen():
    with pytest.raises(ValidationError):
        SavitzkyGolay().window = 3  # type: ignore[misc]


def test_one_code_table_for_the_node_and_the_compiled_dispatch():
    """The runtime's SRC_* are the spec's codes; pack_node writes the spec's code."""
    assert L.SOURCE_CODES is ESTIMATOR_CODES
    assert sorted(ESTIMATOR_CODES.values()) == list(range(len(ESTIMATOR_CODES)))
    for spec in SPECS:
        _, ipar = pack_node(NodeConfig(estimator=spec), Scenario())
        assert ipar[L.IP_SOURCE] == spec.code == L.SOURCE_CODES[spec.method]


def test_one_set_of_defaults_for_the_node_and_the_realism():
    assert NodeConfig().estimator == Realism().estimator == SavitzkyGolay(window=15, order=1)
    assert NodeConfig().handle_rate_hz == Realism().sensing.handle.rate == 100.0
    assert Kalman().r is None and Realism().kalman_r_default == Kalman().compile(DT).params[2]


@pytest.mark.parametrize("spec", SPECS, ids=repr)
def test_the_node_and_the_realism_compile_the_same_parameters(spec):
    """Same spec, same handle rate and noise: the node's and the realistic simulator's
    parameter vectors are identical, and they are what the estimator's own *_params give."""
    rz = Realism(estimator=spec)
    node = estimator_params(NodeConfig(estimator=spec))
    realism = rz.estimator.params(1.0 / rz.sensing.handle.rate, rz.kalman_r_default)
    np.testing.assert_array_equal(node, realism)
    direct = {
        "savgol": lambda: savgol_params(
            getattr(spec, "window", 0), getattr(spec, "order", 0), DT, getattr(spec, "gap_tol", 0)
        ),
        "finite_difference": lambda: fd_params(getattr(spec, "tau", 0.0)),
        "kalman": lambda: kalman_params(
            spec.q,
            spec.r or 2.5e-7,
            model=spec.model,
            dt=DT,  # type: ignore[union-attr]
        ),
        "gait_ekf": lambda: gait_params(
            **{**spec.model_dump(exclude={"method"}), "r": spec.r or 2.5e-7},  # type: ignore[union-attr]
            dt=DT,
        ),
        "measured": lambda: np.zeros(1),
    }[spec.method]()
    np.testing.assert_array_equal(node, direct)


@pytest.mark.parametrize("spec", SPECS, ids=repr)
def test_the_realistic_packer_compiles_what_the_node_does(spec):
    """The realistic simulator's packer (sim.realistic, 800 Hz physics, 100 Hz handle) gives
    the node the parameter vector a NodeConfig of the same spec compiles."""
    s = Scenario().with_updates({"sim.dt": 0.00125, "sim.duration": 0.1})
    rz = Realism(estimator=spec)
    packed = _pack_run(RealisticRun(s, None, rz), 1.0)
    cfg = packed["node_config"]  # the realism's spec, its sensor-dependent default resolved
    assert cfg.estimator == spec.resolved(rz.kalman_r_default)
    node = node_batch([packed["scenario"]], [cfg])
    np.testing.assert_array_equal(node["est_par"][0], estimator_params(cfg))


@pytest.mark.parametrize("spec", SPECS[:-1], ids=repr)
def test_compiled_dispatch_equals_the_thin_class(spec):
    """estimator_update on the compiled parameters and state gives what the thin class of
    the same spec gives (a ramp with a curve, 60 samples)."""
    compiled = spec.compile(DT)
    np.testing.assert_array_equal(compiled.state, estimator_state(spec.method, compiled.params))
    est = spec.estimator(DT)
    assert isinstance(
        est, SavitzkyGolayVelocity | FiniteDifferenceVelocity | KalmanVelocity | GaitVelocity
    )
    np.testing.assert_array_equal(est.params, compiled.params)
    t = np.arange(60) * DT
    zs = np.stack([0.2 * t, 0.1 * t**2, np.zeros_like(t)], axis=1)
    trace = est.batch_filter(zs, t)
    v = np.empty(3)
    for k in range(t.size):
        status = estimator_update(spec.code, compiled.state, compiled.params, zs[k], t[k], v)
        assert status == trace.status[k]
        np.testing.assert_allclose(v, trace.v[k], rtol=0, atol=1e-12)


def test_resolved_makes_the_sensor_default_explicit():
    rz = Realism(estimator=Kalman(q=0.3))
    node = NodeConfig(estimator=rz.estimator.resolved(rz.kalman_r_default))
    assert node.estimator == Kalman(q=0.3, r=rz.kalman_r_default)
    np.testing.assert_array_equal(
        estimator_params(node), rz.estimator.params(DT, rz.kalman_r_default)
    )
    assert Kalman(r=1e-6).resolved(1.0).r == 1e-6 and SavitzkyGolay().resolved(1.0).window == 15


def test_measured_has_no_estimator_and_no_delay():
    m = Measured()
    c = m.compile(DT)
    assert (c.code, c.params.tolist(), c.state.tolist()) == (0, [0.0], [0.0])
    assert m.estimator(DT) is None and m.delay(DT) == 0.0
    assert m.frequency_response(DT, [1.0]) is None


@pytest.mark.parametrize(
    ("spec", "delay"),
    [
        (SavitzkyGolay(window=15, order=1), 7 * DT),  # linear phase: (w − 1)/2 samples
        (SavitzkyGolay(window=11, order=2), 0.0),  # exact on quadratics: no delay at f = 0
        (FiniteDifference(tau=0.0), DT / 2),  # backward difference: half a sample
    ],
)
def test_delay_and_response_are_the_estimators(spec, delay):
    assert spec.delay(DT) == pytest.approx(delay, abs=1e-12)
    r = spec.frequency_response(DT, [0.0, 1.0])
    assert r.group_delay[0] == pytest.approx(delay, abs=1e-12)
    assert r.gain[0] == pytest.approx(1.0)


def test_summary_names_the_settings():
    assert SavitzkyGolay().summary() == "savgol (window 15, order 1)"
    assert FiniteDifference().summary() == "finite_difference (τ = 50 ms)"
    assert Kalman().summary() == "kalman (cv, q = 0.05, r = handle noise²)"
    assert Measured().summary() == "measured"


def test_switching_method_by_dotted_update_starts_from_the_new_defaults():
    """--set realism.estimator.method=kalman on an SG spec: the SG keys are dropped, the
    Kalman keys set in the same call apply; the same method keeps the other settings."""
    rz = Realism(estimator=SavitzkyGolay(window=21))
    k = with_dotted_updates(rz, {"estimator.q": 0.2, "estimator.method": "kalman"})
    assert k.estimator == Kalman(q=0.2)
    same = with_dotted_updates(rz, {"estimator.method": "savgol", "estimator.order": 2})
    assert same.estimator == SavitzkyGolay(window=21, order=2)
    with pytest.raises(ValidationError, match=r"kalman\.window"):
        with_dotted_updates(rz, {"estimator.method": "kalman", "estimator.window": 5})


def test_old_node_keys_point_to_the_new_names():
    with pytest.raises(ValidationError, match=r"use estimator\.method = 'kalman'"):
        NodeConfig.model_validate({"velocity_source": "kalman"})
    with pytest.raises(ValidationError, match="use handle_rate_hz of the node config"):
        NodeConfig.model_validate({"estimator": {"handle_rate_hz": 50.0}})
    assert NodeConfig(estimator=Kalman()).velocity_source == "kalman"  # read-only alias
