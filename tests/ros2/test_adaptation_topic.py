"""The adaptation of b_A on its ROS 2 topic (issue #11 item 6): written by realistic bags and
``aeroguide node``, read back by ``replay`` (compared with the replayed node) and
``evaluate`` (summarised); bags without it still work and say so."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from aeroguide import Scenario
from aeroguide.cli import app

pytest.importorskip("rosbags")

from aeroguide.ros2 import messages as M
from aeroguide.ros2.adaptation_topic import (
    STATUS_NAME,
    adaptation_message,
    parse_status,
    read_adaptation,
    summary,
)
from aeroguide.ros2.bag import Bag, BagError, Stream, write_streams
from aeroguide.ros2.topics import DIAGNOSTIC_ARRAY, TopicMap
from aeroguide.runtime import GuidanceNode
from aeroguide.runtime.adaptation_state import COUNTERS, FLAGS, N_FIELDS, NAMES

ADAPTIVE = ["controller.law=gamma_h", "sim.duration=10"]


def run(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def sets(*items):
    return [a for item in items for a in ("--set", item)]


finite = st.floats(allow_nan=False, allow_infinity=False, width=64)


def row_strategy():
    parts = []
    for name in NAMES:
        if name in FLAGS:
            parts.append(st.sampled_from([0.0, 1.0]))
        elif name in COUNTERS:
            parts.append(st.integers(0, 2**40).map(float))
        else:
            parts.append(finite)
    return st.tuples(*parts).map(list)


@settings(max_examples=50, deadline=None)
@given(row=row_strategy(), stamp=st.integers(0, 2**62))
def test_report_round_trips_bit_for_bit_and_dds_writes_the_same_bytes(row, stamp):
    msg = adaptation_message(stamp, "kalman", "guiding", row)
    back = M.deserialize(M.serialize(msg), DIAGNOSTIC_ARRAY)
    method, state, values = parse_status(back.status[0])
    assert (method, state) == ("kalman", "guiding")
    assert np.array_equal(np.array(values), np.array(row))  # exact: repr round trip
    assert M.time_ns(back.header.stamp) == stamp
    assert back.status[0].level == (0 if row[NAMES.index("trusted")] == 1.0 else 1)
    pytest.importorskip("cyclonedds")
    from aeroguide.ros2.adaptation_topic import adaptation_sample

    sample = adaptation_sample(stamp, "kalman", "guiding", row)
    assert sample.serialize(use_version_2=False) == M.serialize(msg)  # the bytes of ROS 2


def test_a_damaged_report_is_a_bag_error_naming_the_key(tmp_path):
    good = adaptation_message(0, "rls", "guiding", [1.0] * N_FIELDS)
    bad = adaptation_message(1, "rls", "guiding", [1.0] * N_FIELDS)
    bad.status[0].values[4].value = "forty"  # b_a
    other = M.diagnostic_array(2, "", 0, "battery", "ok", "", [("volts", "12")])
    topic = TopicMap().adaptation
    msgs = [good, other, bad]
    write_streams(tmp_path / "b", [Stream.of_messages(topic, DIAGNOSTIC_ARRAY, [0, 1, 2], msgs)])
    with Bag(tmp_path / "b") as bag, pytest.raises(BagError, match=r"message 2: b_a = 'forty'"):
        read_adaptation(bag, topic)
    write_streams(
        tmp_path / "c", [Stream.of_messages(topic, DIAGNOSTIC_ARRAY, [0, 2], [good, other])]
    )
    with Bag(tmp_path / "c") as bag:  # another status on the topic is not ours: skipped
        s = read_adaptation(bag, topic)
    assert len(s) == 1 and s["b_a"].tolist() == [1.0]


def test_a_topic_of_another_type_under_the_name_is_refused_with_a_hint(tmp_path):
    from aeroguide.ros2.series import TopicSeries
    from aeroguide.ros2.topics import POSE_STAMPED, WRENCH_STAMPED

    n, tm = 5, TopicMap()
    stamps = np.arange(n) * 10**7
    w = TopicSeries.build(WRENCH_STAMPED, stamps, "world", force=np.ones((n, 3)))
    p = TopicSeries.build(POSE_STAMPED, stamps, "world", position=np.zeros((n, 3)))
    streams = [Stream.of_series(tm.wrench, w), Stream.of_series(tm.handle_pose, p)]
    write_streams(tmp_path / "b", [*streams, Stream.of_series(tm.adaptation, w)])
    res = run("evaluate", tmp_path / "b", "--gamma-max", "3", "--json")
    assert res.exit_code == 2 and "--topics adaptation=NAME" in res.stderr, res.stderr
    res = run("evaluate", tmp_path / "b", "--gamma-max", "3", "--json",
              "--topics", "adaptation=/elsewhere")  # fmt: skip
    assert res.exit_code == 0, res.stderr
    assert json.loads(res.stdout)["adaptation"]["available"] is False


def test_summary_counts_time_in_fallback_while_guiding():
    from aeroguide.ros2.adaptation_topic import AdaptationSeries

    ns = np.arange(5, dtype=np.int64) * 10_000_000  # 10 ms apart
    values = np.zeros((5, N_FIELDS))
    values[:, NAMES.index("trusted")] = [0, 0, 1, 1, 0]
    values[:, NAMES.index("tank")] = [1.0, 0.5, 0.75, 2.0, 2.0]
    values[:, NAMES.index("b_a")] = [13.0, 13.0, 20.0, 30.0, 30.0]
    states = ("idle", "guiding", "guiding", "guiding", "guiding")
    s = summary(AdaptationSeries("/a", ns, ns, ("rls",), states, values))
    assert s["guiding_s"] == pytest.approx(0.03)  # the last report counts for nothing
    assert s["fallback_s"] == pytest.approx(0.01)  # guiding and not trusted: report 1 only
    assert (s["tank_min"], s["b_a_min"], s["b_a_max"]) == (0.5, 13.0, 30.0)
    assert s["final"]["trusted"] is False and s["final"]["b_a"] == 30.0


@pytest.fixture(scope="module", params=["rls", "kalman"])
def adaptive_bag(request, tmp_path_factory):
    """``simulate --realistic`` with the adaptation, 10 s, as a bag (Kalman at 200 Hz)."""
    method = request.param
    extra = ["sim.dt=0.00125", "sim.control_dt=0.005"] if method == "kalman" else []
    bag = tmp_path_factory.mktemp(method) / "run"
    items = [*ADAPTIVE, f"controller.adaptation={method}", *extra]
    res = run("simulate", "--realistic", *sets(*items), "--bag", bag, "--json")
    assert res.exit_code == 0, res.stderr
    return method, bag


def test_replay_gives_the_recorded_b_a_and_set_points(adaptive_bag, tmp_path):
    method, bag = adaptive_bag
    res = run("replay", bag, "--json")
    assert res.exit_code == 0, res.stderr
    d = json.loads(res.stdout)
    n = 2001 if method == "kalman" else 1001  # every control tick over 10 s
    idle = d["setpoints_skipped"]["before_first_setpoint"]  # before the first odometry
    assert d["setpoints_compared"] == n - idle and idle <= 2 and d["b_a_compared"] == n
    assert max(d["setpoint_max_abs_diff"].values()) <= 1e-9
    assert d["b_a_max_abs_diff"] <= 1e-9 and d["b_h_estimate_max_abs_diff"] <= 1e-9
    ad = d["adaptation"]
    assert ad["recorded"] == n and ad["not_replayed"] == 0 and ad["recorded_method"] == [method]
    assert max(ad["max_abs_diff"].values()) <= 1e-9
    # the discrete state agrees at every step: trust, gate, counters
    assert all(ad["mismatched"][k] == 0 for k in (*FLAGS, *COUNTERS))
    text = run("replay", bag)
    assert text.exit_code == 0 and "max |Δb_A|" in text.stdout
    # on the simulator's clock k · dt (not rounded through nanoseconds): bit for bit
    exact = json.loads(run("replay", bag, "--json", "--sim-clock").stdout)
    assert exact["b_a_compared"] == n and exact["b_a_max_abs_diff"] == 0.0
    assert exact["setpoint_max_abs_diff"] == {"position": 0.0, "velocity": 0.0}
    assert not any(exact["adaptation"]["mismatched"].values())
    # --out: the replayed node's reports, at the recorded stamps
    assert run("replay", bag, "--out", tmp_path / "out").exit_code == 0
    with Bag(bag) as a, Bag(tmp_path / "out") as b:
        rec = read_adaptation(a, TopicMap().adaptation)
        out = read_adaptation(b, TopicMap().adaptation)
    assert len(out) == len(rec) and np.array_equal(out.stamp_ns, rec.stamp_ns)
    assert np.allclose(out.values, rec.values, rtol=0, atol=1e-9)


def test_evaluate_summarises_the_adaptation_as_the_simulator_ran_it(adaptive_bag, tmp_path):
    method, bag = adaptive_bag
    res = run("evaluate", bag, "--json")
    assert res.exit_code == 0, res.stderr
    a = json.loads(res.stdout)["adaptation"]
    assert a["available"] and a["method"] == method and a["topic"] == TopicMap().adaptation
    # the last report is the node's state after its last step, as the replayed node has it
    rep = json.loads(run("replay", bag, "--json").stdout)["diagnostics"]["adaptation"]
    for k in ("b_h_estimate", "b_a", "tank", "updates", "resets", "guarded_steps"):
        assert a["final"][k] == pytest.approx(rep[k], rel=1e-12, abs=1e-12), k
    assert a["tank_min"] >= Scenario().adaptive.tank_floor  # the guard's floor held
    assert 0.0 < a["fallback_s"] < a["guiding_s"] <= 10.0  # settles, then adapts
    assert a["b_a_min"] <= a["final"]["b_a"] <= a["b_a_max"]
    text = run("evaluate", bag)
    assert text.exit_code == 0 and f"adaptation ({method}" in text.stdout


def test_bags_without_the_topic_say_so(tmp_path):
    bag = tmp_path / "plain"
    res = run("simulate", "--realistic", *sets("controller.law=gamma_h", "sim.duration=1"),
              "--bag", bag)  # fmt: skip
    assert res.exit_code == 0, res.stderr
    with Bag(bag) as b:
        assert TopicMap().adaptation not in b.info.topics  # adaptation none: no topic
    d = json.loads(run("replay", bag, "--json").stdout)
    assert d["b_a_compared"] == 0 and d["b_a_max_abs_diff"] is None
    assert "no adaptation topic" in d["adaptation"]["note"]
    e = json.loads(run("evaluate", bag, "--json").stdout)["adaptation"]
    assert e["available"] is False and "no adaptation topic" in e["note"]
    # the replay of an adaptive node on it compares nothing and says why
    d = json.loads(run("replay", bag, "--json", *sets("controller.adaptation=rls")).stdout)
    assert d["b_a_compared"] == 0 and "no adaptation topic" in d["adaptation"]["note"]


def test_node_publishes_the_report_at_every_tick_over_dds():
    """``run_node`` (``aeroguide node``) with the adaptation: one report per tick on the
    adaptation topic, whose last one is the node's own state (exact, through text)."""
    pytest.importorskip("cyclonedds")
    import threading
    import time

    from aeroguide.ros2 import dds_types as D
    from aeroguide.ros2.dds import DdsBus, free_domain_id, loopback_config
    from aeroguide.ros2.node_loop import run_node
    from aeroguide.runtime import NodeConfig

    scenario = Scenario().with_updates(
        {"controller.law": "gamma_h", "controller.adaptation": "rls", "robot.b_a": 60.0}
    )
    tm = TopicMap()
    d = free_domain_id()
    p_r = scenario.initial_state()[6:9]
    with DdsBus(d, loopback_config(d)) as bus:
        w = {r: bus.role_writer(tm, r) for r in ("wrench", "handle_pose", "robot_odometry")}
        reader = bus.role_reader(tm, "adaptation")
        done, got = threading.Event(), []

        def feed():
            while not done.is_set():
                ns = time.time_ns()
                w["wrench"].write(D.wrench_stamped(ns, "world", (-2.0, 0.0, -15.0)))
                w["handle_pose"].write(D.pose_stamped(ns, "world", (0.0, 0.0, 0.0)))
                w["robot_odometry"].write(D.odometry(ns, "odom", "base_link", p_r, (0, 0, 0)))
                got.extend(reader.take())
                time.sleep(0.005)

        feeder = threading.Thread(target=feed, daemon=True)
        feeder.start()
        try:
            rep = run_node(scenario, bus, tm, NodeConfig(rate_hz=100.0), duration=0.5)
            time.sleep(0.1)
        finally:
            done.set()
            feeder.join()
        got.extend(reader.take())
    assert rep.published["adaptation"] == rep.ticks > 0
    assert len(got) == rep.ticks  # reliable: every report arrived
    statuses = [m.status[0] for m in got]
    assert {s.name for s in statuses} == {STATUS_NAME}
    method, state, last = parse_status(statuses[-1])
    assert method == "rls" and state in {"idle", "guiding"}
    final = rep.diagnostics["adaptation"]  # after the last report only stop() and a step
    assert last[NAMES.index("b_a")] == final["b_a"]
    assert last[NAMES.index("b_h_estimate")] == final["b_h_estimate"]
    assert math.isfinite(last[NAMES.index("tank")])


def test_node_adaptation_values_are_the_diagnostics():
    s = Scenario().with_updates({"controller.law": "gamma_h", "controller.adaptation": "kalman"})
    node = GuidanceNode(s)
    node.start(0.0)
    node.on_odometry(0.0, [0, 0, 1.5], [0, 0, 0])
    node.on_handle_pose(0.0, [0, 0, 0])
    node.on_wrench(0.0, [0, 0, -5.0])
    sp = node.step(0.0)
    v = dict(zip(NAMES, node.adaptation_values().tolist(), strict=True))
    a = node.diagnostics.adaptation
    assert v["b_a"] == a.b_a == sp.b_a == node.adaptation.b_a
    assert (v["trusted"] == 1.0) is a.trusted and (v["gate_open"] == 1.0) is a.gate_open
    assert GuidanceNode(Scenario()).adaptation is None
