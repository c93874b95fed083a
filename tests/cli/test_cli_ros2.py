"""The ROS 2 commands: ``simulate --bag``, ``evaluate``, ``plant`` and ``node``.

Bags are checked against the library (:func:`aeroguide.ros2.evaluate_bag`) and the
simulator's own metrics; every bad input ends with exit status 2, a message that names the
problem and no traceback. ``plant`` and ``node`` run briefly in-process on the loopback-only
DDS configuration, each test in a domain of its own.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from cli_checks import assert_bad_input
from typer.testing import CliRunner

pytest.importorskip("rosbags")

from aeroguide.cli import app
from aeroguide.params import Scenario
from aeroguide.ros2 import METRICS, EvalOptions, bag_info, evaluate_bag
from aeroguide.sim import METRIC_NAMES, simulate

SHORT = ["--set", "sim.duration=2"]


def run(*args: str):
    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("cli") / "run"
    res = run("simulate", *SHORT, "--bag", path, "--json")
    assert res.exit_code == 0, res.stderr
    assert json.loads(res.stdout)["outputs"]["bag"] == str(path)
    return path


def test_help_lists_the_ros2_commands():
    res = run("--help")
    for cmd in ("plant", "node", "evaluate"):
        assert cmd in res.stdout
    assert "--bag" in run("simulate", "--help").stdout


# ----------------------------------------------------------------------- simulate --bag


def test_simulate_bag_has_the_default_rates(bag):
    info = bag_info(bag)
    counts = {t: (m, info.counts[t]) for t, m in info.topics.items()}
    # 2 s on the 1 kHz grid: force topics at 1 kHz (2001 samples), the others at 100 Hz
    assert counts["/aeroguide/force_sensor/wrench"] == ("geometry_msgs/msg/WrenchStamped", 2001)
    assert counts["/aeroguide/robot/setpoint"][1] == 2001
    assert counts["/aeroguide/human/handle_pose"] == ("geometry_msgs/msg/PoseStamped", 201)
    assert counts["/aeroguide/robot/odometry"] == ("nav_msgs/msg/Odometry", 201)
    assert counts["/tf"][1] == 201 and counts["/tf_static"][1] == 1


def test_simulate_bag_topics_are_at_their_documented_rates(bag):
    """Every topic at the rate of aeroguide.cli.bag's notes: force topics and the set-point at
    the recorded rate up to 1 kHz, the others at up to 100 Hz (header stamps, evenly spaced)."""
    from aeroguide.cli.bag import FAST_ROLES
    from aeroguide.ros2.bag import read_bag
    from aeroguide.ros2.topics import TopicMap

    tm = TopicMap()
    got = read_bag(bag)
    for role in ("wrench", "handle_pose", "robot_odometry", "velocity_estimate", "setpoint",
                 "guidance_force", "admittance_input", "goal", "gt_cable_wrench"):  # fmt: skip
        rate = 1000.0 if role in FAST_ROLES else 100.0
        st = got[getattr(tm, role)].stamp_ns
        assert st.size == 2 * rate + 1, role
        assert set(np.diff(st).tolist()) == {round(1e9 / rate)}, role


def test_simulate_bag_rate_override(tmp_path):
    res = run("simulate", *SHORT, "--bag", tmp_path / "b", "--bag-rate", "wrench=500", "--json")
    assert res.exit_code == 0, res.stderr
    counts = bag_info(tmp_path / "b").counts
    assert counts["/aeroguide/force_sensor/wrench"] == 1001


@pytest.mark.parametrize(
    ("rate", "needles"),
    [
        ("wrench=300", ["does not divide the recorded rate 1000 Hz", "250 and 333.333 Hz"]),
        ("wrenchh=100", ["unknown roles ['wrenchh']"]),
        ("wrench", ["expected ROLE=HZ"]),
        ("wrench=fast", ["expected ROLE=HZ"]),
    ],
)
def test_simulate_bad_bag_rates(tmp_path, rate, needles):
    res = run("simulate", *SHORT, "--bag", tmp_path / "b", "--bag-rate", rate, "--json")
    assert_bad_input(res, *needles)
    assert not (tmp_path / "b").exists()


def test_simulate_refuses_an_existing_bag(bag):
    res = run("simulate", *SHORT, "--bag", bag)
    assert_bad_input(res, "--bag:", "already has a bag", "--force")


# ---------------------------------------------------------------------------- evaluate


def test_evaluate_json_equals_the_library_and_the_simulator(bag):
    res = run("evaluate", bag, "--slack-tension", "0", "--json")
    assert res.exit_code == 0, res.stderr
    out = json.loads(res.stdout)
    assert set(out["metrics"]) == set(METRICS)
    lib = evaluate_bag(bag, options=EvalOptions(slack_tension=0.0))
    assert out["metrics"] == lib.metrics and out["window_s"] == list(lib.window)
    sim = simulate(Scenario().with_updates({"sim.duration": 2.0})).metrics
    for k in METRIC_NAMES:  # the bag's samples vs every physics step: close, not equal
        assert out["metrics"][k] == pytest.approx(sim[k], rel=0.02, abs=2e-3), k


def test_evaluate_options_are_passed_through(bag):
    res = run(
        "evaluate", bag, "--window", "0.5,1.5", "--gamma-max", "3", "--direction", "1,0",
        "--json",
    )  # fmt: skip
    assert res.exit_code == 0, res.stderr
    out = json.loads(res.stdout)
    assert out["window_s"] == [0.5, 1.5]
    assert "constant γ_xy = 3.0 N along (1.0, 0.0)" in out["sources"]["desired_force"]
    text = run("evaluate", bag, "--window", "1")
    assert text.exit_code == 0 and "force_error_mean" in text.stdout


@pytest.mark.parametrize(
    ("args", "needles"),
    [
        (["--topics", "wrench=/ft"], ["no wrench topic '/ft' in the bag", "/aeroguide/"]),
        (["--topics", "wrenchh=/ft"], ["unknown role 'wrenchh'"]),
        (
            ["--topics", "wrench=/aeroguide/human/handle_pose,handle_pose=/x/pose"],
            ["wrench", "geometry_msgs/msg/PoseStamped"],
        ),
        (["--topics", "wrench=/aeroguide/human/handle_pose"], ["--topics:", "are both"]),
        (["--window", "100,200"], ["empty window"]),
        (["--window", "50"], ["longer than the span"]),
        (["--window", "soon"], ["--window 'soon'"]),
        (["--direction", "1,0"], ["direction needs gamma_max"]),
        (["--gamma-max", "3", "--direction", "1"], ["--direction '1': expected two numbers"]),
        (["--stamps", "wall"], ["stamps"]),
    ],
)
def test_evaluate_errors_exit_2_with_a_clear_message(bag, args, needles):
    assert_bad_input(run("evaluate", bag, *args, "--json"), "aeroguide: error:", *needles)


def test_evaluate_missing_or_broken_bag(tmp_path):
    assert_bad_input(run("evaluate", tmp_path / "nope"), "no bag at")
    broken = tmp_path / "broken.mcap"
    broken.write_bytes(b"not a bag")
    res = run("evaluate", broken, "--json")
    assert_bad_input(res, "aeroguide: error:")


def test_evaluate_a_bag_without_a_guidance_force_topic(tmp_path):
    """A real robot's bag has no γ topic: every metric but the force error, which --gamma-max
    gives; a wrench in a sensor frame without transforms needs --wrench-axes world."""
    from aeroguide.ros2 import read_bag, write_streams
    from aeroguide.ros2.bag import Stream

    src = tmp_path / "src"
    assert run("simulate", *SHORT, "--bag", src).exit_code == 0
    keep = ["/aeroguide/force_sensor/wrench", "/aeroguide/human/handle_pose"]
    series = read_bag(src, keep)
    write_streams(tmp_path / "real", [Stream.of_series(t, series[t]) for t in keep])
    res = run("evaluate", tmp_path / "real", "--gamma-max", "3", "--json")
    assert_bad_input(res, "no robot odometry", "wrench_axes='world'")  # no tf_static either
    res = run("evaluate", tmp_path / "real", "--wrench-axes", "world", "--json")
    assert res.exit_code == 0, res.stderr
    out = json.loads(res.stdout)
    assert set(out["metrics"]) == set(METRICS) - {"force_error_mean", "force_error_std"}
    assert set(out["unavailable"]) == {"force_error_mean", "force_error_std"}
    res = run("evaluate", tmp_path / "real", "--gamma-max", "3", "--wrench-axes", "world", "--json")
    assert res.exit_code == 0, res.stderr
    assert "norm error" in json.loads(res.stdout)["sources"]["desired_force"]


# ------------------------------------------------------------------------- plant / node


@pytest.fixture
def domain(monkeypatch):
    pytest.importorskip("cyclonedds")
    from aeroguide.ros2.dds import free_domain_id, loopback_config

    monkeypatch.setenv("CYCLONEDDS_URI", loopback_config())
    monkeypatch.delenv("ROS_DOMAIN_ID", raising=False)
    return str(free_domain_id())


def test_plant_runs_briefly_and_reports_the_metrics(domain):
    res = run("plant", "--domain", domain, "--loopback", "--duration", "0.2", "--json")
    assert res.exit_code == 0, res.stderr
    out = json.loads(res.stdout)
    assert set(out["metrics"]) == set(METRIC_NAMES)
    assert out["ticks"] == 160 and out["window"] == pytest.approx(0.1)  # half the run
    assert out["published"]["wrench"] == 161 and out["published"]["handle_pose"] == 21
    assert out["first_setpoint_t"] is None  # nobody sent set-points: the robot held
    assert out["final_state"]["v_h"] == [0.0, 0.0, 0.0]
    text = run("plant", "--domain", domain, "--loopback", "--duration", "0.05")
    assert text.exit_code == 0 and "human_speed_mean" in text.stdout


def test_plant_walks_the_realistic_subject(domain, tmp_path):
    """``--set realism.subject.*`` (or a file's [realism.subject]) is the plant's human, as
    for ``simulate --realistic``; the rest of [realism] is noted as unused."""
    base = ["plant", "--domain", domain, "--loopback", "--duration", "0.05", "--json"]
    res = run(*base, "--set", "realism.subject.kind=reactive", "--set",
              "realism.subject.speed=0.2")  # fmt: skip
    assert res.exit_code == 0, res.stderr
    sub = json.loads(res.stdout)["subject"]
    assert sub["v_target"] == 0.2 and sub["gait_ratio"] > 0  # the reproduction's subject 1
    assert "note" not in res.stderr
    f = tmp_path / "s.toml"
    f.write_text('[realism.sensing]\nmode = "ideal"\n')
    res = run(*base, f)
    assert res.exit_code == 0 and json.loads(res.stdout)["subject"] is None  # passive
    assert "plant uses only [realism.subject]" in res.stderr
    assert_bad_input(run(*base, "--set", "realism.subject.kind=brisk"), "realism.subject.kind")


def test_node_runs_briefly_and_reports_latency_and_deadlines(domain):
    res = run("node", "--domain", domain, "--loopback", "--duration", "0.2", "--json")
    assert res.exit_code == 0, res.stderr
    out = json.loads(res.stdout)
    assert {"latency_ms", "missed_deadlines", "received", "states", "diagnostics"} <= set(out)
    assert out["states"] == {"idle": out["ticks"]}  # no inputs: idle, nothing sent
    assert out["setpoints_sent"] == 0 and out["received"]["wrench"] == 0
    assert out["latency_ms"]["step"]["count"] == out["ticks"] > 0
    assert out["rate_hz"] == 800.0
    text = run("node", "--domain", domain, "--loopback", "--duration", "0.05", "--rate", "100")
    assert text.exit_code == 0 and "100 Hz" in text.stdout
    assert "own pauses: 0 bridged (0 steps)" in text.stdout
    assert out["diagnostics"]["self_pauses"] == 0  # idle: nothing to bridge


@pytest.mark.parametrize(
    ("args", "needles"),
    [
        (["plant", "--pose-rate", "300"], ["--pose-rate = 300.0 Hz must divide --wrench-rate"]),
        (["plant", "--tracking", "mpc"], ["tracking = 'mpc'"]),
        (["plant", "--duration", "-1"], ["--duration = -1.0"]),
        (["plant", "--topics", "wrench=bad name"], ["absolute ROS 2 name"]),
        (["plant", "--set", "human.m_h=-1"], ["human.m_h"]),
        (["node", "--rate", "0"], ["--rate = 0.0"]),
        (["node", "--node-set", "timeouts.wrench=-1"], ["timeouts.wrench"]),
        (["node", "--node-set", "self_pause.max_pause=5"], ["self_pause.max_pause"]),
        (["node", "--node-set", "rate"], ["--node-set 'rate': expected KEY=VALUE"]),
        (["node", "--wrench-axes", "level"], ["--wrench-axes 'level'", "world, body, sensor"]),
        (["plant", "--sensor-rpy", "0,90"], ["--sensor-rpy '0,90'", "three finite angles"]),
        (["plant", "--sensor-rpy", "0,nan,1"], ["--sensor-rpy '0,nan,1'"]),
    ],
)
def test_plant_and_node_bad_input_exit_2(domain, args, needles):
    assert_bad_input(run(*args, "--domain", domain, "--loopback", "--json"), *needles)


def test_domain_out_of_range(domain):
    assert_bad_input(run("plant", "--domain", "999", "--json"), "--domain 999: must be in 0..232")


def test_ros_domain_id_is_the_default_domain(monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", "abc")
    assert_bad_input(run("plant", "--duration", "0.01"), "ROS_DOMAIN_ID = 'abc'")


def test_default_bag_rates_follow_the_recording_grid():
    from aeroguide.cli.bag import default_bag_rates

    res = simulate(Scenario().with_updates({"sim.duration": 0.1, "sim.record_every": 3}))
    r = default_bag_rates(res)  # f_rec = 333.3 Hz: force topics at it, the others at 333.3/4
    assert r["wrench"] == pytest.approx(1000 / 3) and r["handle_pose"] == pytest.approx(250 / 3)


def test_node_measured_velocity_reads_the_handle_velocity_role(domain):
    base = ["node", "--domain", domain, "--loopback", "--duration", "0.05", "--json"]
    measured = ["--node-set", "estimator.method=measured"]
    assert_bad_input(run(*base, "--handle-velocity-topic", "/v"), "estimator.method=measured")
    assert_bad_input(
        run(*base, *measured, "--handle-velocity-topic", "/aeroguide/human/handle_pose"),
        "distinct from the other topics",
    )
    for extra in ([], ["--handle-velocity-topic", "/vicon/v"], ["--topics", "handle_velocity=/v"]):
        res = run(*base, *measured, *extra)  # the role's default name, or the one given
        assert res.exit_code == 0, res.stderr
        assert json.loads(res.stdout)["received"]["handle_velocity"] == 0
    res = run(*base)
    assert "handle_velocity" not in json.loads(res.stdout)["received"]


def test_plant_waiting_for_a_setpoint_that_never_comes(domain):
    res = run(
        "plant", "--domain", domain, "--loopback", "--duration", "1", "--wait-for-setpoint",
        "0.1", "--json",
    )  # fmt: skip
    assert res.exit_code == 1 and res.stdout == ""
    assert "no set-point on /aeroguide/robot/setpoint within 0.1 s" in res.stderr


def test_node_publishes_the_adaptation_at_most_at_100_hz(domain):
    """With controller.adaptation, ``aeroguide node`` (800 Hz) writes the adaptation's report
    every 8th tick (docs/adaptation.md); without it, no such topic."""
    base = ["node", "--domain", domain, "--loopback", "--duration", "0.1", "--json"]
    adaptive = ["--set", "controller.law=gamma_h", "--set", "controller.adaptation=rls"]
    res = run(*base, *adaptive)
    assert res.exit_code == 0, res.stderr
    out = json.loads(res.stdout)
    assert out["published"]["adaptation"] == out["ticks"] // 8 > 0
    assert out["diagnostics"]["adaptation"]["method"] == "rls"
    assert json.loads(run(*base).stdout)["published"] == {}
