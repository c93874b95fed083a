"""The self-pause rule (aeroguide.runtime.pause) on a fake clock.

:class:`Clock` plays sensors on their grids (wrench 800 Hz, handle pose and odometry 100 Hz)
and a node stepping at 800 Hz that is *absent* over given pauses: no step inside a pause,
one step at the wake-up, and the messages stamped while it was away (or up to ``drain`` s
after it woke up: the transport's threads were paused too) are delivered only at the end of
that drain — as a loaded machine does it. Every test compares against the same node with
the rule off (``self_pause.enabled = False``, release 0.1) where that shows the test can fail.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroguide import Scenario
from aeroguide.runtime import GuidanceNode, NodeConfig, NodeState

RATE = 800.0
PERIOD = 1.0 / RATE
P_R, P_H, WRENCH = (0.0, 0.0, 1.51), (0.0, 0.0, 0.0), (0.0, 0.0, -5.0)
OFF = NodeConfig().with_updates({"self_pause.enabled": False})


class Clock:
    """Fake clock: sensors on grids, a node with pauses ``[(start, length, drain)]`` [s]."""

    def __init__(self, config: NodeConfig | None = None, pauses=(), wrench_until=math.inf,
                 wrench=WRENCH) -> None:  # fmt: skip
        self.node = GuidanceNode(Scenario(), config)
        self.node.start(0.0)
        self.pauses = [(a, a + n, a + n + d) for a, n, d in pauses]
        self.wrench_until, self.wrench = wrench_until, wrench
        self.setpoints: list = []

    def step_times(self, until: float) -> list[float]:
        grid = [k * PERIOD for k in range(round(until * RATE))]
        out = [t for t in grid if not any(a < t < w for a, w, _ in self.pauses)]
        return sorted(out + [w for _, w, _ in self.pauses if w < until])

    def messages(self, until: float) -> list[tuple[float, float, str]]:
        """(delivery time, stamp, stream), in delivery order."""
        out = []
        for k in range(round(until * RATE)):
            s = k * PERIOD
            late = [e for a, _, e in self.pauses if a < s < e]
            deliver = max(late) if late else s
            if s <= self.wrench_until:
                out.append((deliver, s, "wrench"))
            if k % 8 == 0:
                out += [(deliver, s, "handle_pose"), (deliver, s, "odometry")]
        return sorted(out)

    def run(self, until: float) -> list:
        msgs = self.messages(until)
        i, node = 0, self.node
        for t in self.step_times(until):
            while i < len(msgs) and msgs[i][0] <= t:
                _, s, name = msgs[i]
                if name == "wrench":
                    node.on_wrench(s, self.wrench)
                elif name == "handle_pose":
                    node.on_handle_pose(s, P_H)
                else:
                    node.on_odometry(s, P_R, (0.0, 0.0, 0.0))
                i += 1
            self.setpoints.append(node.step(t))
        return self.setpoints


def states(sps) -> np.ndarray:
    return np.array([sp.state for sp in sps])


def assert_finite(sps) -> None:
    for sp in sps:
        for field in ("p", "v", "a", "u_a", "gamma"):
            assert np.isfinite(getattr(sp, field)).all(), (sp.t, field)


def test_a_43_ms_pause_of_the_node_keeps_it_guiding_and_is_counted():
    t0 = 400 * PERIOD  # 0.5 s: guiding with fresh inputs
    pause = [(t0, 0.043, 0.01)]  # away 43 ms; what was sent meanwhile arrives 10 ms later
    on, off = Clock(pauses=pause), Clock(OFF, pauses=pause)
    sps, ref = on.run(1.0), off.run(1.0)
    assert set(states(sps)) == {NodeState.GUIDING}
    assert_finite(sps)
    bridged = [sp for sp in sps if "self_pause" in sp.reasons]
    # bridged: after the wrench's 50 ms timeout, until the messages in flight arrive
    assert bridged and all(t0 + 0.05 - 1e-9 < sp.t < t0 + 0.053 for sp in bridged)
    d = on.node.diagnostics
    assert (d.self_pauses, d.self_pause_steps, d.long_pauses) == (1, len(bridged), 0)
    assert d.self_pause_max_s == pytest.approx(0.043 - PERIOD)
    assert d.deadline_misses == round(0.043 / PERIOD) - 1
    assert d.streams["wrench"].stale_events == 0
    # release 0.1: the wrench looks older than 50 ms: stale, DEGRADED for the recovery
    degraded = [sp for sp in ref if sp.state is NodeState.DEGRADED]
    assert degraded and "stale:wrench" in degraded[0].reasons
    assert degraded[-1].t - degraded[0].t >= 0.2 - PERIOD  # recovery_time
    od = off.node.diagnostics
    assert (od.self_pauses, od.deadline_misses) == (0, d.deadline_misses)
    assert od.self_pause_max_s == d.self_pause_max_s  # measured either way


def test_a_stale_sensor_while_the_node_is_on_time_degrades_as_before():
    last = 0.5
    on, off = Clock(wrench_until=last), Clock(OFF, wrench_until=last)
    sps, ref = on.run(1.0), off.run(1.0)
    t = np.array([sp.t for sp in sps])
    np.testing.assert_array_equal(states(sps) == NodeState.DEGRADED, t - last > 0.05)
    for a, b in zip(sps, ref, strict=True):  # identical to release 0.1, step by step
        assert (a.state, a.reasons) == (b.state, b.reasons)
        for field in ("p", "v", "a", "u_a", "gamma"):
            np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    assert on.node.diagnostics.self_pauses == 0


def test_a_pause_beyond_the_bound_degrades():
    t0 = 400 * PERIOD
    c = Clock(pauses=[(t0, 0.15, 0.004)])  # max_pause = 0.1 s
    sps = c.run(1.0)
    assert_finite(sps)
    wake = next(sp for sp in sps if sp.t >= t0 + 0.15)
    assert wake.state is NodeState.DEGRADED
    assert {"stale:wrench", "stale:handle_pose", "stale:odometry"} <= set(wake.reasons)
    d = c.node.diagnostics
    assert (d.long_pauses, d.self_pauses, d.self_pause_steps) == (1, 0, 0)
    assert d.self_pause_max_s == pytest.approx(0.15 - PERIOD)
    assert "self_pause" not in {r for sp in sps for r in sp.reasons}


def test_a_sensor_lost_before_the_pause_is_found_by_the_nodes_awake_time():
    """The wrench stops 20 ms before a 43 ms pause: it is stale once its age, less the
    node's own pause, exceeds the 50 ms timeout — the rule delays the detection by the
    pause (≤ max_pause), never more."""
    last, t0, n = 384 * PERIOD, 400 * PERIOD, 0.043
    c = Clock(pauses=[(t0, n, 0.004)], wrench_until=last)
    sps = c.run(1.0)
    t = np.array([sp.t for sp in sps])
    own = np.where(t >= t0 + n, n - PERIOD, 0.0)  # own-pause time after the last wrench
    expected = t - last - own > 0.05
    np.testing.assert_array_equal(states(sps) == NodeState.DEGRADED, expected)
    first = t[np.argmax(expected)]
    assert first - last <= 0.05 + 0.1 + PERIOD  # timeout + max_pause


@pytest.mark.parametrize("case", ["slack", "recovering"])
def test_unsafe_pauses_are_not_bridged(case):
    t0 = 400 * PERIOD
    if case == "slack":  # ‖wrench‖ = 0.5 N < min_tension = 1 N before the pause
        c = Clock(pauses=[(t0, 0.043, 0.01)], wrench=(0.0, 0.0, -0.5))
    else:  # a first (long) pause makes the node DEGRADED; it pauses again while recovering
        c = Clock(pauses=[(0.2, 0.15, 0.01), (t0, 0.043, 0.01)])
    sps = c.run(1.0)
    assert_finite(sps)
    late = [sp for sp in sps if t0 + 0.0501 < sp.t < t0 + 0.053]  # wrench older than 50 ms
    assert late and all(
        sp.state is NodeState.DEGRADED and "stale:wrench" in sp.reasons for sp in late
    )
    assert c.node.diagnostics.self_pauses == 0


def test_reset_forgets_the_pauses():
    c = Clock(pauses=[(0.2, 0.043, 0.01)])
    c.run(0.5)
    assert c.node.diagnostics.self_pauses == 1
    c.node.reset()
    d = c.node.diagnostics
    assert (d.self_pauses, d.self_pause_steps, d.self_pause_max_s, d.long_pauses) == (0, 0, 0, 0)


pauses = st.lists(
    st.tuples(
        st.integers(40, 700).map(lambda k: k * PERIOD),
        st.floats(0.001, 0.2),  # up to twice max_pause
        st.floats(0.0, 0.03),
    ),
    max_size=4,
)


@settings(max_examples=30, deadline=None)
@given(pauses=pauses, wrench_until=st.floats(0.1, 1.2))
def test_the_rule_only_excuses_the_nodes_own_absence(pauses, wrench_until):
    """Any pauses and a wrench that may stop: the set-points stay finite, the rule never
    makes a stream stale that the wall clock finds fresh, a stream older than timeout +
    max_pause is always stale, and the counters agree with the reasons."""
    pauses = sorted(pauses)
    on = Clock(pauses=pauses, wrench_until=wrench_until)
    off = Clock(OFF, pauses=pauses, wrench_until=wrench_until)
    sps, ref = on.run(0.9), off.run(0.9)
    assert_finite(sps)
    last_wrench = max(s for _, s, name in on.messages(0.9) if name == "wrench")
    for a, b in zip(sps, ref, strict=True):
        stale_on = {r for r in a.reasons if r.startswith("stale:")}
        stale_off = {r for r in b.reasons if r.startswith("stale:")}
        assert stale_on <= stale_off
        assert ("self_pause" in a.reasons) == bool(stale_off - stale_on)
        if a.state is not NodeState.IDLE and a.t - last_wrench > 0.05 + 0.1 + 1e-9:
            assert "stale:wrench" in a.reasons
    d = on.node.diagnostics
    assert d.self_pause_steps == sum("self_pause" in sp.reasons for sp in sps)
    assert d.self_pauses <= d.self_pause_steps
    assert d.deadline_misses == off.node.diagnostics.deadline_misses


@pytest.mark.parametrize(
    ("value", "where", "rule"),
    [
        ({"max_pause": 0.0}, "self_pause.max_pause", "greater than 0"),
        ({"max_pause": 2.0}, "self_pause.max_pause", "less than or equal to 1"),
        ({"max_pause": float("nan")}, "self_pause.max_pause", "finite"),
        ({"min_tension": -1.0}, "self_pause.min_tension", "greater than or equal to 0"),
        ({"enabled": "perhaps"}, "self_pause.enabled", "valid boolean"),
        ({"max_lateness": 0.1}, "self_pause.max_lateness", "Extra inputs"),
    ],
)
def test_the_rules_settings_are_validated(value, where, rule):
    from pydantic import ValidationError

    with pytest.raises(ValidationError) as err:
        NodeConfig.model_validate({"self_pause": value})
    assert where in str(err.value) and rule in str(err.value)
    c = NodeConfig().with_updates({"self_pause.max_pause": 0.05, "self_pause.enabled": False})
    assert (c.self_pause.max_pause, c.self_pause.enabled) == (0.05, False)
