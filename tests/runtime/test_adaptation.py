"""Online estimation of b_H and adaptation of b_A in the compiled node
(:mod:`aeroguide.runtime.adaptation`), fed exact measurements of the paper's human model
(``eqn:humanModel``, ``u_H = 0``): the estimate recovers b_H after each step, b_A follows the
schedule within Theorem 5's bound, the tank never goes below its floor."""

import math

import numpy as np
import pytest
from pydantic import ValidationError

from aeroguide import Scenario
from aeroguide.runtime import GuidanceNode
from aeroguide.runtime.config import NodeConfig

M_H = 75.0
STEPS = ((15.0, 15.0), (30.0, 30.0))  # b_H 40 → 15 → 30 kg/s
BASE = Scenario().with_updates(
    {"controller.law": "gamma_h", "robot.b_a": 60.0, "human.m_h": M_H, "human.b_h": 40.0,
     "reference.p_h": (100.0, 0.0, 0.0)}
)  # fmt: skip
CONFIG = NodeConfig.model_validate({"rate_hz": 100.0, "estimator": {"method": "measured"}})


def b_h_true(t):
    b = 40.0
    for t0, b1 in STEPS:
        b = b1 if t >= t0 else b
    return b


def walk(t):
    """Handle velocity and acceleration of a walk with a slow sway (exact derivatives)."""
    v = np.array([0.08 + 0.02 * math.sin(0.7 * t), 0.01 * math.cos(0.5 * t), 0.0])
    a = np.array([0.014 * math.cos(0.7 * t), -0.005 * math.sin(0.5 * t), 0.0])
    return v, a


def run(method, duration=45.0, **adaptation):
    s = BASE.with_updates({"controller.adaptation": method,
                           **{f"adaptive.{k}": v for k, v in adaptation.items()}})  # fmt: skip
    node = GuidanceNode(s, CONFIG)
    node.start(0.0)
    rows = []
    for k in range(round(duration * 100) + 1):
        t = k * 0.01
        v, a = walk(t)
        f_c = M_H * a + b_h_true(t) * v  # eqn:humanModel with u_H = 0
        node.on_wrench(t, [-f_c[0], -f_c[1], -5.0])
        node.on_handle_pose(t, [0.1 * t, 0.0, 0.0])
        node.on_odometry(t, [0.1 * t + 1.0, 0.0, 1.5], [0.08, 0.0, 0.0])
        node.on_handle_velocity(t, v)
        sp = node.step(t)
        ad = node.diagnostics.adaptation if k % 10 == 0 else None
        if ad is not None:
            rows.append((t, b_h_true(t), ad.b_h_estimate, ad.b_h_sd, sp.b_a, ad.tank, ad.trusted))
    return node, np.array(rows)


def reconverge(rows, t0, t1):
    t, b, est = rows[:, 0], rows[:, 1], rows[:, 2]
    sel = (t >= t0) & (t < t1)
    bad = np.abs(est[sel] - b[sel]) > 0.1 * b[sel]
    assert not bad[-1], "not within 10 % at the end of the segment"
    return t[sel][np.flatnonzero(bad)[-1] + 1] - t0 if bad.any() else 0.0


@pytest.mark.parametrize("method", ["rls", "kalman"])
def test_estimate_reconverges_after_each_step_and_b_a_keeps_theorem_5s_margin(method):
    node, rows = run(method)
    est, b_a, tank, trusted = rows[:, 2], rows[:, 4], rows[:, 5], rows[:, 6]
    times = [reconverge(rows, 0.0, 15.0), reconverge(rows, 15.0, 30.0), reconverge(rows, 30.0, 99)]
    assert max(times) <= 5.0, times
    final = rows[-1]
    assert abs(final[2] - 30.0) < 0.02 * 30.0  # exact data: within 2 % at the end
    # schedule: b_A ≤ ratio · 4 b̂_H (below Theorem 5's 4 b_H once converged) at every
    # trusted step, increases rate-limited (40 kg/s² over 0.1 s), decreases at once
    assert np.all(b_a[trusted == 1] <= 0.8 * 4.0 * est[trusted == 1] + 1e-9)
    assert np.all(np.diff(b_a) <= 40.0 * 0.1 + 1e-9)
    assert abs(final[4] - 0.8 * 4.0 * (final[2] - 2.0 * final[3])) < 1.0
    assert np.all(tank >= 0.2) and np.all(tank <= 2.0)
    ad = node.diagnostics.adaptation
    assert ad.method == method and ad.updates > 4000 and ad.resets == 1


def test_tank_floor_is_never_crossed_and_limits_the_change():
    """A near-empty tank: the guard scales b_A towards the fallback, the energy stays at or
    above the floor at every step."""
    node, rows = run("rls", duration=20.0, tank_initial=0.2001, tank_max=0.21, tank_floor=0.2)
    tank, b_a = rows[:, 5], rows[:, 4]
    assert np.all(tank >= 0.2)
    assert node.diagnostics.adaptation.guarded_steps > 0
    free = run("rls", duration=20.0)[1][:, 4]
    assert np.any(b_a != free)  # the guard changed something


def test_untrusted_estimate_keeps_the_fallback_b_a_and_the_fixed_gains_setpoints():
    """Never trusted (settle longer than the run): b_A stays the fallback, and every set-point
    is bit for bit the one of the fixed gain (adaptation "none")."""
    s_ad = BASE.with_updates({"controller.adaptation": "kalman", "adaptive.settle": 1e6,
                              "adaptive.b_h_range": (20.0, 200.0),
                              "adaptive.fallback_b_a": 60.0})  # fmt: skip
    nodes = [GuidanceNode(s, CONFIG) for s in (BASE, s_ad)]
    for n in nodes:
        n.start(0.0)
    for k in range(500):
        t = k * 0.01
        v, a = walk(t)
        f_c = M_H * a + 40.0 * v
        sps = []
        for n in nodes:
            n.on_wrench(t, [-f_c[0], -f_c[1], -5.0])
            n.on_handle_pose(t, [0.1 * t, 0.0, 0.0])
            n.on_odometry(t, [0.1 * t + 1.0, 0.0, 1.5], [0.08, 0.0, 0.0])
            n.on_handle_velocity(t, v)
            sps.append(n.step(t))
        for name in ("p", "v", "a", "u_a", "gamma"):
            np.testing.assert_array_equal(getattr(sps[0], name), getattr(sps[1], name))
        assert math.isnan(sps[0].b_a) and sps[1].b_a == 60.0  # robot.b_a
    assert nodes[0].diagnostics.adaptation is None
    assert nodes[1].diagnostics.adaptation.updates > 0


def test_re_engagement_after_slack_resets_the_covariance():
    s = BASE.with_updates({"controller.adaptation": "rls"})
    node = GuidanceNode(s, CONFIG)
    node.start(0.0)
    for k in range(1000):
        t = k * 0.01
        v, a = walk(t)
        f_c = M_H * a + 40.0 * v
        if 400 <= k < 600:  # 2 s of slack cable
            f_c = np.zeros(3)
        node.on_wrench(t, [-f_c[0], -f_c[1], -5.0 if not 400 <= k < 600 else 0.0])
        node.on_handle_pose(t, [0.1 * t, 0.0, 0.0])
        node.on_odometry(t, [0.1 * t + 1.0, 0.0, 1.5], [0.08, 0.0, 0.0])
        node.on_handle_velocity(t, v)
        node.step(t)
        if k == 399:
            b_a_taut = node.diagnostics.adaptation.b_a
        if k == 599:  # untrusted 1 s after the slack began: b_A moves to the fallback 32 kg/s
            assert not node.diagnostics.adaptation.trusted
            assert node.diagnostics.adaptation.b_a == pytest.approx(b_a_taut - 40.0, abs=1.0)
    ad = node.diagnostics.adaptation
    assert ad.resets == 2 and ad.trusted and abs(ad.b_h_estimate - 40.0) < 4.0


def test_settings_are_validated():
    with pytest.raises(ValidationError, match=r"needs controller\.law = 'gamma_h'"):
        Scenario().with_updates({"controller.adaptation": "rls"})
    with pytest.raises(ValidationError, match="tank_floor <= tank_initial"):
        BASE.with_updates({"adaptive.tank_floor": 3.0})
    with pytest.raises(ValidationError, match="step times must increase"):
        BASE.with_updates({"human.b_h_steps": [[2.0, 10.0], [1.0, 20.0]]})
    with pytest.raises(ValidationError, match="b_H must increase"):
        NodeConfig.model_validate({"b_a_limits": [[20.0, 100.0, 5.0], [10.0, 100.0, 5.0]]})
    with pytest.raises(ValidationError, match=r"fallback_b_a = 50\.0 must be below"):
        BASE.with_updates({"adaptive.fallback_b_a": 50.0})
    bad = BASE.with_updates({"controller.adaptation": "rls", "robot.b_a": [60.0, 50.0, 60.0]})
    with pytest.raises(ValueError, match="isotropic in the plane"):
        GuidanceNode(bad, CONFIG)
