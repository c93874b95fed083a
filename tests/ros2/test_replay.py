"""``aeroguide.ros2.replay`` and ``aeroguide replay``: a bag's measurements through the node.

The reference bags hold set-points that :class:`GuidanceNode` itself produced from the
realistic simulator's sensor samples, fed here by a separate, plain implementation of the
timing contract of issue #9 (messages at their arrival ``stamp + latency`` with their stamps
as times, ties in the order wrench, handle pose, odometry; a step after the messages of its
time). Replaying such a bag must give back the same set-points (≤ 1e-9), so the bag round
trip (stamps, log times, start time, frames, topic choice, the node settings) loses nothing.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from aeroguide import Scenario
from aeroguide.cli import app

pytest.importorskip("rosbags")

from aeroguide.ros2.bag import BagError, Stream, bag_info, write_streams
from aeroguide.ros2.record import write_bag
from aeroguide.ros2.replay import replay_bag, write_setpoints
from aeroguide.ros2.series import TopicSeries
from aeroguide.ros2.topics import (
    ODOMETRY,
    POSE_STAMPED,
    TWIST_STAMPED,
    WRENCH_STAMPED,
    TopicMap,
)
from aeroguide.runtime import GuidanceNode, NodeConfig

START_NS = 1_700_000_000_123_456_789
"""A wall-clock epoch as the bag's t = 0 (node times are relative to it)."""
CONTROL_DT = 0.005
SCENARIO = Scenario().with_updates(
    {
        "controller.law": "gamma_h",
        "robot.b_a": 60.0,
        "sim.duration": 12.0,
        "sim.dt": 0.00125,
        "sim.control_dt": CONTROL_DT,
        "sim.record_every": 8,
    }
)
"""Γ_H (the law reads the v_H estimate), 2401 control ticks at 200 Hz."""


def run(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def node_setpoints(result, config: NodeConfig) -> dict[str, np.ndarray]:
    """The node's set-points from the run's sensor samples, fed by the contract."""
    sm = result.samples

    def ns(t, lat=0.0):
        return START_NS + np.round(np.asarray(t) * 1e9).astype(np.int64) + round(lat * 1e9)

    events = []
    for order, (t, lat, vals) in enumerate(
        [
            (sm.t_force, sm.force_latency, sm.force),
            (sm.t_handle, sm.handle_latency, sm.handle),
            (sm.t_pose, sm.pose_latency, np.hstack([sm.pose_position, sm.pose_velocity])),
        ]
    ):
        stamp, log = ns(t), ns(t, lat)
        events += [(int(log[i]), order, int(stamp[i]), vals[i]) for i in range(len(t))]
    events.sort(key=lambda e: (e[0], e[1]))
    node = GuidanceNode(result.scenario, config)
    node.start(0.0)
    steps = ns(sm.t_control)
    p, v = np.full((steps.size, 3), np.nan), np.full((steps.size, 3), np.nan)
    j = 0
    for k, step in enumerate(steps):
        while j < len(events) and events[j][0] <= step:
            _, order, stamp, x = events[j]
            t = (stamp - START_NS) / 1e9
            if order == 0:
                node.on_wrench(t, x)
            elif order == 1:
                node.on_handle_pose(t, x)
            else:
                node.on_odometry(t, x[:3], x[3:])
            j += 1
        sp = node.step((step - START_NS) / 1e9)
        p[k], v[k] = sp.p, sp.v
    return {"p_ref": p, "v_ref": v}


@pytest.fixture(scope="module")
def realistic():
    from aeroguide.sim.realistic import simulate_realistic

    return simulate_realistic(SCENARIO, keep_samples=True, record_every=8)


@pytest.fixture(scope="module")
def node_bag(realistic, tmp_path_factory):
    """A realistic run's bag whose set-points are the node's (default settings at the
    control rate, found from the set-points)."""
    config = NodeConfig(rate_hz=1.0 / CONTROL_DT)
    sp = node_setpoints(realistic, config)
    res = dataclasses.replace(realistic, samples=dataclasses.replace(realistic.samples, **sp))
    bag = write_bag(res, tmp_path_factory.mktemp("replay") / "node", start_ns=START_NS)
    return bag, sp


def test_replay_reproduces_the_nodes_setpoints(node_bag):
    bag, sp = node_bag
    r = replay_bag(bag)
    valid = np.isfinite(sp["p_ref"]).all(axis=1)
    assert r.node_config.rate_hz == 1.0 / CONTROL_DT  # from the set-points' stamps
    assert r.setpoints_compared == int(valid.sum()) > 2000
    assert r.setpoint_max_abs_diff["position"] <= 1e-9
    assert r.setpoint_max_abs_diff["velocity"] <= 1e-9
    assert r.start_ns == START_NS and r.t[0] == 0.0
    np.testing.assert_array_equal(np.isfinite(r.p).all(axis=1), valid)
    assert r.messages["wrench"]["unresolved"] == 0


def test_a_modified_node_setting_changes_the_setpoints(node_bag):
    bag, _ = node_bag
    r = replay_bag(bag, node_set={"estimator.window": 31, "estimator.order": 1})
    assert r.setpoints_compared > 2000
    assert r.setpoint_max_abs_diff["velocity"] > 1e-4  # Γ_H reads a slower v_H estimate


def test_the_bags_node_config_is_used(realistic, tmp_path):
    config = NodeConfig(rate_hz=1.0 / CONTROL_DT, estimator={"method": "kalman"})
    sp = node_setpoints(realistic, config)
    res = dataclasses.replace(realistic, samples=dataclasses.replace(realistic.samples, **sp))
    object.__setattr__(res, "node_config", config)  # as a run that records its node settings
    bag = write_bag(res, tmp_path / "kalman", start_ns=START_NS)
    r = replay_bag(bag)
    assert r.node_config == config and r.sources["node_config"].startswith("bag")
    assert r.setpoint_max_abs_diff["position"] <= 1e-9
    assert r.setpoint_max_abs_diff["velocity"] <= 1e-9


def test_written_setpoints_replay_as_the_comparison(node_bag, tmp_path):
    bag, _ = node_bag
    r = replay_bag(bag)
    out = write_setpoints(r, tmp_path / "sp")
    from aeroguide.ros2.bag import read_bag

    back = read_bag(out, [TopicMap().setpoint])[TopicMap().setpoint]
    assert len(back) == int(r.valid.sum())
    np.testing.assert_array_equal(back["position"], r.p[r.valid])
    np.testing.assert_array_equal(back.stamp_ns, r.stamp_ns[r.valid])


def test_cli_json_and_out(node_bag, tmp_path):
    bag, _ = node_bag
    res = run("replay", bag, "--json", "--out", tmp_path / "out")
    assert res.exit_code == 0, res.stderr
    d = json.loads(res.stdout)
    assert d["setpoints_compared"] > 2000
    assert max(d["setpoint_max_abs_diff"].values()) <= 1e-9
    assert set(d["setpoint_max_abs_diff_at"]) == {"position", "velocity"}
    assert d["b_a_compared"] == 0 and "no adaptation topic" in d["adaptation"]["note"]
    assert (tmp_path / "out" / "metadata.yaml").is_file()
    again = run("replay", bag, "--out", tmp_path / "out")
    assert again.exit_code == 2 and "--force" in again.stderr
    assert run("replay", bag, "--out", tmp_path / "out", "--force").exit_code == 0
    text = run("replay", bag, "--node-set", "limits.max_speed=0.01")
    assert text.exit_code == 0 and "max |Δv|" in text.stdout


def test_cli_refuses_to_write_over_or_into_the_input_bag(node_bag):
    bag, _ = node_bag
    for target in (bag, bag.parent, bag / "sub"):
        res = run("replay", bag, "--out", target, "--force")
        assert res.exit_code == 2 and "input bag" in res.stderr, res.stderr
    assert (bag / "metadata.yaml").is_file()


def _bag(path, streams, custom=None):
    return write_streams(path, streams, custom_data=custom or {})


def _wrench(topic, n=3):
    s = TopicSeries.build(WRENCH_STAMPED, np.arange(n) * 10**7, "world", force=np.ones((n, 3)))
    return Stream.of_series(topic, s)


def _pose(topic, n=3):
    s = TopicSeries.build(POSE_STAMPED, np.arange(n) * 10**7, "world", position=np.zeros((n, 3)))
    return Stream.of_series(topic, s)


def _odometry(topic, n=3):
    s = TopicSeries.build(
        ODOMETRY, np.arange(n) * 10**7, "odom", "base_link", position=np.tile([0, 0, 1.5], (n, 1))
    )
    return Stream.of_series(topic, s)


@pytest.mark.parametrize(
    "case, needle",
    [
        ("missing", "no bag at"),
        ("not_a_bag", "not a ROS 2 bag"),
        ("garbage_mcap", "cannot open"),
        ("no_odometry", "nav_msgs/msg/Odometry"),
        ("ambiguous", "could be the wrench"),
        ("no_scenario", "--scenario FILE"),
        ("bad_node_set", "did you mean limits.max_speed"),
        ("measured_alone", "--topics handle_velocity=NAME"),
        ("velocity_topic_alone", "only with estimator.method = 'measured'"),
        ("measured_topic_missing", "no handle velocity topic '/vicon/v'"),
        ("velocity_topic_name", "must be an absolute ROS 2 name"),
        ("sim_clock_no_scenario", "--sim-clock needs a bag of aeroguide's simulator"),
        ("sim_clock_off_grid", "2 wrench stamp(s) are not on the simulator's grid"),
    ],
)
def test_cli_bad_input_exits_2_without_traceback(case, needle, tmp_path, node_bag):
    bag = tmp_path / "b"
    args = []
    if case == "missing":
        pass
    elif case == "not_a_bag":
        bag.mkdir()
    elif case == "garbage_mcap":
        bag = tmp_path / "x.mcap"
        bag.write_bytes(b"not an mcap file")
    elif case == "no_odometry":
        _bag(bag, [_wrench("/w"), _pose("/p")])
    elif case == "ambiguous":
        _bag(bag, [_wrench("/w1"), _wrench("/w2"), _pose("/p")])
    elif case == "no_scenario":
        _bag(bag, [_wrench("/w"), _pose("/p"), _odometry("/o")])
    elif case == "sim_clock_no_scenario":
        _bag(bag, [_wrench("/w"), _pose("/p"), _odometry("/o")])
        args = ["--scenario", tmp_path / "none.toml", "--sim-clock"]
        args[1].write_text("")
    elif case == "sim_clock_off_grid":  # 10 and 20 ms are no k · 3 ms (0 is)
        dt3 = Scenario().with_updates({"sim.dt": 0.003}).model_dump_json()
        _bag(bag, [_wrench("/w"), _pose("/p"), _odometry("/o")], {"aeroguide.scenario": dt3})
        args = ["--sim-clock"]
    else:
        bag = node_bag[0]
        measured = ["--node-set", "estimator.method=measured"]
        args = {
            "bad_node_set": ["--node-set", "limits.max_sped=1"],
            "measured_alone": measured,
            "velocity_topic_alone": ["--handle-velocity-topic", "/vicon/v"],
            "measured_topic_missing": [*measured, "--topics", "handle_velocity=/vicon/v"],
            "velocity_topic_name": [*measured, "--handle-velocity-topic", "vicon v"],
        }[case]
    res = run("replay", bag, *args)
    assert res.exit_code == 2, (res.stdout, res.stderr)
    assert needle in res.stderr, res.stderr
    assert "Traceback" not in res.stderr


def test_scenario_file_stands_in_for_a_foreign_bag(tmp_path):
    bag = tmp_path / "foreign"
    n = 50
    _bag(bag, [_wrench("/ft", n), _pose("/vicon", n), _odometry("/odo", n)])
    scen = tmp_path / "s.toml"
    scen.write_text('[controller]\nlaw = "gamma"\n')
    with pytest.raises(BagError, match=r"aeroguide\.scenario"):
        replay_bag(bag)
    r = replay_bag(bag, scenario=Scenario())
    assert r.setpoint_max_abs_diff is None and r.steps == 393  # 800 Hz over 0.49 s
    res = run("replay", bag, "--scenario", scen, "--json")
    assert res.exit_code == 0, res.stderr
    d = json.loads(res.stdout)
    assert d["topics"]["wrench"]["topic"] == "/ft" and d["setpoints_compared"] == 0


@pytest.mark.parametrize("law", ["gamma", "gamma_h"])
def test_simulate_realistic_bag_replays_to_the_same_setpoints(law, tmp_path):
    bag = tmp_path / "run"
    law_set = ["--set", f"controller.law={law}", "--set", "robot.b_a=60"]
    res = run("simulate", "--realistic", "--set", "sim.duration=10", *law_set, "--bag", bag)
    assert res.exit_code == 0, res.stderr
    out = run("replay", bag, "--json")
    assert out.exit_code == 0, out.stderr
    d = json.loads(out.stdout)
    assert d["setpoints_compared"] >= 999
    assert max(d["setpoint_max_abs_diff"].values()) <= 1e-9
    # Every recorded set-point is compared or accounted for; the start-up IDLE tick is no warning.
    skipped = d["setpoints_skipped"]
    assert d["setpoints_compared"] + sum(skipped.values()) == d["setpoints_recorded"]
    assert skipped["replayed_idle"] == skipped["recorded_not_finite"] == 0 and not d["warnings"]
    assert TopicMap().handle_velocity not in bag_info(bag).topics  # only for "measured"
    assert "handle_velocity" not in d["topics"] and d["messages"]["handle_velocity"]["read"] == 0


@pytest.mark.parametrize("law", ["gamma", "gamma_h"])
def test_measured_velocity_bag_replays_to_the_same_setpoints(law, tmp_path):
    """The realism's ideal v_H (estimator "measured") goes into the bag's handle_velocity
    topic at every control tick, and replay feeds it back: the same set-points."""
    bag = tmp_path / "run"
    sets = ["--set", "realism.estimator.method=measured", "--set", f"controller.law={law}"]
    res = run("simulate", "--realistic", "--set", "sim.duration=3", *sets, "--bag", bag)
    assert res.exit_code == 0, res.stderr
    info = bag_info(bag)
    hv = TopicMap().handle_velocity
    assert info.topics[hv] == TWIST_STAMPED and info.counts[hv] == 301  # 100 Hz ticks
    out = run("replay", bag, "--json")
    assert out.exit_code == 0, out.stderr
    d = json.loads(out.stdout)
    assert d["node_config"]["estimator"]["method"] == "measured"
    assert d["topics"]["handle_velocity"] == {"topic": hv, "chosen": "default name"}
    assert d["messages"]["handle_velocity"]["accepted"] == 301
    assert d["setpoints_compared"] >= 299
    assert max(d["setpoint_max_abs_diff"].values()) <= 1e-9
    # the same through the explicit option, and a node fed another v_H differs
    again = run("replay", bag, "--json", "--handle-velocity-topic", hv)
    assert json.loads(again.stdout)["setpoint_max_abs_diff"] == d["setpoint_max_abs_diff"]
    r = replay_bag(bag, node_set={"estimator.method": "savgol"})  # v_H from the mocap
    assert "handle_velocity" not in r.topics and r.setpoints_compared >= 299
    if law == "gamma_h":  # Γ_H reads v_H: an estimate from noisy positions is another input
        assert r.setpoint_max_abs_diff["velocity"] > 1e-9
