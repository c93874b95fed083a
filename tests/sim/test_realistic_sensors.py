"""Sensors of the realistic loop: each stream has the configured rate, latency, bias and noise,
measured from the recorded streams (aeroguide.sim.realistic)."""

import numpy as np
import pytest
from pydantic import ValidationError

from aeroguide import Scenario
from aeroguide.realism import PoseSensor, Realism, Sensing, Sensor, Subject
from aeroguide.sim.realistic import simulate_realistic

DT = 0.00125
BASE = Scenario().with_updates(
    {
        "sim.duration": 6.0,
        "sim.dt": DT,
        "sim.control_dt": 0.01,
        "controller.law": "gamma_h",
        "robot.b_a": 60.0,
        "reference.p_h": (50.0, 0.0, 0.0),
        "sim.seed": 7,
    }
)
SUBJECT = Subject(m_h=70.0, b_h=15.0, v_target=0.2, gait_ratio=0.2, step_frequency=0.7)
# b_A = 60 = 4 b_H: the paper's Γ_H gain at 0.2 m/s sits on the sufficient bound (allow_unstable)


def _realism(force=None, handle=None, robot=None):
    s = Sensing()
    return Realism(
        sensing=Sensing(force=force or s.force, handle=handle or s.handle, robot=robot or s.robot)
    )


def _stream(meas, truth, period, latency):
    """Pair each sample i (taken at step i·period, available at i·period + latency)."""
    k = np.arange(0, truth.shape[0] - latency, period)
    return meas[k + latency], truth[k]


CASES = {
    # name: (realism, measured field, truth field, sign, rate, latency, noise, bias)
    "force": (
        _realism(force=Sensor(rate=800.0, noise_std=0.08, bias=(0.1, -0.05, 0.2), latency=0.0025)),
        "f_meas", "f_c", -1.0, 800.0, 0.0025, 0.08, (0.1, -0.05, 0.2),
    ),
    "handle": (
        _realism(handle=Sensor(rate=100.0, noise_std=0.002, bias=(0.003, 0.0, -0.001),
                               latency=0.02)),
        "p_h_meas", "p_h", 1.0, 100.0, 0.02, 0.002, (0.003, 0.0, -0.001),
    ),
    "robot_position": (
        _realism(robot=PoseSensor(rate=200.0, position_noise_std=0.004,
                                  position_bias=(0.01, 0.02, 0.0), latency=0.01)),
        "p_r_meas", "p_v", 1.0, 200.0, 0.01, 0.004, (0.01, 0.02, 0.0),
    ),
    "robot_velocity": (
        _realism(robot=PoseSensor(rate=100.0, velocity_noise_std=0.03,
                                  velocity_bias=(0.0, 0.01, -0.02), latency=0.005)),
        "v_r_meas", "v_v", 1.0, 100.0, 0.005, 0.03, (0.0, 0.01, -0.02),
    ),
}  # fmt: skip


@pytest.fixture(scope="module")
def streams():
    return {
        name: simulate_realistic(BASE, SUBJECT, c[0], allow_unstable=True)
        for name, c in CASES.items()
    }


@pytest.mark.parametrize("name", list(CASES))
def test_noise_and_bias_statistics(streams, name):
    _, meas, truth, sign, rate, lat, std, bias = CASES[name]
    res = streams[name]
    period, lat_steps = round(1 / (rate * DT)), round(lat / DT)
    m, t = _stream(getattr(res, meas), sign * getattr(res, truth), period, lat_steps)
    resid = m - t
    n = resid.shape[0]
    np.testing.assert_allclose(resid.mean(axis=0), bias, atol=4 * std / np.sqrt(n))
    np.testing.assert_allclose(resid.std(axis=0), std, rtol=4 / np.sqrt(2 * n))


@pytest.mark.parametrize("name", list(CASES))
def test_rate_and_latency(streams, name):
    """The stream changes exactly at the sensor ticks shifted by the latency."""
    _, meas, _, _, rate, lat, _, _ = CASES[name]
    res = streams[name]
    period, lat_steps = round(1 / (rate * DT)), round(lat / DT)
    x = getattr(res, meas)[:, 0]
    changes = np.flatnonzero(np.diff(x) != 0.0) + 1
    assert np.all((changes - lat_steps) % period == 0)
    duration = res.t[-1] - lat
    assert changes.size == pytest.approx(rate * duration, abs=1.0)


@pytest.mark.parametrize("name", list(CASES))
def test_noise_free_stream_is_the_delayed_held_truth(name):
    realism, meas, truth, sign, rate, lat, _, _ = CASES[name]
    sen = realism.sensing
    clean = Sensing(
        force=sen.force.model_copy(update={"noise_std": 0.0, "bias": (0.0, 0.0, 0.0)}),
        handle=sen.handle.model_copy(update={"noise_std": 0.0, "bias": (0.0, 0.0, 0.0)}),
        robot=sen.robot.model_copy(
            update={"position_noise_std": 0.0, "velocity_noise_std": 0.0,
                    "position_bias": (0.0, 0.0, 0.0), "velocity_bias": (0.0, 0.0, 0.0)}
        ),
    )  # fmt: skip
    res = simulate_realistic(BASE, SUBJECT, Realism(sensing=clean), allow_unstable=True)
    period, lat_steps = round(1 / (rate * DT)), round(lat / DT)
    k = np.arange(res.t.size)
    held = np.maximum((k - lat_steps) // period * period, 0)  # before t = 0: the initial sample
    np.testing.assert_array_equal(getattr(res, meas), sign * getattr(res, truth)[held])


def test_ideal_sensing_reads_the_truth():
    r = simulate_realistic(
        BASE, SUBJECT, Realism(sensing=Sensing(mode="ideal")), allow_unstable=True
    )
    np.testing.assert_array_equal(r.f_meas, -r.f_c)
    np.testing.assert_array_equal(r.p_h_meas, r.p_h)
    np.testing.assert_array_equal(r.p_r_meas, r.p_v)


def test_sensor_grid_errors_name_the_field():
    bad = _realism(force=Sensor(rate=700.0, noise_std=0.0))
    with pytest.raises(ValueError, match=r"realism.sensing.force.rate: value=.*: 1/rate = "):
        simulate_realistic(BASE, SUBJECT, bad, allow_unstable=True)
    bad = _realism(handle=Sensor(rate=100.0, noise_std=0.0, latency=0.001))
    rule = r"realism.sensing.handle.latency: value=0.001: latency = 0.001 s"
    with pytest.raises(ValueError, match=rule):
        simulate_realistic(BASE, SUBJECT, bad, allow_unstable=True)
    with pytest.raises(ValidationError, match="noise_std"):
        Sensor(rate=100.0, noise_std=-1.0)
    with pytest.raises(ValidationError, match="extra"):
        Sensing.model_validate({"force": {"rate": 800.0, "noise_std": 0.1, "gain": 2.0}})
