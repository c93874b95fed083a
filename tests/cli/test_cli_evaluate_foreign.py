"""``aeroguide evaluate`` on a bag from another lab: one ``WrenchStamped`` topic
``/drone/cable_wrench`` and one ``PoseStamped`` topic ``/human/handle_pose``, nothing else.

The bag is written here with rosbags itself (not aeroguide's writer), from the sensor samples
of a realistic simulation of the package (800 Hz force with noise, bias and latency, 100 Hz
motion capture). With no options, ``evaluate`` picks the topics by type, says so, and
computes every metric that needs no desired force; the expected values are computed from the
same arrays with :mod:`aeroguide.analysis.metrics`.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from cli_checks import assert_bad_input
from typer.testing import CliRunner

pytest.importorskip("rosbags")

from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from aeroguide import Scenario
from aeroguide.analysis.metrics import steady_metrics, stop_and_go_cycles
from aeroguide.cli import app
from aeroguide.realism import Realism, Subject
from aeroguide.sim.realistic import simulate_realistic

TS = get_typestore(Stores.ROS2_JAZZY)
T = TS.types
EPOCH = 1_734_000_000 * 10**9  # a wall-clock start [ns]
DURATION = 6.0
WRENCH, POSE = "/drone/cable_wrench", "/human/handle_pose"
WRENCH_T, POSE_T = "geometry_msgs/msg/WrenchStamped", "geometry_msgs/msg/PoseStamped"


def run(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.fixture(scope="module")
def samples():
    s = Scenario().with_updates(
        {"sim.duration": DURATION, "sim.dt": 0.00125, "sim.control_dt": 0.01}
    )
    return simulate_realistic(s, Subject.passive(30.0), Realism(), keep_samples=True).samples


def _header(t_s: float, frame: str):
    ns = EPOCH + round(t_s * 1e9)
    return T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9),
        frame_id=frame,
    )


def _vec(cls: str, v) -> object:
    return T[cls](x=float(v[0]), y=float(v[1]), z=float(v[2]))


def _wrench(t_s, f):
    return T[WRENCH_T](
        header=_header(t_s, "world"),
        wrench=T["geometry_msgs/msg/Wrench"](
            force=_vec("geometry_msgs/msg/Vector3", f),
            torque=_vec("geometry_msgs/msg/Vector3", (0, 0, 0)),
        ),
    )


def _pose(t_s, p):
    return T[POSE_T](
        header=_header(t_s, "world"),
        pose=T["geometry_msgs/msg/Pose"](
            position=_vec("geometry_msgs/msg/Point", p),
            orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        ),
    )


def _vector3(t_s, f):
    return T["geometry_msgs/msg/Vector3Stamped"](
        header=_header(t_s, "world"), vector=_vec("geometry_msgs/msg/Vector3", f)
    )


def foreign_bag(path, sm, *, extra_wrench=False, wrench_type=WRENCH_T, wrench_topic=WRENCH):
    """The other lab's bag: messages logged at arrival (stamp + the sensor's latency)."""
    make = _wrench if wrench_type == WRENCH_T else _vector3
    streams = [
        (wrench_topic, wrench_type, sm.t_force, sm.force, make, sm.force_latency),
        (POSE, POSE_T, sm.t_handle, sm.handle, _pose, sm.handle_latency),
    ]
    if extra_wrench:  # e.g. a second sensor: same type, so the wrench is ambiguous
        streams.append(("/drone/motor_wrench", WRENCH_T, sm.t_handle, sm.handle, _wrench, 0.0))
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        for topic, msgtype, t, values, build, latency in streams:
            conn = w.add_connection(topic, msgtype, typestore=TS)
            for ti, v in zip(t, values, strict=True):
                raw = TS.serialize_cdr(build(ti, v), msgtype)
                w.write(conn, EPOCH + round((ti + latency) * 1e9), raw)
    return path


@pytest.fixture(scope="module")
def bag(samples, tmp_path_factory):
    return foreign_bag(tmp_path_factory.mktemp("foreign") / "lab_bag", samples)


def expected(sm, gamma=(0.0, 0.0)) -> dict[str, float]:
    """The metrics over the default window (the last half of the common span, [3, 6] s) from
    the same arrays: force metrics over the 800 Hz wrench samples (slack: tension ≤ 0.1 N,
    evaluate's default threshold), speed over the 100 Hz poses by central differences."""
    w = DURATION / 2
    f_c = -sm.force  # the sensor measures the force on the robot
    tension = np.linalg.norm(f_c, axis=1) - 0.1  # ≤ 0 exactly when the tension is ≤ 0.1 N
    g = np.tile([*gamma, 0.0], (f_c.shape[0], 1))
    zeros = np.zeros((sm.t_force.size, 3))
    force = steady_metrics(sm.t_force, zeros, f_c, g, tension, window=w)
    v = np.gradient(sm.handle[:, :2], sm.t_handle, axis=0, edge_order=2)
    ones = np.ones(sm.t_handle.size)
    zeros = np.zeros((sm.t_handle.size, 3))
    speed = steady_metrics(sm.t_handle, v, zeros, zeros, ones, window=w)
    sel = sm.t_handle >= w - 1e-9
    return {
        "human_speed_mean": speed["human_speed_mean"],
        "human_speed_std": speed["human_speed_std"],
        "cable_force_planar_mean": force["cable_force_planar_mean"],
        "force_error_mean": force["force_error_mean"],
        "force_error_std": force["force_error_std"],
        "slack_fraction": force["slack_fraction"],
        "stop_and_go_cycles": stop_and_go_cycles(sm.t_handle[sel], np.hypot(v[sel, 0], v[sel, 1])),
    }


def test_evaluate_with_no_options_picks_the_topics_by_type(bag, samples):
    res = run("evaluate", bag, "--json")
    assert res.exit_code == 0, res.stderr
    out = json.loads(res.stdout)
    assert out["topics"]["wrench"] == {
        "topic": WRENCH,
        "chosen": "by type: the only WrenchStamped topic",
    }
    assert out["topics"]["handle_pose"]["topic"] == POSE
    assert out["topics"]["guidance_force"]["topic"] is None
    assert out["window_s"] == [3.0, 6.0]
    assert out["n_samples"] == {"force": 2401, "speed": 301}  # 800 Hz and 100 Hz over 3 s
    ref = expected(samples)
    for k in ("human_speed_mean", "human_speed_std", "cable_force_planar_mean",
              "slack_fraction", "stop_and_go_cycles"):  # fmt: skip
        assert out["metrics"][k] == pytest.approx(ref[k], rel=1e-12, abs=1e-15), k
    # no desired force: no force error, and why
    assert "force_error_mean" not in out["metrics"] and "force_error_std" not in out["metrics"]
    assert "no desired force" in out["unavailable"]["force_error_mean"]
    assert out["sources"]["desired_force"].startswith("none")
    # realistic content: the subject walks and feels a pull
    assert out["metrics"]["human_speed_mean"] > 0.02
    assert out["metrics"]["cable_force_planar_mean"] > 0.5


def test_evaluate_text_says_which_topics_it_took(bag):
    res = run("evaluate", bag)
    assert res.exit_code == 0, res.stderr
    text = " ".join(res.stdout.split())  # as wrapped at 80 columns
    assert f"topic wrench: {WRENCH} (by type: the only WrenchStamped topic)" in text
    assert f"topic handle_pose: {POSE} (by type" in text
    assert "force_error_mean — not computed: needs the desired force γ" in text
    assert "give --gamma-max N with --direction X,Y" in text


def test_force_error_with_a_known_or_assumed_desired_force(bag, samples):
    res = run("evaluate", bag, "--gamma-max", "3", "--direction", "1,0", "--json")
    assert res.exit_code == 0, res.stderr
    out = json.loads(res.stdout)
    ref = expected(samples, gamma=(3.0, 0.0))
    for k in ("force_error_mean", "force_error_std"):
        assert out["metrics"][k] == pytest.approx(ref[k], rel=1e-12), k
    assert out["unavailable"] == {}
    # --gamma-max alone: γ along the felt force, the norm error |γ_max − ‖f_c,xy‖|, labelled
    res = run("evaluate", bag, "--gamma-max", "3", "--json")
    out = json.loads(res.stdout)
    sel = samples.t_force >= 3.0 - 1e-9
    norm = np.abs(3.0 - np.hypot(*samples.force[sel, :2].T))
    assert out["metrics"]["force_error_mean"] == pytest.approx(norm.mean(), rel=1e-12)
    assert "felt force's own direction" in out["sources"]["desired_force"]
    assert out["metrics"]["force_error_mean"] <= ref["force_error_mean"]  # a lower bound


def test_two_wrench_topics_are_ambiguous_and_listed(samples, tmp_path):
    bag = foreign_bag(tmp_path / "two", samples, extra_wrench=True)
    res = run("evaluate", bag, "--json")
    assert_bad_input(
        res,
        f"2 {WRENCH_T} topics could be the wrench: /drone/cable_wrench, /drone/motor_wrench",
        "choose one with --topics wrench=NAME",
    )
    res = run("evaluate", bag, "--topics", f"wrench={WRENCH}", "--json")
    assert res.exit_code == 0, res.stderr
    out = json.loads(res.stdout)
    assert out["topics"]["wrench"] == {"topic": WRENCH, "chosen": "given"}
    ref = expected(samples)
    assert out["metrics"]["cable_force_planar_mean"] == pytest.approx(
        ref["cable_force_planar_mean"], rel=1e-12
    )


def test_a_force_topic_of_a_wrong_type_is_explained(samples, tmp_path):
    vec = foreign_bag(tmp_path / "vec", samples, wrench_type="geometry_msgs/msg/Vector3Stamped")
    assert_bad_input(
        run("evaluate", vec),
        f"no {WRENCH_T} topic for the wrench",
        "/drone/cable_wrench (geometry_msgs/msg/Vector3Stamped",
    )
    named = foreign_bag(
        tmp_path / "named",
        samples,
        wrench_type="geometry_msgs/msg/Vector3Stamped",
        wrench_topic="/aeroguide/force_sensor/wrench",
    )
    assert_bad_input(
        run("evaluate", named),
        "wrench topic '/aeroguide/force_sensor/wrench' has type "
        "'geometry_msgs/msg/Vector3Stamped', expected 'geometry_msgs/msg/WrenchStamped'",
    )
