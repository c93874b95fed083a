"""A realistic run (sensors, estimator, tracking, subject) as a bag: every topic at its own
source's rate — the 800 Hz force sensor, the 100 Hz motion capture and pose estimate, the
100 Hz law — with the sensors' own stamps (sampling time, logged at arrival) and values; the
ground truth at the recorded rate; and ``reproduce --bag``."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

pytest.importorskip("rosbags")

from typer.testing import CliRunner

from aeroguide.cli import app
from aeroguide.experiments.reproduce import ReproduceConfig, build_runs, run_reproduction
from aeroguide.ros2 import BagError, EvalOptions, evaluate_bag
from aeroguide.ros2.bag import read_bag
from aeroguide.ros2.messages import NS_PER_S
from aeroguide.ros2.record import write_bag
from aeroguide.ros2.topics import TopicMap

SHORT = {"duration": 4.0, "window": 2.0, "n_subjects": 1, "speeds": [0.2], "b_a_gamma_h": [60.0]}
TM = TopicMap()


@pytest.fixture(scope="module")
def rep():
    return run_reproduction(ReproduceConfig().with_updates(SHORT), keep_samples=True)


@pytest.fixture(scope="module")
def bag(rep, tmp_path_factory):
    return write_bag(rep.results[0], tmp_path_factory.mktemp("bags") / "run")


def _mcap_messages(bag_dir) -> dict[str, list[tuple[int, object]]]:
    """(log time, decoded message) per topic, read with the independent mcap reader."""
    mcap_reader = pytest.importorskip("mcap.reader")
    decoder = pytest.importorskip("mcap_ros2.decoder")
    out: dict[str, list[tuple[int, object]]] = {}
    (path,) = bag_dir.glob("*.mcap")
    with path.open("rb") as f:
        reader = mcap_reader.make_reader(f, decoder_factories=[decoder.DecoderFactory()])
        for _, channel, message, decoded in reader.iter_decoded_messages():
            out.setdefault(channel.topic, []).append((message.log_time, decoded))
    return out


def test_each_topic_is_at_its_sources_rate_with_its_stamps_and_values(rep, bag):
    """Read with the mcap reader (not the one that wrote): header stamps at the sampling
    times of each sensor (800 Hz force, 100 Hz handle and pose) and of the law (100 Hz), log
    times later by the sensor's latency, values equal to the simulator's samples."""
    res, sm = rep.results[0], rep.results[0].samples
    got = _mcap_messages(bag)

    def ns(stamp):
        return stamp.sec * NS_PER_S + stamp.nanosec

    def logs(topic):
        return np.array([t for t, _ in got[topic]])

    expect = {  # topic: (rate [Hz], latency [s], sample times [s])
        TM.wrench: (800.0, 0.0025, sm.t_force),
        TM.handle_pose: (100.0, 0.01, sm.t_handle),
        TM.robot_odometry: (100.0, 0.01, sm.t_pose),
        TM.tf: (100.0, 0.01, sm.t_pose),
        TM.velocity_estimate: (100.0, 0.0, sm.t_control),
        TM.guidance_force: (100.0, 0.0, sm.t_control),
        TM.admittance_input: (100.0, 0.0, sm.t_control),
        TM.setpoint: (100.0, 0.0, sm.t_control),
        TM.gt_cable_wrench: (100.0, 0.0, res.t),  # ground truth: the recording (record_every 8)
    }
    for topic, (rate, latency, t) in expect.items():
        header = (lambda m: m.transforms[0].header) if topic == TM.tf else (lambda m: m.header)
        st = np.array([ns(header(m).stamp) for _, m in got[topic]])
        assert st.size == round(SHORT["duration"] * rate) + 1, topic
        np.testing.assert_array_equal(st, np.rint(t * NS_PER_S).astype(np.int64), err_msg=topic)
        np.testing.assert_allclose(np.diff(st), NS_PER_S / rate, atol=1, err_msg=topic)
        np.testing.assert_array_equal(logs(topic) - st, round(latency * NS_PER_S), err_msg=topic)

    def vec(topic, get):
        return np.array([[getattr(get(m), a) for a in "xyz"] for _, m in got[topic]])

    np.testing.assert_array_equal(vec(TM.wrench, lambda m: m.wrench.force), sm.force)
    np.testing.assert_array_equal(vec(TM.handle_pose, lambda m: m.pose.position), sm.handle)
    np.testing.assert_array_equal(
        vec(TM.robot_odometry, lambda m: m.pose.pose.position), sm.pose_position
    )
    np.testing.assert_array_equal(
        vec(TM.robot_odometry, lambda m: m.twist.twist.linear), sm.pose_velocity
    )
    np.testing.assert_array_equal(vec(TM.velocity_estimate, lambda m: m.twist.linear), sm.v_h_est)
    np.testing.assert_array_equal(vec(TM.guidance_force, lambda m: m.wrench.force), sm.gamma)
    np.testing.assert_array_equal(vec(TM.gt_cable_wrench, lambda m: m.wrench.force), res.f_c)


def test_samples_are_what_the_controller_held(rep):
    """The recorded 'as available' values are the samples delayed by the latency and held:
    at each recorded step k the force is the sample taken at k − 2 steps (2.5 ms), the
    handle the last sample at or before k − 8 steps (10 ms at 100 Hz)."""
    res, sm = rep.results[0], rep.results[0].samples
    dt = res.scenario.sim.dt
    k = np.rint(res.t / dt).astype(int)  # recorded steps (every 8)
    ok = k >= 8
    np.testing.assert_array_equal(res.f_meas[ok], sm.force[k[ok] - 2])
    np.testing.assert_array_equal(res.p_h_meas[ok], sm.handle[(k[ok] - 8) // 8])
    np.testing.assert_array_equal(res.gamma, sm.gamma[k // 8])
    # noise, bias: the measurements differ from the truth but stay close to it
    f_true = -res.f_c
    assert not np.array_equal(sm.force[k], f_true)
    assert np.abs(sm.force[k] - f_true).max() < 1.0
    # the memory documented in simulate_realistic_batch: 8 (4 n_f + 4 n_m + 7 n_p + 24 n_c)
    n_f, n_100 = 4 * 800 + 1, 4 * 100 + 1
    assert sm.nbytes == 8 * (4 * n_f + (4 + 7 + 24) * n_100)


def test_evaluating_the_bag_gives_the_runs_metrics(rep, bag):
    """The bag evaluator on the measured 800 Hz wrench and the true handle twist recomputes the
    run's metrics; the run sums every step of the *true* force, the bag holds the measured one
    (noise 0.05 N, bias (0.03, −0.02, 0.05) N on the force on the robot): close, not equal —
    the felt force is lower by the bias along the pull (x), 0.03 N."""
    res = rep.results[0]
    m = evaluate_bag(bag, options=EvalOptions(speed_topic=TM.gt_human_twist))
    assert m.n_samples["force"] == round(SHORT["window"] * 800) + 1
    assert m["force_error_mean"] == pytest.approx(res.metrics["force_error_mean"], rel=0.05)
    assert m["cable_force_planar_mean"] == pytest.approx(
        res.metrics["cable_force_planar_mean"] - 0.03, abs=0.005
    )
    assert m["human_speed_mean"] == pytest.approx(res.metrics["human_speed_mean"], rel=0.01)
    assert m["slack_fraction"] == res.metrics["slack_fraction"] == 0.0


def test_a_realistic_run_without_samples_is_refused(tmp_path):
    res = run_reproduction(ReproduceConfig().with_updates({**SHORT, "duration": 2.0,
                                                           "window": 1.0})).results[0]  # fmt: skip
    with pytest.raises(BagError, match="keep_samples=True"):
        write_bag(res, tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_rates_lower_a_sensor_topic_by_a_factor_of_its_own_rate(rep, tmp_path):
    bag = write_bag(rep.results[0], tmp_path / "run", rates={"wrench": 400.0})
    w = read_bag(bag, [TM.wrench])[TM.wrench]
    np.testing.assert_array_equal(w["force"], rep.results[0].samples.force[::2])
    with pytest.raises(BagError, match="exceeds its sample rate 800 Hz"):
        write_bag(rep.results[0], tmp_path / "x", rates={"wrench": 1600.0})


def test_cli_reproduce_bag_writes_one_bag_per_run_at_the_sensor_rates(tmp_path):
    out, bags = tmp_path / "out", tmp_path / "bags"
    args = ["reproduce", "--out", str(out), "--bag", str(bags), "--no-sensitivity",
            "--no-animation"] + [f"--set={k}={v}" for k, v in SHORT.items()]  # fmt: skip
    r = CliRunner().invoke(app, args)
    assert r.exit_code == 0, r.stderr
    info, _ = build_runs(ReproduceConfig().with_updates(SHORT))
    names = sorted(f"{d['controller']}_v{d['speed']:g}_s{d['subject']}" for d in info)
    assert sorted(p.name for p in bags.iterdir()) == names
    assert all((bags / n / "metadata.yaml").is_file() for n in names)
    if importlib.util.find_spec("foxglove"):  # the live view's channels beside each bag
        assert all((bags / n / "foxglove.mcap").is_file() for n in names)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bags", "out"]  # no temp folders
    got = read_bag(bags / names[0], [TM.wrench, TM.handle_pose])
    for topic, rate in ((TM.wrench, 800.0), (TM.handle_pose, 100.0)):
        st = got[topic].stamp_ns
        assert st.size == round(SHORT["duration"] * rate) + 1
        assert np.median(np.diff(st)) == NS_PER_S / rate
