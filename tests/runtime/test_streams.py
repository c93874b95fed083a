"""Message faults: each is dropped and counted, and the output is as if it never came."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aeroguide import Scenario
from aeroguide.runtime import GuidanceNode, NodeConfig, NodeState
from aeroguide.runtime import layout as L

FIELDS = ("p", "v", "a", "u_a", "gamma", "v_h_estimate", "goal")


def assert_same(a, b):
    """Two set-points equal in every field (bitwise) and in state."""
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert (a.t, a.state, a.reasons) == (b.t, b.state, b.reasons)


@pytest.fixture
def twins(make_feeder):
    """Two nodes fed the same clean streams for 0.5 s (guiding)."""
    scenario = Scenario().with_updates({"controller.law": "gamma_h"})
    a, b = make_feeder(scenario), make_feeder(scenario)
    a.run(0.5)
    b.run(0.5)
    return a, b


def step_both(a, b, seconds=0.1):
    """Continue both feeds, checking equal set-points at every tick."""
    for sa, sb in zip(a.run(a.t + seconds), b.run(b.t + seconds), strict=True):
        assert_same(sa, sb)
        assert sa.state is NodeState.GUIDING


def counts(node, stream):
    return node.diagnostics.streams[stream]


@pytest.mark.parametrize(
    ("method", "args"),
    [
        ("on_wrench", ([math.nan, 0.0, 0.0],)),
        ("on_wrench", ([0.0, math.inf, -5.0],)),
        ("on_handle_pose", ([0.0, math.nan, 0.0],)),
        ("on_odometry", ([0.0, 0.0, 1.51], [0.0, -math.inf, 0.0])),
        ("on_handle_velocity", ([math.nan] * 3,)),
    ],
)
def test_nonfinite_values_are_rejected_and_counted(twins, method, args):
    a, b = twins
    stream = method[3:]
    before = counts(a.node, stream).accepted
    assert getattr(a.node, method)(a.t, *args) is False
    st = counts(a.node, stream)
    assert (st.rejected_nonfinite, st.accepted, st.rejected) == (1, before, 1)
    step_both(a, b)


def test_nonfinite_stamp_is_rejected(twins):
    a, b = twins
    assert a.node.on_wrench(math.nan, a.WRENCH) is False
    assert counts(a.node, "wrench").rejected_nonfinite == 1
    step_both(a, b)


def test_message_from_the_past_is_dropped_not_reordered(twins):
    a, b = twins
    t_last = a.t - 1 / a.RATE
    assert a.node.on_wrench(t_last - 0.01, [0.0, 50.0, -5.0]) is False  # older
    assert a.node.on_wrench(t_last, [0.0, 50.0, -5.0]) is False  # same stamp
    assert a.node.on_handle_pose(t_last - 0.2, [3.0, 3.0, 0.0]) is False
    w = counts(a.node, "wrench")
    assert (w.out_of_order, w.duplicate) == (1, 1)
    assert counts(a.node, "handle_pose").out_of_order == 1
    step_both(a, b)


def test_future_stamp_is_rejected_and_does_not_block_the_stream(twins):
    a, b = twins
    assert a.node.on_wrench(a.t + 1e6, [0.0, 50.0, -5.0]) is False  # a wrong clock
    assert counts(a.node, "wrench").rejected_future == 1
    step_both(a, b)  # later messages are still taken


@pytest.mark.parametrize(
    ("method", "args"),
    [
        ("on_wrench", ([0.0, 0.0, -250.0],)),  # ‖force‖ > 200 N
        ("on_handle_pose", ([0.0, 150.0, 0.0],)),  # outside the workspace box
        ("on_odometry", ([0.0, 0.0, 60.0], [0.0, 0.0, 0.0])),
        ("on_odometry", ([0.0, 0.0, 1.51], [12.0, 0.0, 0.0])),  # ‖v_R‖ > 10 m/s
        ("on_handle_velocity", ([0.0, 11.0, 0.0],)),
    ],
)
def test_out_of_range_values_are_rejected(twins, method, args):
    a, b = twins
    assert getattr(a.node, method)(a.t, *args) is False
    assert counts(a.node, method[3:]).rejected_range == 1
    step_both(a, b)


def test_burst_at_one_instant(twins):
    """100 messages at once: with one stamp the first wins and 99 are duplicates; with
    increasing stamps inside one period all are taken and the newest is used."""
    a, b = twins
    t = a.t
    accepted = [a.node.on_wrench(t, a.WRENCH) for _ in range(100)]
    assert accepted == [True] + [False] * 99
    w = counts(a.node, "wrench")
    assert w.duplicate == 99
    stamps = t + np.arange(1, 101) * 1e-6
    assert all(a.node.on_wrench(s, [0.0, 0.0, -4.0 - k / 100]) for k, s in enumerate(stamps))
    assert counts(a.node, "wrench").accepted == w.accepted + 100
    b.node.on_wrench(stamps[-1], [0.0, 0.0, -4.0 - 99 / 100])  # only the newest
    sa, sb = a.node.step(t), b.node.step(t)
    assert_same(sa, sb)
    poses = [a.node.on_handle_pose(t + 2e-4, [0.0, 0.0, 0.0]) for _ in range(100)]
    assert sum(poses) == 1 and counts(a.node, "handle_pose").duplicate == 99
    assert a.node.diagnostics.message_time.total >= 300


def test_every_message_is_counted_once(twins):
    a, _ = twins
    rng = np.random.default_rng(3)
    t0 = a.t
    for _ in range(500):
        t = t0 + rng.uniform(-0.1, 0.1)
        force = rng.choice([math.nan, 0.0, 300.0, -5.0], size=3)
        a.node.on_wrench(t, force)
    w = counts(a.node, "wrench")
    assert w.received == a.k + 500  # one wrench per tick of the feed, plus the 500


def test_stale_handle_pose_with_gamma_h_needs_a_new_estimate(make_feeder):
    """After a gap the Savitzky–Golay window restarts (GAP_RESET, no estimate): Γ_H has no
    v_H and the node stays DEGRADED until two samples give an estimate again."""
    f = make_feeder(Scenario().with_updates({"controller.law": "gamma_h"}))
    f.run(0.5)
    sps = f.run(0.8, pose=False)
    assert sps[-1].state is NodeState.DEGRADED and "stale:handle_pose" in sps[-1].reasons
    sps = f.run(1.2)
    assert f.node.diagnostics.gap_resets == 1
    first = sps[0]
    assert "v_h_unavailable" in first.reasons and np.isnan(first.v_h_estimate).all()
    assert sps[-1].state is NodeState.GUIDING
    assert f.node.diagnostics.estimator_status in ("ok", "warmup")


@pytest.mark.parametrize("source", ["savgol", "finite_difference", "kalman"])
def test_each_estimator_differentiates_a_walk(make_feeder, source):
    """A handle walking at 0.2 m/s along x: each estimator gives 0.2 m/s (exact on ramps, the
    Kalman filter converging), and Γ_H adds B_A v_H (eqn:controllerVelFeedback)."""
    s = Scenario().with_updates({"controller.law": "gamma_h", "robot.b_a": 60.0})
    f = make_feeder(s, NodeConfig(estimator={"method": source}))
    node = f.node
    for k in range(800 * 3):
        t = k / 800
        if k % 8 == 0:
            node.on_handle_pose(t, [0.2 * t, 0.0, 0.0])
            node.on_odometry(t, [0.2 * t, 0.0, 1.51], [0.2, 0.0, 0.0])
        node.on_wrench(t, [0.0, 0.0, -5.0])
        sp = node.step(t)
    np.testing.assert_allclose(sp.v_h_estimate, [0.2, 0.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(sp.u_a - sp.gamma, 60.0 * sp.v_h_estimate, atol=1e-12)


def test_measured_velocity_needs_its_stream(make_feeder):
    f = make_feeder(config=NodeConfig(estimator={"method": "measured"}))
    sp = f.run(0.1)[-1]
    assert sp.state is NodeState.IDLE and sp.reasons == ("waiting:handle_velocity",)
    sp = f.run(0.2, hvel=True)[-1]
    assert sp.state is NodeState.GUIDING
    assert counts(f.node, "handle_velocity").required


def test_bad_shapes_raise_with_the_field_name():
    node = GuidanceNode(Scenario())
    with pytest.raises(ValueError, match="force must have 3"):
        node.on_wrench(0.0, [1.0, 2.0])
    with pytest.raises(ValueError, match="v_r must have 3"):
        node.on_odometry(0.0, [0.0, 0.0, 1.0], np.zeros((3, 3)))


def test_ingest_codes_are_named():
    assert L.INGEST_NAMES[L.OUT_OF_ORDER] == "out_of_order"
    assert len(L.REASON_NAMES) == L.R_SELF_PAUSE + 1
