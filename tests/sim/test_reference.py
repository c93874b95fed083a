"""The solve_ivp reference simulator: closed forms, solver independence, options."""

import numpy as np
import pytest
from scipy.optimize import brentq
from sim_cases import waypoint_tour

from aeroguide import Scenario
from aeroguide.control import guidance
from aeroguide.model import rhs
from aeroguide.sim.reference import closed_loop_rhs, simulate_reference


def _bounce(ts, z0, m, b, k, l_c, f):
    """Height and speed of a robot straight above a standing human (closed form).

    With the human at its goal and the robot on the vertical through it, Γ = f_z z_W and
    eqn:admittance reduces to ``m z'' = f − b z' − t_c(z)`` with the unilateral spring
    eqn:cableForce: a first-order lag while slack (``z ≤ l̄_c``), a damped oscillator about
    ``l̄_c + f/k`` while taut. Pieces are joined at the crossings of ``z = l̄_c``, found by
    root finding on the closed forms. Returns ``z(ts), v(ts)`` and the switch times.
    """

    def slack(t0, z0, v0):
        a, v_inf = b / m, f / b
        return (
            lambda t: z0 + v_inf * (t - t0) + (v0 - v_inf) * (1 - np.exp(-a * (t - t0))) / a,
            lambda t: v_inf + (v0 - v_inf) * np.exp(-a * (t - t0)),
        )

    def taut(t0, z0, v0):
        z_eq, s = l_c + f / k, b / (2 * m)
        wd = np.sqrt(k / m - s * s)
        a0 = z0 - z_eq
        b0 = (v0 + s * a0) / wd

        def z(t):
            tau = t - t0
            return z_eq + np.exp(-s * tau) * (a0 * np.cos(wd * tau) + b0 * np.sin(wd * tau))

        def v(t):
            tau = t - t0
            return np.exp(-s * tau) * (
                (b0 * wd - s * a0) * np.cos(wd * tau) - (a0 * wd + s * b0) * np.sin(wd * tau)
            )

        return z, v

    horizon = float(ts[-1])
    pieces, t0, z_c, v_c, is_taut = [], 0.0, z0, 0.0, z0 > l_c
    while True:
        z, v = (taut if is_taut else slack)(t0, z_c, v_c)
        grid = t0 + np.arange(1, int((horizon - t0) / 1e-3) + 2) * 1e-3
        g = z(grid) - l_c
        out = np.flatnonzero(g < 0) if is_taut else np.flatnonzero(g > 0)
        if out.size == 0:
            pieces.append((t0, np.inf, z, v))
            break
        i = out[0]
        lo = grid[i - 1] if i > 0 else t0 + 1e-12
        t_e = brentq(lambda t, z=z: z(t) - l_c, lo, grid[i], xtol=1e-15, rtol=1e-15)
        pieces.append((t0, t_e, z, v))
        t0, z_c, v_c, is_taut = t_e, l_c, v(t_e), not is_taut
    zs, vs = np.empty_like(ts), np.empty_like(ts)
    for a, e, z, v in pieces:
        sel = (ts >= a) & (ts < e)
        zs[sel], vs[sel] = z(ts[sel]), v(ts[sel])
    return zs, vs, [p[0] for p in pieces[1:]]


BOUNCE = Scenario().with_updates(
    {
        "sim.duration": 3.0,
        "sim.control_mode": "continuous",
        "initial.p_r": (0.0, 0.0, 1.2),
        "reference.p_h": (0.0, 0.0, 0.0),
    }
)


@pytest.mark.parametrize("law", ["gamma", "gamma_h"])
def test_reference_follows_the_closed_form_through_slack_taut_switches(law):
    s = BOUNCE.with_updates({"controller.law": law})
    ref = simulate_reference(s, rtol=1e-12, atol=1e-13)
    z, v, switches = _bounce(
        ref.t, 1.2, s.robot.M_a, s.robot.b_a, s.cable.k_c, s.cable.l_c, s.controller.f_z
    )
    assert len(switches) >= 3  # slack → taut → slack → taut
    np.testing.assert_allclose(ref.x[:, 8], z, rtol=0, atol=1e-10)
    np.testing.assert_allclose(ref.x[:, 11], v, rtol=0, atol=1e-9)
    # everything else stays exactly still: the problem is one-dimensional
    np.testing.assert_array_equal(np.delete(ref.x, [8, 11], axis=1), 0.0)
    # the samples' slack flags agree with the closed form's switch times
    slack_cf = np.abs(z - s.cable.l_c) > 1e-9
    np.testing.assert_array_equal(ref.slack[slack_cf], (z <= s.cable.l_c)[slack_cf])


def test_solvers_agree_on_a_switching_scenario():
    # Independent methods (explicit 8th order vs implicit Radau IIA) through slack/taut
    # switches, with the law saturated and tracking an off-axis goal.
    s = BOUNCE.with_updates(
        {
            "initial.p_r": (0.5, 0.0, 1.2),
            "reference.p_h": (3.0, 1.0, 0.0),
            "controller.law": "gamma_h",
            "sim.duration": 4.0,
        }
    )
    a = simulate_reference(s, method="DOP853", rtol=1e-12, atol=1e-13)
    b = simulate_reference(s, method="Radau", rtol=1e-11, atol=1e-12)
    assert np.count_nonzero(np.diff(a.slack.astype(int))) >= 3
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-8)


@pytest.mark.parametrize("law", ["gamma", "gamma_h"])
def test_closed_loop_rhs_is_the_plant_under_the_law(law):
    s = Scenario().with_updates(
        {
            "controller.law": law,
            "robot.b_a": [10.0, 12.0, 14.0],
            "reference.waypoints": [(1.0, 2.0, 0.0)],
        }
    )
    rng = np.random.default_rng(4)
    for goal_index, goal in enumerate(s.reference.goals):
        f = closed_loop_rhs(s, goal_index)
        for _ in range(20):
            x = rng.normal(scale=2.0, size=12)
            x[2] = x[5] = 0.0
            _, u_a = guidance(x, goal, s)
            np.testing.assert_array_equal(f(0.0, x), rhs(0.0, x, u_a, s))
    with pytest.raises(ValueError, match=r"goal_index = 2 must be in \[0, 2\)"):
        closed_loop_rhs(s, 2)


def test_default_grid_fields_and_read_only_arrays():
    s = BOUNCE.with_updates({"sim.duration": 0.5, "sim.record_every": 7})
    ref = simulate_reference(s)
    n = s.sim.n_steps
    ks = np.append(np.arange(0, n + 1, 7), n)
    np.testing.assert_array_equal(ref.t, ks * s.sim.dt)
    assert ref.x.shape == (ks.size, 12)
    for name in ("u_a", "gamma", "f_c"):
        assert getattr(ref, name).shape == (ks.size, 3)
    assert ref.tension.shape == ref.goal_index.shape == (ks.size,)
    np.testing.assert_array_equal(ref.final_state, ref.x[-1])
    assert not ref.x.flags.writeable and not ref.final_state.flags.writeable
    assert ref.scenario is s and ref.seed == s.sim.seed


def test_t_eval_samples_the_same_solution():
    s = BOUNCE.with_updates({"sim.duration": 2.0, "sim.record_dt": 0.0})
    full = simulate_reference(s)
    ts = np.array([0.0, 0.25, 1.0, 1.5, 2.0])
    some = simulate_reference(s, t_eval=ts)
    np.testing.assert_array_equal(some.t, ts)
    idx = np.rint(ts / s.sim.dt).astype(int)
    np.testing.assert_allclose(some.x, full.x[idx], rtol=0, atol=1e-12)
    assert some.metrics == full.metrics  # metrics always use every physics step


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"rtol": 0.0}, "rtol = 0.0 must be a positive"),
        ({"atol": -1.0}, "atol = -1.0 must be a positive"),
        ({"rtol": float("nan")}, "rtol = nan"),
        ({"goal_switch": "sometimes"}, "goal_switch = 'sometimes' must be"),
        ({"t_eval": [0.0, 5.0]}, r"within \[0, T = 1.0\]"),
        ({"t_eval": [0.5, 0.2]}, "non-decreasing"),
        ({"x0": np.zeros(11)}, r"x0 must have shape \(12,\), got \(11,\)"),
    ],
)
def test_bad_options_are_rejected(kwargs, match):
    s = BOUNCE.with_updates({"sim.duration": 1.0})
    with pytest.raises(ValueError, match=match):
        simulate_reference(s, **kwargs)


def test_event_goal_switching_needs_the_continuous_law():
    s = BOUNCE.with_updates({"sim.duration": 1.0, "sim.control_mode": "zoh"})
    with pytest.raises(ValueError, match=r"needs sim\.control_mode = \"continuous\", got 'zoh'"):
        simulate_reference(s, goal_switch="event")


def test_event_goal_switching_switches_at_the_crossing():
    s = waypoint_tour("continuous", 0.05)
    tick = simulate_reference(s)
    event = simulate_reference(s, goal_switch="event")
    k_tick = np.flatnonzero(np.diff(tick.goal_index))[0] + 1
    k_event = np.flatnonzero(np.diff(event.goal_index))[0] + 1
    assert k_tick % s.sim.substeps == 0  # ticks only
    assert 0 <= k_tick - k_event <= s.sim.substeps  # the tick follows the crossing
    # just before the crossing the human is outside the radius, at it inside
    d = np.hypot(*(event.p_h[:, :2] - [2.0, 0.0]).T)
    assert d[k_event - 1] >= 0.5 > d[k_event]
