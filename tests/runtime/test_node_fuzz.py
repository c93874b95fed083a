"""Fuzzing the runtime's message inputs (docs/fuzzing.md).

Random sequences of ``on_wrench`` / ``on_handle_pose`` / ``on_odometry`` /
``on_handle_velocity`` / ``step`` calls on a :class:`GuidanceNode`: plausible messages at the
paper's rates mixed with arbitrary floats, NaN, inf, huge values, non-monotonic and
non-finite times and wrong shapes. Properties:

- every input is accepted, or counted as rejected in the diagnostics (the counters of a
  stream add up to the calls it got), or raises a ``ValueError`` naming the argument (wrong
  shape or type, a non-finite step time); nothing else;
- nothing non-finite leaks into a set-point: a valid set-point has finite position,
  velocity, acceleration, u_A and γ, and every set-point's u_A and γ are finite.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import event, example, given
from hypothesis import strategies as st

from aeroguide import Scenario
from aeroguide.runtime import GuidanceNode, NodeConfig

STREAM_OF = {
    "wrench": "wrench",
    "pose": "handle_pose",
    "odom": "odometry",
    "vel": "handle_velocity",
}
NOMINAL = {
    "wrench": (0.0, 0.0, -5.0),
    "pose": (0.0, 0.0, 0.0),
    "odom": (0.0, 0.0, 1.51),
    "vel": (0.0, 0.0, 0.0),
}

wild = st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from(
    [1e308, -1e308, 1e300, 5e-324, 10**400, -(10**400)]
)
plausible = st.floats(-3.0, 3.0)


@st.composite
def vectors(draw, nominal):
    kind = draw(st.integers(0, 9))
    if kind <= 5:  # nominal plus noise
        return [c + draw(plausible) * 0.1 for c in nominal]
    if kind <= 7:  # one component wild
        v = list(nominal)
        v[draw(st.integers(0, 2))] = draw(wild)
        return v
    if kind == 8:  # wild everywhere
        return draw(st.lists(wild, min_size=3, max_size=3))
    return draw(  # wrong shapes and types
        st.lists(plausible, max_size=2)
        | st.lists(plausible, min_size=4, max_size=5)
        | st.sampled_from(
            [None, "abc", 3.0, [[1.0, 2.0, 3.0]], np.zeros((3, 1)), [1j, 0, 0], ["x", 0, 0]]
        )
    )


@st.composite
def operations(draw):
    """(kind, t, *vectors) calls, tick by tick at 800 Hz as a transport makes them: a wrench
    most ticks, pose and odometry about every 8th, a step each tick; with clock jitter,
    jumps back and forward, and junk stamps and values."""
    ops, t = [], 0.0
    junk_step = st.floats(-1.0, 1.0) | st.sampled_from([0.0, 0.3, math.nan, math.inf, 1e308])
    junk_stamp = st.sampled_from([math.nan, -math.inf, 1e300, -1.0, 0.5])
    for _ in range(draw(st.integers(1, 120))):
        t_next = t + (0.00125 if draw(st.integers(0, 9)) else draw(junk_step))
        t = t_next if math.isfinite(t_next) else t

        def stamp(t=t, t_next=t_next):
            k = draw(st.integers(0, 19))
            return t if k > 1 else t_next if k == 1 else t + draw(junk_stamp)

        for kind, weight in (("wrench", 9), ("pose", 2), ("odom", 2), ("vel", 1)):
            if draw(st.integers(0, 9)) < weight:
                more = [draw(vectors((0, 0, 0)))] if kind == "odom" else []
                ops.append((kind, stamp(), draw(vectors(NOMINAL[kind])), *more))
        ops.append(("step", stamp()))
    return ops


@pytest.fixture(scope="module", params=["gamma", "gamma_h"])
def node(request):
    scenario = Scenario().with_updates({"controller.law": request.param})
    return GuidanceNode(scenario, NodeConfig())


def _setpoint_is_clean(sp) -> None:
    assert np.isfinite(sp.u_a).all() and np.isfinite(sp.gamma).all(), sp
    if sp.valid:
        for name in ("p", "v", "a", "u_a", "gamma"):
            assert np.isfinite(getattr(sp, name)).all(), (name, sp)


def run(node: GuidanceNode, ops) -> dict[str, int]:
    """Apply ``ops``; return the calls each stream got that did not raise."""
    node.reset()
    node.start(0.0)
    calls = dict.fromkeys(STREAM_OF.values(), 0)
    methods = {
        "wrench": node.on_wrench,
        "pose": node.on_handle_pose,
        "odom": node.on_odometry,
        "vel": node.on_handle_velocity,
    }
    for kind, t, *args in ops:
        if kind == "step":
            try:
                sp = node.step(t)
            except ValueError as exc:
                assert not abs(t) < 1e12 and str(exc).startswith("step: t")
                continue
            _setpoint_is_clean(sp)
            continue
        try:
            accepted = methods[kind](t, *args)
        except ValueError as exc:
            assert "must" in str(exc)
            continue
        assert isinstance(accepted, bool)
        calls[STREAM_OF[kind]] += 1
    return calls


@given(ops=operations())
@example(ops=[("wrench", 0.0, [10**400, 0.0, 0.0])])
@example(ops=[("odom", 0.0, [0, 0, 1.5], [0, 0, 0]), ("step", 1e300)])
@example(ops=[("step", 0.0), ("step", 1e308), ("step", 1e308)])
def test_node_counts_or_refuses_every_input(node, ops):
    calls = run(node, ops)
    d = node.diagnostics
    event(f"final state {d.state.name}")
    for name, n in calls.items():
        s = d.streams[name]
        counted = (
            s.accepted
            + s.rejected_nonfinite
            + s.rejected_range
            + s.rejected_future
            + s.out_of_order
            + s.duplicate
        )
        assert counted == n, (name, s, n)


def test_a_plausible_feed_guides(node):
    """The generator reaches GUIDING: the clean feed of 100 ticks guides (not vacuous)."""
    ops = []
    for k in range(100):
        t = k / 800
        ops += [("wrench", t, NOMINAL["wrench"])]
        if k % 8 == 0:
            ops += [("odom", t, NOMINAL["odom"], (0, 0, 0)), ("pose", t, NOMINAL["pose"])]
        ops += [("step", t)]
    run(node, ops)
    assert node.state.name == "GUIDING"


def test_regression_huge_integer_component_is_a_value_error(node):
    """Found by fuzzing: float(10**400) raised OverflowError out of on_wrench."""
    node.reset()
    with pytest.raises(ValueError, match="force must have 3 real components"):
        node.on_wrench(0.0, [10**400, 0, 0])
    with pytest.raises(ValueError, match="t must be a real number"):
        node.on_wrench(10**400, [0, 0, 0])


def test_regression_step_time_too_large_to_resolve_the_period(node):
    """Found by fuzzing: step(1e308) after step(0) made the deadline-miss count inf, and
    reading the diagnostics raised OverflowError."""
    node.reset()
    node.step(0.0)
    with pytest.raises(ValueError, match=r"too large to resolve the 0\.00125 s period"):
        node.step(1e308)
    assert node.diagnostics.deadline_misses == 0


def _guiding(node) -> float:
    node.reset()
    node.start(0.0)
    for k in range(400):
        t = k / 800
        node.on_wrench(t, NOMINAL["wrench"])
        if k % 8 == 0:
            node.on_odometry(t, NOMINAL["odom"], (0, 0, 0))
            node.on_handle_pose(t, NOMINAL["pose"])
        sp = node.step(t)
    assert sp.state.name == "GUIDING"
    return t


def test_a_long_gap_does_not_move_the_reference_under_stale_inputs(node):
    t = _guiding(node)
    before = node.step(t + 0.00125)
    after = node.step(t + 10.0)
    cfg = node.config
    reach = cfg.limits.max_speed * max(cfg.timeouts.wrench, cfg.timeouts.odometry) + (
        cfg.limits.max_speed**2 / (2 * cfg.limits.max_accel)  # braking distance
    )
    assert np.linalg.norm(after.p - before.p) <= reach
