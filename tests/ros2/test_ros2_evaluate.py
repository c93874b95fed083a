"""evaluate_bag: equals the simulator's metrics on simulated bags, known answers on synthetic
"real robot" bags (rotated sensor, no desired-force topic, stops), and clear errors."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

pytest.importorskip("rosbags")

from pydantic import ValidationError

from aeroguide import Scenario, simulate
from aeroguide.analysis.metrics import METRIC_NAMES, steady_metrics, stop_and_go_cycles
from aeroguide.ros2 import messages as M
from aeroguide.ros2 import series as S
from aeroguide.ros2.bag import BagError, Stream, write_streams
from aeroguide.ros2.evaluate import METRICS, EvalOptions, evaluate_bag
from aeroguide.ros2.record import write_bag
from aeroguide.ros2.topics import ODOMETRY, POSE_STAMPED, TF_MESSAGE, WRENCH_STAMPED, TopicMap

SHORT = {"sim.duration": 2.0, "sim.record_every": 10}  # as the conftest's sim_result
EXACT = {"slack_tension": 0.0}  # simulated slack is exactly zero tension

SCENARIOS = {
    "default": {},
    # robot starts low: the cable is slack for about half of the 2 s window
    "slack_start": {"initial.p_r": (0.0, 0.0, 1.3), "sim.metrics_window": 2.0},
    "gamma_h": {"controller.law": "gamma_h", "robot.b_a": 60.0},
}


@pytest.fixture(scope="module", params=list(SCENARIOS))
def run_and_bag(request, tmp_path_factory):
    res = simulate(Scenario().with_updates({**SHORT, **SCENARIOS[request.param]}))
    return res, write_bag(res, tmp_path_factory.mktemp("eval") / request.param)


def test_sim_bag_equals_metrics_of_the_recorded_samples(run_and_bag):
    """Same samples, same definitions (aeroguide.analysis.metrics.steady_metrics).

    Force, error and slack metrics use the recorded f_c, γ and tension: equal to rounding.
    The speed comes from central differences of the 10 ms handle poses, not from v_H: its
    error is O(h² v''') and stays below 1e-3 relative here.
    """
    r, bag = run_and_bag
    m = evaluate_bag(bag, options=EvalOptions(**EXACT))
    ref = steady_metrics(r.t, r.v_h, r.f_c, r.gamma, r.tension, window=r.window)
    assert tuple(m) == METRICS and m.window == (r.t[-1] - r.window, r.t[-1])
    assert m.n_samples == {"force": 101 if r.window == 1.0 else 201} | {
        "speed": 101 if r.window == 1.0 else 201
    }
    for k in ("cable_force_planar_mean", "force_error_mean", "force_error_std", "slack_fraction"):
        assert m[k] == pytest.approx(ref[k], rel=1e-12, abs=1e-15), k
    for k in ("human_speed_mean", "human_speed_std"):
        assert m[k] == pytest.approx(ref[k], rel=1e-3), k
    sel = r.t >= r.t[-1] - r.window
    speed = np.hypot(r.v_h[sel, 0], r.v_h[sel, 1])
    assert m["stop_and_go_cycles"] == stop_and_go_cycles(r.t[sel], speed)
    # the true velocity on the ground-truth twist topic gives the speed metrics exactly
    gt = evaluate_bag(bag, options=EvalOptions(speed_topic=TopicMap().gt_human_twist, **EXACT))
    for k in ("human_speed_mean", "human_speed_std"):
        assert gt[k] == pytest.approx(ref[k], rel=1e-12), k
    assert gt.sources["speed"] == "twist /aeroguide/ground_truth/human_twist"


def test_sim_bag_close_to_sim_result_metrics(run_and_bag):
    """SimResult.metrics average every 1 ms physics step, the bag has every 10th sample.

    Means of a smooth signal on the two grids differ by well under 1 %; standard deviations
    of a trending signal by up to sqrt((N+1)/(N-1)) ratios, ≈ 0.9 % for N = 101 vs 1001
    samples of a ramp; the slack fraction by the coarser grid's resolution (1/201).
    """
    r, bag = run_and_bag
    m = evaluate_bag(bag, options=EvalOptions(**EXACT))
    for k in METRIC_NAMES:
        assert m[k] == pytest.approx(r.metrics[k], rel=1.5e-2, abs=5e-3), k
    assert json.loads(json.dumps(m.to_dict()))["metrics"] == dict(m)


def test_default_slack_threshold_and_log_stamps(run_and_bag):
    r, bag = run_and_bag
    exact = evaluate_bag(bag, options=EvalOptions(**EXACT))
    default = evaluate_bag(bag)  # slack if tension <= 0.1 N
    sel = r.t >= r.t[-1] - r.window
    assert default["slack_fraction"] == pytest.approx(np.mean(r.tension[sel] <= 0.1))
    assert default["slack_fraction"] >= exact["slack_fraction"]
    log = evaluate_bag(bag, options=EvalOptions(stamps="log", **EXACT))
    assert dict(log) == dict(exact)  # a simulated bag logs at its stamps


def test_window_options_on_a_sim_bag(sim_bag, sim_result):
    r = sim_result
    full = evaluate_bag(sim_bag, window=2.0, options=EvalOptions(**EXACT))
    ref = steady_metrics(r.t, r.v_h, r.f_c, r.gamma, r.tension, window=2.0)
    assert full["force_error_mean"] == pytest.approx(ref["force_error_mean"], rel=1e-12)
    part = evaluate_bag(sim_bag, window=(0.5, 1.0), options=EvalOptions(**EXACT))
    sel = (r.t >= 0.5 - 1e-12) & (r.t <= 1.0 + 1e-12)
    err = np.hypot(*(r.gamma[sel, :2] - r.f_c[sel, :2]).T)
    assert part.n_samples["force"] == 51 and part["force_error_mean"] == pytest.approx(
        err.mean(), rel=1e-12
    )


# ---------------------------------------------------------------- a synthetic "real" bag
MOUNT = np.diag([1.0, -1.0, -1.0])  # sensor upside down: 180° about x, q = (1, 0, 0, 0)
YAW = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # robot yaw 90°
Q_YAW = (0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4))
V_WALK = 0.2
STOPS = [(5.0, 6.0), (12.0, 13.0)]  # two 1 s stops between walking: two cycles
DIP = (9.0, 9.1)  # too short to count as a stop


def walk_speed(t):
    v = np.full_like(t, V_WALK)
    for a, b in [*STOPS, DIP]:
        v[(t >= a) & (t < b)] = 0.0
    return v


def real_bag(
    path,
    *,
    tf_static=True,
    odometry=True,
    guidance=False,
    nan_at=None,
    wrench_frame="rokubi",
    pose_stamps=None,
):
    """20 s: handle pose at 100 Hz, wrench at 200 Hz in a rotated sensor frame.

    The cable's force on the human is f_c = (2, 0, 5) N in the world, except every 10th
    wrench sample, which is at sensor-noise level (0.05 N, slack).
    """
    t_p = np.arange(0, 2001) * 0.01 if pose_stamps is None else pose_stamps
    fine = np.arange(0, 200_001) * 1e-4
    x = np.concatenate([[0.0], np.cumsum(walk_speed(fine[:-1]) * 1e-4)])  # exact integral
    pos = np.column_stack([np.interp(t_p, fine, x), np.zeros_like(t_p), np.full_like(t_p, 1.0)])
    t_w = np.arange(0, 4001) * 0.005
    f_c = np.tile([2.0, 0.0, 5.0], (t_w.size, 1))
    f_c[::10] = [0.03, 0.0, 0.04]
    # sensor reading: the force on the robot (-f_c) in sensor axes, R = YAW · MOUNT
    f_sensor = -f_c @ (YAW @ MOUNT)
    if nan_at is not None:
        f_sensor[nan_at] = np.nan
    streams = [
        Stream.of_series(
            "/vicon/handle",
            S.TopicSeries.build(POSE_STAMPED, M.seconds_to_ns(t_p, 10**18), "world", position=pos),
        ),
        Stream.of_series(
            "/rokubi/wrench",
            S.TopicSeries.build(
                WRENCH_STAMPED, M.seconds_to_ns(t_w, 10**18), wrench_frame, force=f_sensor
            ),
        ),
    ]
    if odometry:
        t_o = np.arange(0, 2001) * 0.01
        streams.append(
            Stream.of_series(
                "/mav/odometry",
                S.TopicSeries.build(
                    ODOMETRY,
                    M.seconds_to_ns(t_o, 10**18),
                    "odom",
                    "base_link",
                    position=np.tile([0.0, 0.0, 2.5], (t_o.size, 1)),
                    orientation=np.tile(Q_YAW, (t_o.size, 1)),
                ),
            )
        )
    if tf_static:
        tf = M.tf_message(
            [
                M.Transform("base_link", "rokubi_mount", (0.0, 0.0, -0.05)),
                M.Transform("rokubi_mount", "rokubi", rotation=(1.0, 0.0, 0.0, 0.0)),
            ]
        )
        streams.append(Stream.of_messages("/tf_static", TF_MESSAGE, [10**18], [tf], True))
    if guidance:
        streams.append(
            Stream.of_series(
                "/ctrl/gamma",
                S.TopicSeries.build(
                    WRENCH_STAMPED,
                    M.seconds_to_ns([3.0, 10.0], 10**18),
                    "world",
                    force=[[3.0, 0.0, 5.0], [0.0, 3.0, 5.0]],
                ),
            )
        )
    return write_streams(path, streams)


REAL = TopicMap(
    wrench="/rokubi/wrench",
    handle_pose="/vicon/handle",
    robot_odometry="/mav/odometry",
    guidance_force="/ctrl/gamma",
)


def expected(window=(0.0, 20.0), gamma=(3.0, 0.0)):
    t_w = np.arange(0, 4001) * 0.005
    sel = (t_w >= window[0] - 1e-9) & (t_w <= window[1] + 1e-9)
    f = np.tile([2.0, 0.0], (t_w.size, 1))
    f[::10] = [0.03, 0.0]
    f = f[sel]
    return {
        "cable_force_planar_mean": np.hypot(*f.T).mean(),
        "force_error_mean": np.hypot(*(np.asarray(gamma) - f).T).mean(),
        "slack_fraction": np.mean(np.arange(t_w.size)[sel] % 10 == 0),
    }


def test_real_bag_rotated_sensor_constant_desired_force_and_stops(tmp_path):
    bag = real_bag(tmp_path / "real")
    m = evaluate_bag(bag, REAL, (0.0, 20.0), EvalOptions(gamma_max=3.0, direction=(2.0, 0.0)))
    ref = expected()
    for k, v in ref.items():
        assert m[k] == pytest.approx(v, rel=1e-12), k
    assert m["stop_and_go_cycles"] == 2  # the 0.1 s dip is no stop
    t_p = np.arange(0, 2001) * 0.01
    # central differences only smear the 6 speed steps over one sample each
    assert m["human_speed_mean"] == pytest.approx(walk_speed(t_p).mean(), abs=1e-3)
    assert m.origin_ns == 10**18 and m.window == (0.0, 20.0)
    assert "tf_static" in m.sources["force"] and "/mav/odometry" in m.sources["force"]
    side = evaluate_bag(bag, REAL, (0.0, 20.0), EvalOptions(gamma_max=3.0, direction=(0, 1)))
    assert side["force_error_mean"] == pytest.approx(
        expected(gamma=(0.0, 3.0))["force_error_mean"], rel=1e-12
    )
    # the norm error: |γ_max − ‖f_c,xy‖|, here equal to the vector error along x
    norm = evaluate_bag(bag, REAL, (0.0, 20.0), EvalOptions(gamma_max=3.0))
    assert norm["force_error_mean"] == pytest.approx(ref["force_error_mean"], rel=1e-12)
    assert norm.sources["desired_force"].startswith("norm error")


def test_real_bag_default_window_is_last_half(tmp_path):
    bag = real_bag(tmp_path / "real")
    m = evaluate_bag(bag, REAL, options=EvalOptions(gamma_max=3.0))
    assert m.window == (10.0, 20.0)
    assert m["cable_force_planar_mean"] == pytest.approx(
        expected((10.0, 20.0))["cable_force_planar_mean"], rel=1e-12
    )
    assert m["stop_and_go_cycles"] == 1  # only the stop at 12–13 s is in the window


def test_real_bag_guidance_topic_is_held(tmp_path):
    bag = real_bag(tmp_path / "real", guidance=True)
    m = evaluate_bag(bag, REAL, (3.0, 20.0))
    t_w = np.arange(0, 4001) * 0.005
    sel = t_w >= 3.0 - 1e-9
    g = np.where((t_w[sel] < 10.0 - 1e-9)[:, None], [3.0, 0.0], [0.0, 3.0])
    f = np.tile([2.0, 0.0], (t_w.size, 1))
    f[::10] = [0.03, 0.0]
    assert m["force_error_mean"] == pytest.approx(np.hypot(*(g - f[sel]).T).mean(), rel=1e-12)
    with pytest.raises(BagError, match=r"guidance force starts at 3 s"):
        evaluate_bag(bag, REAL, (0.0, 20.0))


def test_frames_without_transforms(tmp_path):
    no_tf = real_bag(tmp_path / "no_tf", tf_static=False)
    with pytest.raises(BagError, match=r"cannot express wrench frame 'rokubi'.*'base_link'"):
        evaluate_bag(no_tf, REAL, options=EvalOptions(gamma_max=3.0))
    no_odo = real_bag(tmp_path / "no_odo", tf_static=False, odometry=False)
    with pytest.raises(BagError, match=r"no robot odometry .*wrench_axes='world'"):
        evaluate_bag(no_odo, REAL, options=EvalOptions(gamma_max=3.0))
    # world-aligned sensor axes on request: the raw reading (here rotated) is used as is
    raw = evaluate_bag(no_odo, REAL, (0, 20), EvalOptions(gamma_max=3.0, wrench_axes="world"))
    assert raw["cable_force_planar_mean"] == pytest.approx(
        expected()["cable_force_planar_mean"], rel=1e-12
    )  # |(0, -2)|: same planar norm
    world = real_bag(tmp_path / "world", tf_static=False, odometry=False, wrench_frame="odom")
    assert (
        "world axes"
        in evaluate_bag(world, REAL, options=EvalOptions(gamma_max=3.0)).sources["force"]
    )


def test_savitzky_golay_speed_on_noisy_poses(tmp_path):
    rng = np.random.default_rng(7)
    t = np.arange(0, 1001) * 0.01
    pos = np.column_stack([V_WALK * t, np.zeros_like(t), np.ones_like(t)])
    noisy = pos + rng.normal(scale=1e-3, size=pos.shape)  # 1 mm motion-capture noise
    wrench = S.TopicSeries.build(
        WRENCH_STAMPED, M.seconds_to_ns(t), "world", force=np.tile([-2.0, 0.0, -5.0], (t.size, 1))
    )
    for name, p in (("clean", pos), ("noisy", noisy)):
        write_streams(
            tmp_path / name,
            [
                Stream.of_series(
                    "/vicon/handle",
                    S.TopicSeries.build(POSE_STAMPED, M.seconds_to_ns(t), "world", position=p),
                ),
                Stream.of_series("/rokubi/wrench", wrench),
            ],
        )
    opts = {"gamma_max": 3.0}
    clean = evaluate_bag(tmp_path / "clean", REAL, options=EvalOptions(speed_window=0.2, **opts))
    assert clean["human_speed_mean"] == pytest.approx(V_WALK, rel=1e-9)  # exact on ramps
    cd = evaluate_bag(tmp_path / "noisy", REAL, options=EvalOptions(**opts))
    sg = evaluate_bag(tmp_path / "noisy", REAL, options=EvalOptions(speed_window=0.2, **opts))
    assert abs(sg["human_speed_mean"] - V_WALK) < 2e-3
    assert sg["human_speed_std"] < 0.2 * cd["human_speed_std"]
    assert sg.sources["speed"].startswith("Savitzky–Golay (0.2 s")
    with pytest.raises(BagError, match=r"speed_window = 50.0 s"):
        evaluate_bag(tmp_path / "noisy", REAL, options=EvalOptions(speed_window=50.0, **opts))


# ---------------------------------------------------------------- errors
def test_missing_and_mistyped_topics(sim_bag, tmp_path):
    with pytest.raises(BagError, match=r"no wrench topic '/nope'.*it has:\n.*/aeroguide/"):
        evaluate_bag(sim_bag, TopicMap(wrench="/nope"))
    with pytest.raises(BagError, match=r"no handle pose topic '/vicon/handle'"):
        evaluate_bag(sim_bag, TopicMap(handle_pose="/vicon/handle"))
    pose = TopicMap().handle_pose
    with pytest.raises(
        BagError,
        match=r"wrench topic .* has type 'geometry_msgs/msg/PoseStamp"
        "ed', expected 'geometry_msgs/msg/WrenchStamped'",
    ):
        evaluate_bag(sim_bag, TopicMap(wrench=pose, handle_pose="/aeroguide/x"))
    with pytest.raises(
        BagError,
        match=r"speed \(twist\) topic .* expected 'geometry_msgs/msg"
        "/TwistStamped'",
    ):
        evaluate_bag(sim_bag, options=EvalOptions(speed_topic=pose))
    bag = real_bag(tmp_path / "real")
    with pytest.raises(BagError, match=r"no guidance force topic.*give gamma_max"):
        evaluate_bag(bag, REAL)


def test_bad_windows(sim_bag):
    with pytest.raises(
        BagError,
        match=r"empty window \[100, 101\] s: 0 wrench and 0 speed.*"
        r"\[0, 2\] s",
    ):
        evaluate_bag(sim_bag, window=(100.0, 101.0))
    with pytest.raises(BagError, match=r"window = 5.0 s is longer than the span"):
        evaluate_bag(sim_bag, window=5.0)
    with pytest.raises(BagError, match=r"start < end"):
        evaluate_bag(sim_bag, window=(1.0, 0.5))
    with pytest.raises(BagError, match=r"length > 0"):
        evaluate_bag(sim_bag, window=-1.0)


def test_bad_samples(tmp_path):
    bag = real_bag(tmp_path / "nan", nan_at=3000)  # t = 15 s
    with pytest.raises(BagError, match=r"/rokubi/wrench: 1 samples with non-finite force"):
        evaluate_bag(bag, REAL, options=EvalOptions(gamma_max=3.0))
    assert evaluate_bag(bag, REAL, (0.0, 10.0), EvalOptions(gamma_max=3.0))  # outside: fine
    rep = real_bag(tmp_path / "rep", pose_stamps=np.repeat(np.arange(0, 1001) * 0.02, 2))
    with pytest.raises(BagError, match=r"1001 repeated stamps.*stamps='log'"):
        evaluate_bag(rep, REAL, options=EvalOptions(gamma_max=3.0))
    few = real_bag(tmp_path / "few", pose_stamps=np.array([0.0, 20.0]))
    with pytest.raises(BagError, match=r"2 pose samples; at least 3"):
        evaluate_bag(few, REAL, options=EvalOptions(gamma_max=3.0))


def test_options_are_validated():
    with pytest.raises(ValidationError, match=r"direction needs gamma_max"):
        EvalOptions(direction=(1.0, 0.0))
    with pytest.raises(ValidationError, match=r"non-zero"):
        EvalOptions(gamma_max=3.0, direction=(0.0, 0.0))
    with pytest.raises(ValidationError, match=r"stop_below = 0.1 must be < go_above"):
        EvalOptions(stop_below=0.1)
    with pytest.raises(ValidationError, match=r"slack_tension"):
        EvalOptions(slack_tension=-0.1)
    with pytest.raises(ValidationError, match=r"gamma_max"):
        EvalOptions(gamma_max=0.0)
    with pytest.raises(ValidationError, match=r"Extra inputs"):
        EvalOptions(gammamax=3.0)
