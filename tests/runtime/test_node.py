"""GuidanceNode against the simulator it shares its code with, its states and its limits."""

from __future__ import annotations

import numpy as np
import pytest

from aeroguide import Scenario, simulate
from aeroguide.control import guidance
from aeroguide.estimation import SavitzkyGolayVelocity
from aeroguide.runtime import GuidanceNode, NodeConfig, NodeState, Setpoint

# Near the steady walk of Γ_H for b_H = 15 kg/s: v_H = ‖γ_xy‖/b_H = 0.2 m/s, the cable
# holding γ = (3, 0, 5) N (eqn:cableForce_posCtrlHVelSat): tension √34 N, length
# l̄_c + √34/k_c, along (3, 0, 5)/√34 from the handle.
_L = 1.5 + 34**0.5 / 500.0
WALK = Scenario().with_updates(
    {
        "human.b_h": 15.0,
        "controller.k_h": 10.0,
        "initial.v_h": (0.2, 0.0, 0.0),
        "initial.v_r": (0.2, 0.0, 0.0),
        "initial.p_r": (_L * 3 / 34**0.5, 0.0, _L * 5 / 34**0.5),
    }
)
# With a waypoint reached after about 12 s, so that goal switching is exercised.
TOUR = WALK.with_updates(
    {
        "sim.duration": 16.0,
        "reference.waypoints": [(2.0, 0.5, 0.0)],
        "reference.p_h": (3.5, -0.5, 0.0),
        "reference.arrival_radius": 0.5,
    }
)
LAWS = [("gamma", 13.0), ("gamma_h", 60.0)]  # b_A of sec:experimental_validation


def replay(scenario: Scenario, rate_hz: float, config: NodeConfig | None = None):
    """Simulate in "zoh" mode with control period 1/rate_hz (dt half of it), then feed the node
    the simulator's own measurements at every control tick and step it there."""
    cdt = 1.0 / rate_hz
    s = scenario.with_updates({"sim.dt": cdt / 2, "sim.control_dt": cdt, "sim.record_every": 2})
    res = simulate(
        s, allow_unstable=True
    )  # Γ_H at b_A = 60 = 4 b_H: the paper's gain, on the bound
    measured = NodeConfig(estimator={"method": "measured"}, rate_hz=rate_hz)
    cfg = measured if config is None else config
    node = GuidanceNode(s, cfg)
    node.start(0.0)
    out = []
    for k in range(res.t.size):
        t, x = res.t[k], res.x[k]
        assert node.on_odometry(t, x[6:9], x[9:12])
        assert node.on_handle_pose(t, x[0:3])
        assert node.on_handle_velocity(t, x[3:6])
        assert node.on_wrench(t, -res.f_c[k])  # the sensor measures the force on the robot
        out.append(node.step(t))
    return res, node, out


def stack(setpoints, field):
    return np.array([getattr(sp, field) for sp in setpoints])


@pytest.fixture(scope="module", params=LAWS, ids=[law for law, _ in LAWS])
def tour(request):
    law, b_a = request.param
    return replay(TOUR.with_updates({"controller.law": law, "robot.b_a": b_a}), 800.0)


def test_law_outputs_equal_the_simulators(tour):
    res, node, out = tour
    assert all(sp.state is NodeState.GUIDING and sp.reasons == () for sp in out)
    # The same compiled guidance_law on the same inputs: equal to the last bit here.
    # (Inlined in another function LLVM may fuse multiply-adds differently; 1e-12 N allows it.)
    np.testing.assert_allclose(stack(out, "u_a"), res.u_a, rtol=0, atol=1e-12)
    np.testing.assert_allclose(stack(out, "gamma"), res.gamma, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(stack(out, "goal_index"), res.goal_index)
    assert res.goal_index[-1] == 1  # the waypoint was reached: advance_goal exercised
    np.testing.assert_array_equal(stack(out, "goal"), TOUR.reference.goals[res.goal_index])
    d = node.diagnostics
    assert (d.u_a_limited, d.speed_limited, d.accel_limited, d.deadline_misses) == (0, 0, 0, 0)
    assert d.streams["wrench"].accepted == res.t.size


def test_admittance_reference_tracks_the_simulated_robot(tour):
    """The node integrates eqn:admittance with the measured force held over each period; the
    simulated robot feels the continuous force. Per period the velocity differs by
    ∫(f_c(t) − f_c(t_k)) dt / M_A ≈ ½ ḟ_c h² / M_A, which sums like a half-period delay of the
    force: an O(h) difference, damped by B_A/M_A. Bound at h = 1.25 ms: 0.3 mm, 0.5 mm/s."""
    res, _, out = tour
    assert np.abs(stack(out, "p") - res.p_r).max() < 3e-4
    assert np.abs(stack(out, "v") - res.v_r).max() < 5e-4
    # the set-point acceleration is eqn:admittance at the sample (force and u_A at t_k)
    M_A, B_A = TOUR.robot.M_A[0, 0], {"gamma": 13.0, "gamma_h": 60.0}[res.scenario.controller.law]
    a = (-B_A * stack(out, "v") - res.f_c + res.u_a) / M_A
    np.testing.assert_allclose(stack(out, "a"), a, rtol=0, atol=1e-12)


def test_reference_difference_is_first_order_in_the_period():
    s = WALK.with_updates({"sim.duration": 4.0, "reference.p_h": (1.5, 0.3, 0.0)})
    errors = []
    for rate in (400.0, 800.0):
        res, _, out = replay(s, rate)
        errors.append(np.abs(stack(out, "p") - res.p_r).max())
    assert 1.8 < errors[0] / errors[1] < 2.2


def test_savgol_estimate_converges_to_the_walking_speed():
    """Savitzky–Golay (11 samples, order 2) on the handle positions at 100 Hz (every 8th
    tick of 800 Hz), as in sec:experimental_validation; with and without 0.5 mm
    motion-capture noise."""
    s = WALK.with_updates(
        {"controller.law": "gamma_h", "robot.b_a": 60.0, "sim.duration": 8.0}
    ).with_updates({"sim.dt": 6.25e-4, "sim.control_dt": 1.25e-3, "sim.record_every": 2})
    res = simulate(s, allow_unstable=True)  # b_A = 60 = 4 b_H, the paper's gain at 0.2 m/s
    rng = np.random.default_rng(7)
    sigma = 5e-4
    for noise in (0.0, sigma):
        node = GuidanceNode(s, NodeConfig(estimator={"window": 11, "order": 2}))
        node.start(0.0)
        est, true = [], []
        for k in range(res.t.size):
            t, x = res.t[k], res.x[k]
            node.on_odometry(t, x[6:9], x[9:12])
            node.on_wrench(t, -res.f_c[k])
            if k % 8 == 0:
                node.on_handle_pose(t, x[0:3] + noise * rng.standard_normal(3))
                sp = node.step(t)
                est.append(sp.v_h_estimate)
                true.append(x[3:6])
            else:
                node.step(t)
        est, true = np.array(est)[20:], np.array(true)[20:]  # after the 11-sample window
        speed = np.hypot(*res.v_h[-1, :2])
        assert abs(speed - 0.2) < 0.01  # walking at ‖γ_xy‖/b_H
        assert np.all(est[:, 2] == 0.0)  # planar: the human stays on the ground
        if noise == 0.0:  # order 2 fits the smooth walk: error far below the speed
            assert np.abs(est - true).max() < 1e-4
        else:
            # white position noise σ passes with the differentiator's noise gain ‖c‖ [1/s]
            gain = SavitzkyGolayVelocity(11, 2, 0.01).noise_gain
            rms = np.sqrt(np.mean((est - true)[:, :2] ** 2))
            assert 0.7 * sigma * gain < rms < 1.3 * sigma * gain
            # the mean over the last 3 s: the walking speed, to 4 std of a mean of ~300/11
            # independent windows
            tol = 4 * sigma * gain / np.sqrt(300 / 11)
            assert np.mean(est[-300:, 0]) == pytest.approx(np.mean(true[-300:, 0]), abs=tol)


def test_law_position_reference_reads_the_admittance_reference(make_feeder):
    f = make_feeder(config=NodeConfig(law_position="reference"))
    f.values["p_r"] = (0.5, 0.0, 1.51)  # odometry away from the reference
    sps = f.run(0.5)
    sp = sps[-1]
    x = np.zeros(12)
    x[6:9] = sps[-1].p
    _, u_a = guidance(x, Scenario().reference.p_h, Scenario())
    np.testing.assert_allclose(sp.u_a, u_a, atol=1e-12)


def test_state_machine_idle_guiding_degraded_guiding_stopped(make_feeder):
    f = make_feeder(start=False)
    sp = f.run(0.05, wrench=False)[-1]
    assert sp.state is NodeState.IDLE and "not_started" in sp.reasons
    np.testing.assert_array_equal(sp.p, f.P_R)  # idle: hold the odometry position
    f.node.start(f.t)
    sp = f.run(0.1, wrench=False)[-1]
    assert sp.state is NodeState.IDLE and sp.reasons == ("waiting:wrench",)
    sps = f.run(1.0)
    assert sps[0].state is NodeState.GUIDING
    v_before = sps[-1].v
    assert v_before[0] > 0.1  # the admittance reference moves towards the goal
    # the wrench stream stops at t = 1 s: DEGRADED after its 50 ms timeout
    last_wrench = f.t - 1 / f.RATE
    sps = f.run(1.5, wrench=False)
    t = np.array([sp.t for sp in sps])
    degraded = np.array([sp.state is NodeState.DEGRADED for sp in sps])
    np.testing.assert_array_equal(degraded, t - last_wrench > 0.05)
    first = sps[int(np.argmax(degraded))]
    assert "stale:wrench" in first.reasons and "braking" in first.reasons
    for sp in sps:
        if sp.state is NodeState.DEGRADED:  # safe output: f_z z_W only
            np.testing.assert_array_equal(sp.u_a, [0.0, 0.0, 5.0])
            np.testing.assert_array_equal(sp.gamma, [0.0, 0.0, 5.0])
    v = np.array([sp.v for sp in sps if sp.state is NodeState.DEGRADED])
    dv = np.linalg.norm(np.diff(v, axis=0), axis=1)
    assert dv.max() <= 5.0 / f.RATE * (1 + 1e-12)  # ramps at most max_accel
    assert np.all(v[-10:] == 0.0) and "holding" in sps[-1].reasons
    p_hold = sps[-1].p
    assert np.all(np.array([sp.p for sp in sps[-10:]]) == p_hold)
    assert f.node.diagnostics.streams["wrench"].stale_events == 1
    # the wrench resumes at t = 1.5 s: GUIDING again after recovery_time = 0.2 s
    sps = f.run(2.0)
    guiding = np.array([sp.state is NodeState.GUIDING for sp in sps])
    t = np.array([sp.t for sp in sps])
    np.testing.assert_array_equal(guiding, ~(t - sps[0].t < 0.2))
    assert "recovering" in sps[0].reasons
    # stop: hold the last set-point position, zero velocity
    p_last = sps[-1].p
    f.node.stop(f.t)
    assert f.node.state is NodeState.STOPPED
    sps = f.run(2.2)
    assert all(sp.state is NodeState.STOPPED and sp.reasons == ("stopped",) for sp in sps)
    np.testing.assert_array_equal(stack(sps, "p"), np.tile(p_last, (len(sps), 1)))
    assert np.all(stack(sps, "v") == 0.0) and np.all(stack(sps, "a") == 0.0)
    path = [(tr.previous.name, tr.state.name) for tr in f.node.transitions]
    assert path == [
        ("IDLE", "GUIDING"),
        ("GUIDING", "DEGRADED"),
        ("DEGRADED", "GUIDING"),
        ("GUIDING", "STOPPED"),
    ]
    # restart after stop: guiding again at once, reference re-initialised from odometry
    f.node.start(f.t)
    sp = f.run(f.t + 1.5 / f.RATE)[0]
    assert sp.state is NodeState.GUIDING
    np.testing.assert_array_equal(sp.p, f.P_R)


def test_output_limits_act_and_are_reported(make_feeder):
    cfg = NodeConfig().with_updates(
        {"limits.max_force": 4.0, "limits.max_speed": 0.05, "limits.max_accel": 0.1}
    )
    f = make_feeder(config=cfg)
    sps = f.run(1.0)
    u = stack(sps, "u_a")
    np.testing.assert_allclose(np.linalg.norm(u, axis=1), 4.0)  # ‖(3, 0, 5)‖ > 4 N: scaled
    np.testing.assert_allclose(u[-1] / 4.0, np.array([3.0, 0.0, 5.0]) / 34**0.5)
    assert all("limit:u_a" in sp.reasons for sp in sps)
    assert np.linalg.norm(stack(sps, "a"), axis=1).max() <= 0.1 + 1e-12
    speed = np.linalg.norm(stack(sps, "v"), axis=1)
    dv = np.diff(speed)
    assert dv.max() <= 0.1 / f.RATE * (1 + 1e-9)
    assert speed.max() == pytest.approx(0.05) and "limit:speed" in sps[-1].reasons
    d = f.node.diagnostics
    assert d.u_a_limited == len(sps) and d.accel_limited > 0 and d.speed_limited > 0


def test_deadline_misses_and_clock_errors_are_counted(make_feeder):
    f = make_feeder()
    f.run(0.1)
    t = f.t - 1 / f.RATE  # the last step
    f.feed()
    sp = f.node.step(t + 4 / f.RATE)  # 3 set-points skipped
    assert "deadline_miss" in sp.reasons
    sp = f.node.step(t)  # earlier than the previous step: the clock stays monotone
    assert "clock_backwards" in sp.reasons and sp.t == pytest.approx(t + 4 / f.RATE)
    d = f.node.diagnostics
    assert (d.deadline_misses, d.clock_errors) == (3, 1)
    with pytest.raises(ValueError, match="finite"):
        f.node.step(float("nan"))


def test_latency_is_measured_from_the_newest_arrival(make_feeder):
    f = make_feeder()
    f.run(0.1)
    node = f.node
    node.on_wrench(f.t, f.WRENCH, now=100.0)
    node.on_wrench(f.t + 1e-4, f.WRENCH, now=100.0002)
    node.step(f.t + 1e-4, now=100.0005)
    assert node.diagnostics.latency.last == pytest.approx(3e-4, abs=1e-12)
    n = node.diagnostics.latency.total
    node.step(f.t + 2e-4, now=100.001)  # no new message: no latency sample
    assert node.diagnostics.latency.total == n


def test_reset_forgets_everything(make_feeder):
    f = make_feeder()
    f.run(0.2)
    f.node.on_wrench(0.0, (np.nan, 0.0, 0.0))
    f.node.reset()
    d = f.node.diagnostics
    assert d.state is NodeState.IDLE and d.steps == 0 and np.isnan(d.t)
    assert all(s.received == 0 for s in d.streams.values())
    sp = f.node.step(1.0)
    assert sp.reasons[0] == "not_started" and not sp.valid  # no odometry yet: no position


def test_setpoint_is_frozen():
    node = GuidanceNode(Scenario())
    sp = node.step(0.0)
    assert isinstance(sp, Setpoint)
    with pytest.raises(AttributeError):
        sp.t = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        sp.p[0] = 1.0


def test_gamma_h_waits_in_idle_for_the_first_estimate(make_feeder):
    """Γ_H reads v_H: the node leaves IDLE at the second handle pose (the first estimate of the
    Savitzky–Golay filter, a backward difference), not DEGRADED before it."""
    f = make_feeder(Scenario().with_updates({"controller.law": "gamma_h"}))
    sps = f.run(0.02)
    first = [sp.state for sp in sps].index(NodeState.GUIDING)
    assert first == f.EVERY  # the handle pose arrives every 8th tick
    assert all(sp.reasons == ("v_h_unavailable",) for sp in sps[:first])
    assert all(sp.state is NodeState.IDLE for sp in sps[:first])
