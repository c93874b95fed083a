"""One controller: the realistic simulator runs the guidance node's compiled functions, so a
:class:`GuidanceNode` fed the simulator's own sensor samples (the "contract between controller
and replay": a sample stamped at its sampling time, ingested when it becomes available,
messages before the step of the same time, in the order wrench, handle pose, odometry, handle
velocity) returns the simulator's set-points bit for bit, for both laws and every estimator."""

import heapq

import numpy as np
import pytest

from aeroguide import Scenario
from aeroguide.estimation import FiniteDifference, GaitEKF, Kalman, Measured, SavitzkyGolay
from aeroguide.realism import Realism, Subject
from aeroguide.runtime import GuidanceNode, NodeState
from aeroguide.sim.realistic import simulate_realistic

BASE = Scenario().with_updates(
    {"sim.duration": 3.0, "sim.dt": 0.00125, "sim.control_dt": 0.01, "robot.b_a": 40.0,
     "reference.p_h": (60.0, 0.0, 0.0)}
)  # fmt: skip
WALKER = Subject(m_h=70.0, b_h=15.0, v_target=0.2, gait_ratio=0.3, step_frequency=0.7)
ESTIMATORS = {
    "savgol": SavitzkyGolay(window=9, order=2),
    "fd": FiniteDifference(tau=0.03),
    "kalman": Kalman(q=0.1),
    "gait_ekf": GaitEKF(f_min=0.5, f_max=1.5, f_init=0.8),  # the walker's 0.7 Hz in the band
    "ideal": Measured(),
}


def replay(res):
    """Feed ``res.samples`` to a fresh GuidanceNode following the contract; its set-points."""
    sm = res.samples
    node = GuidanceNode(res.scenario, res.node_config)
    node.start(0.0)
    pose = np.hstack([sm.pose_position, sm.pose_velocity])
    sources = [
        (0, sm.t_force, sm.force_latency, sm.force, node.on_wrench),
        (1, sm.t_handle, sm.handle_latency, sm.handle, node.on_handle_pose),
        (2, sm.t_pose, sm.pose_latency, pose, lambda t, v: node.on_odometry(t, v[:3], v[3:])),
        (3, sm.t_handle_velocity, 0.0, sm.handle_velocity, node.on_handle_velocity),
    ]
    # (availability [ns] as a bag's log time, kind: 0 message / 1 step, stream order, stamp,
    # value, handler); integer nanoseconds: t + latency in floats may land after the tick
    ns = lambda t: round(t * 1e9)  # noqa: E731
    events = [(ns(t) + ns(lat), 0, k, t, v, f) for k, ts, lat, vals, f in sources
              for t, v in zip(ts, vals, strict=True)]  # fmt: skip
    events += [(ns(t), 1, 0, t, None, None) for t in sm.t_control]
    heapq.heapify(events)
    out = []
    while events:
        _, kind, _, t, v, f = heapq.heappop(events)
        if kind == 0:
            f(t, v)
        else:
            out.append(node.step(t))
    return out


@pytest.mark.parametrize("law", ["gamma", "gamma_h"])
@pytest.mark.parametrize("method", sorted(ESTIMATORS))
def test_guidance_node_fed_the_samples_gives_the_simulators_setpoints(law, method):
    s = BASE.with_updates({"controller.law": law})
    res = simulate_realistic(s, WALKER, Realism(estimator=ESTIMATORS[method]), keep_samples=True)
    sm = res.samples
    sps = replay(res)
    assert len(sps) == sm.t_control.size == 301
    got = {
        "p": np.array([sp.p for sp in sps]),
        "v": np.array([sp.v for sp in sps]),
        "a": np.array([sp.a for sp in sps]),
        "u_a": np.array([sp.u_a for sp in sps]),
        "gamma": np.array([sp.gamma for sp in sps]),
        "v_h": np.array([sp.v_h_estimate for sp in sps]),
    }
    want = {"p": sm.p_ref, "v": sm.v_ref, "a": sm.a_ref, "u_a": sm.u_a, "gamma": sm.gamma,
            "v_h": sm.v_h_est}  # fmt: skip
    for k, w in want.items():
        np.testing.assert_array_equal(got[k], w, err_msg=k)  # bit for bit (NaN == NaN)
    np.testing.assert_array_equal([sp.state for sp in sps], sm.node_state)
    np.testing.assert_array_equal([sp.goal_index for sp in sps], sm.goal_index)
    # the comparison means something: the node guided, on noisy samples, from the first tick
    # at which every stream had delivered (10 ms latency of the handle and pose sensors) and,
    # for Γ_H, the estimator had a v_H (a difference needs two handle samples)
    first = int(np.argmax(sm.node_state == NodeState.GUIDING))
    assert (sm.node_state[first:] == NodeState.GUIDING).all()
    assert first == (2 if law == "gamma_h" and method != "ideal" else 1)
    assert np.isnan(sm.p_ref[0]).all() and np.ptp(sm.p_ref[first:, 0]) > 0.1
    # Γ_H adds B_A v_H (eqn:controllerVelFeedback) to γ; Γ feeds γ itself
    assert (np.abs(sm.u_a[1:, 0] - sm.gamma[1:, 0]).max() > 0.1) == (law == "gamma_h")
    assert res.node == dict.fromkeys(res.node, 0)  # no limit acted, nothing rejected


def test_result_keeps_the_scenario_passed_in():
    """``scenario`` is the caller's; the subject's mass and damping are in
    ``simulated_scenario`` (what the loop simulated) and ``subject``."""
    res = simulate_realistic(BASE.with_updates({"sim.duration": 0.1}), WALKER)
    assert res.scenario is not None and res.scenario == BASE.with_updates({"sim.duration": 0.1})
    assert res.scenario.human.b_h != WALKER.b_h
    assert res.simulated_scenario.human.B_H[0, 0] == res.subject.b_h == WALKER.b_h
    assert res.simulated_scenario.human.m_h == WALKER.m_h
    assert res.simulated_scenario.robot.b_a == res.scenario.robot.b_a


@pytest.mark.parametrize("adaptation", ["rls", "kalman"])
@pytest.mark.parametrize("method", ["savgol", "ideal"])
def test_adaptation_gives_the_same_b_a_and_setpoints_in_node_and_simulator(adaptation, method):
    """controller.adaptation runs inside the compiled node: the replayed node's b_A (the
    admittance's and Γ_H's) and set-points are the simulator's bit for bit, while b_A moves."""
    s = BASE.with_updates({"controller.law": "gamma_h", "controller.adaptation": adaptation,
                           "initial.v_h": (0.15, 0.0, 0.0), "adaptive.settle": 0.5,
                           "human.b_h_steps": [[1.5, 25.0]]})  # fmt: skip
    res = simulate_realistic(s, WALKER, Realism(estimator=ESTIMATORS[method]), keep_samples=True)
    sm = res.samples
    sps = replay(res)
    for name, want in (("p", sm.p_ref), ("v", sm.v_ref), ("u_a", sm.u_a), ("gamma", sm.gamma)):
        np.testing.assert_array_equal([getattr(sp, name) for sp in sps], want, err_msg=name)
    b_a = np.array([sp.b_a for sp in sps])
    ticks = res.estimates["b_a"][:: s.sim.substeps]  # recorded after each tick's step
    np.testing.assert_array_equal(b_a, ticks)
    assert np.ptp(b_a) > 5.0  # the adaptation acted
