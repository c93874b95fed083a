"""A realistic run (sensors, estimator, tracking, subject) as a bag: the sensor topics carry
what the controller had, the ground truth what happened; and ``reproduce --bag``."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

pytest.importorskip("rosbags")

from typer.testing import CliRunner

from aeroguide.cli import app
from aeroguide.experiments.reproduce import ReproduceConfig, build_runs, run_reproduction
from aeroguide.io.ros2 import EvalOptions, evaluate_bag
from aeroguide.io.ros2.bag import read_bag
from aeroguide.io.ros2.record import write_bag
from aeroguide.io.ros2.topics import TopicMap

SHORT = {"duration": 4.0, "window": 2.0, "n_subjects": 1, "speeds": [0.2], "b_a_gamma_h": [60.0]}


@pytest.fixture(scope="module")
def rep():
    return run_reproduction(ReproduceConfig().with_updates(SHORT))


def test_sensor_topics_are_the_measurements_and_ground_truth_the_truth(rep, tmp_path):
    res = rep.results[0]
    bag = write_bag(res, tmp_path / "run")
    tm = TopicMap()
    got = read_bag(bag, [tm.wrench, tm.handle_pose, tm.robot_odometry, tm.velocity_estimate,
                         tm.gt_robot_odometry, tm.gt_cable_wrench, tm.setpoint])  # fmt: skip
    assert len(got[tm.wrench]) == res.t.size
    np.testing.assert_array_equal(got[tm.wrench]["force"], res.f_meas)
    np.testing.assert_array_equal(got[tm.handle_pose]["position"], res.p_h_meas)
    np.testing.assert_array_equal(got[tm.robot_odometry]["position"], res.p_r_meas)
    np.testing.assert_array_equal(got[tm.velocity_estimate]["linear"], res.v_h_est)
    np.testing.assert_array_equal(got[tm.gt_robot_odometry]["position"], res.p_v)  # the vehicle
    np.testing.assert_array_equal(got[tm.gt_cable_wrench]["force"], res.f_c)
    np.testing.assert_array_equal(got[tm.setpoint]["position"], res.p_ref)
    # the measurements differ from the truth (noise, bias, latency) but stay close to it
    assert not np.array_equal(res.f_meas, -res.f_c)
    assert np.abs(res.f_meas + res.f_c).max() < 1.0


def test_evaluating_the_bag_gives_the_runs_metrics(rep, tmp_path):
    """The bag evaluator on the measured wrench and the true handle twist recomputes the run's
    metrics from the 100 Hz recording; the run sums every 800 Hz step of the *true* force, the
    bag holds the measured one (noise 0.05 N, a bias, 2.5 ms latency): close, not equal."""
    res = rep.results[0]
    bag = write_bag(res, tmp_path / "run")
    m = evaluate_bag(bag, options=EvalOptions(speed_topic=TopicMap().gt_human_twist))
    assert m["force_error_mean"] == pytest.approx(res.metrics["force_error_mean"], rel=0.1)
    assert m["human_speed_mean"] == pytest.approx(res.metrics["human_speed_mean"], rel=0.01)
    assert m["slack_fraction"] == res.metrics["slack_fraction"] == 0.0


def test_cli_reproduce_bag_writes_one_bag_per_run(tmp_path):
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
