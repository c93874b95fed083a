"""A gap between two steps (aeroguide.runtime.step, step 3) on a fake clock.

The node guides at 800 Hz with every stream stamped at each step, then its next step comes
``gap`` s later with no new message. The held motion (admittance under the held force and
u_A) is valid only until the first required stream goes stale (stamp + timeout + the
self-pause rule's excuse); the rest of the gap is braking. The expected reference is built
from the previous set-point with :func:`~aeroguide.runtime.admittance.advance_reference`, one
piece per regime; the whole gap under the held motion (release 0.1) is the contrast that
shows each test can fail.
"""

from __future__ import annotations

import numpy as np
import pytest

from aeroguide import Scenario
from aeroguide.model.system import pack_plant
from aeroguide.runtime import GuidanceNode, NodeConfig, NodeState
from aeroguide.runtime.admittance import advance_reference

PERIOD = 1.0 / 800.0
P_H, P_R, WRENCH = (0.0, 0.0, 0.0), (0.0, 0.0, 1.51), (0.0, 0.0, -5.0)
F_C = tuple(-w for w in WRENCH)  # force on the human, held by the node
OFF = NodeConfig().with_updates({"self_pause.enabled": False})
THETA = pack_plant(Scenario())


def guiding(config: NodeConfig, wrench_lag: int = 0):
    """A node guiding for 0.5 s; the wrench's last stamp ``wrench_lag`` periods before the
    last step. Returns the node and its last set-point."""
    node = GuidanceNode(Scenario(), config)
    node.start(0.0)
    for k in range(400):
        t = k * PERIOD
        if k < 400 - wrench_lag:
            node.on_wrench(t, WRENCH)
        node.on_odometry(t, P_R, (0.0, 0.0, 0.0))
        node.on_handle_pose(t, P_H)
        sp = node.step(t)
    assert sp.state is NodeState.GUIDING and np.linalg.norm(sp.v) > 0.1  # the reference moves
    return node, sp


def held_then_braking(sp, h_held: float, h: float, limits) -> np.ndarray:
    """[p_ref, v_ref] after ``h_held`` s of the held admittance, then braking to ``h``."""
    state = np.concatenate([sp.p, sp.v])
    big = (limits.max_accel, limits.max_speed)
    advance_reference(state, F_C, tuple(sp.u_a), THETA, h_held, PERIOD, *big)
    advance_reference(state, F_C, tuple(sp.u_a), THETA, h - h_held, PERIOD, *big, True)
    return state


@pytest.mark.parametrize("gap", [0.049, 0.051])
def test_the_held_motion_lasts_until_the_wrench_timeout(gap):
    """Rule off (wall-clock ages): a gap just shorter than the wrench's 50 ms timeout is
    integrated under the held motion as any interval; just longer, only the first 50 ms are,
    then the reference brakes (max_accel) and the node is DEGRADED."""
    node, sp = guiding(OFF)
    t = sp.t + gap
    after = node.step(t)
    timeout, limits, h = OFF.timeouts.wrench, OFF.limits, t - sp.t
    expected = held_then_braking(sp, min(h, (sp.t + timeout) - sp.t), h, limits)
    np.testing.assert_allclose(np.concatenate([after.p, after.v]), expected, rtol=0, atol=1e-12)
    whole = held_then_braking(sp, h, h, limits)  # release 0.1
    if gap < timeout:
        assert after.state is NodeState.GUIDING
        np.testing.assert_array_equal(np.concatenate([after.p, after.v]), whole)
    else:
        assert after.state is NodeState.DEGRADED and "stale:wrench" in after.reasons
        assert np.linalg.norm(expected[3:]) < np.linalg.norm(whole[3:])  # it braked
        assert np.linalg.norm(after.v - sp.v) <= limits.max_accel * gap + 1e-12


def test_a_long_gap_reaches_at_most_the_timeouts_motion_and_the_braking_distance():
    """10 s without a step: 50 ms of held motion, then braking to rest and holding."""
    node, sp = guiding(NodeConfig())
    after = node.step(sp.t + 10.0)
    limits = node.config.limits
    expected = held_then_braking(sp, (sp.t + 0.05) - sp.t, 10.0, limits)
    np.testing.assert_allclose(np.concatenate([after.p, after.v]), expected, rtol=0, atol=1e-12)
    assert np.array_equal(after.v, np.zeros(3)) and after.state is NodeState.DEGRADED
    reach = limits.max_speed * 0.05 + limits.max_speed**2 / (2 * limits.max_accel)
    assert np.linalg.norm(after.p - sp.p) <= reach
    whole = held_then_braking(sp, 10.0, 10.0, limits)  # release 0.1: 10 s of held motion
    assert np.linalg.norm(whole[:3] - sp.p) > reach


def test_a_43_ms_pause_bridged_by_the_rule_changes_nothing():
    """The wrench's last stamp 10 ms before a 43 ms own pause: 53 ms old on the wall clock,
    11 ms in the node's awake time. The rule bridges it: GUIDING, the whole gap under the
    held motion, bit for bit as before; with the rule off the same gap is cut at 50 ms."""
    lag = 8  # periods: 10 ms
    node, sp = guiding(NodeConfig(), wrench_lag=lag)
    t = sp.t + 0.043
    after = node.step(t)
    assert after.state is NodeState.GUIDING and "self_pause" in after.reasons
    whole = held_then_braking(sp, t - sp.t, t - sp.t, node.config.limits)
    np.testing.assert_array_equal(np.concatenate([after.p, after.v]), whole)

    off, sp_off = guiding(OFF, wrench_lag=lag)
    late = off.step(t)
    assert late.state is NodeState.DEGRADED and "stale:wrench" in late.reasons
    stamp = (400 - 1 - lag) * PERIOD
    expected = held_then_braking(sp_off, (stamp + 0.05) - sp_off.t, t - sp_off.t, OFF.limits)
    np.testing.assert_allclose(np.concatenate([late.p, late.v]), expected, rtol=0, atol=1e-12)
    assert not np.allclose(expected, whole, rtol=0, atol=1e-9)
