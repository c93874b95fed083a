"""What a run of the guidance node reports about a human who changes and the adaptation of b_A.

A run with ``human.b_h_steps`` or ``controller.adaptation != "none"`` gains, in
``SimResult.states``, the true planar ``b_h`` [kg/s] and, in ``SimResult.estimates``, the
node's ``b_h_est``, ``b_h_sd``, ``b_a`` and ``tank`` (:mod:`aeroguide.runtime.adaptation`);
with adaptation, ``SimResult.metrics`` gains:

- ``b_h_estimate_final`` [kg/s], ``b_a_final`` [kg/s]: the node's values at the end;
- ``b_h_estimate_error_final`` [1]: ``|b̂_H − b_H| / b_H`` at the end;
- ``b_h_reconverge_time_<i>`` [s] for each entry ``i`` of ``human.b_h_steps``: the time from
  ``t_i`` after which the estimate stays within :data:`RECONVERGE_TOL` of the true b_H until
  the next step (or the end), on the recorded samples; NaN if it is outside at the segment's
  last sample. With a speed-keeping subject the estimate is its incremental damping
  (:mod:`aeroguide.runtime.adaptation`), not the plant's b_H that these errors compare with.

A run with neither has none of these (its result is the former one). The ideal simulator's
runs with ``human.b_h_steps`` (:mod:`aeroguide.sim.piecewise`) gain the true ``b_h`` too; its
runs with adaptation are the guidance node's with ideal sensing
(:mod:`aeroguide.sim.ideal_adaptive`), so they gain all of the above.
"""

from __future__ import annotations

import math

import numpy as np

from aeroguide.params import MAX_B_H_STEPS, Scenario
from aeroguide.sim import realistic_layout as RL

__all__ = [
    "RECONVERGE_TOL",
    "adaptation_arrays",
    "adaptation_metric_info",
    "adaptation_metrics",
    "adaptation_signals",
    "adaptation_summary",
    "b_h_signal",
    "b_h_step_fields",
    "gated_scenarios",
    "refuse_in_ideal",
    "window_human",
]

RECONVERGE_TOL = 0.1
"""Relative band of b̂_H around the true b_H within which the estimate counts as converged."""


def adaptation_arrays(result) -> dict[str, np.ndarray]:
    """The signals of a human who changes and of the adaptation a result holds, by name
    (``b_h`` of ``states``; ``b_h_est``, ``b_h_sd``, ``b_a``, ``tank`` of ``estimates``), for
    ``trajectory.npz``; empty for a run with neither."""
    out = {}
    for group, names in (("states", ("b_h",)), ("estimates", ("b_h_est", "b_h_sd", "b_a", "tank"))):
        signals = getattr(result, group, None)
        out.update(
            {k: np.asarray(signals[k]) for k in names if signals is not None and k in signals}
        )
    return out


def adaptation_metric_info(name: str) -> tuple[str, str]:
    """``(unit, short meaning)`` of an adaptation metric (module notes), for the CLI's tables;
    ``("", "")`` for another name.

    Examples
    --------
    >>> adaptation_metric_info("b_h_reconverge_time_1")
    ('s', 'time to b̂_H within 10 % after step 1')
    """
    if name.startswith("b_h_reconverge_time_"):
        i = name.removeprefix("b_h_reconverge_time_")
        return "s", f"time to b̂_H within {100 * RECONVERGE_TOL:g} % after step {i}"
    return {
        "b_h_estimate_final": ("kg/s", "b̂_H at the end"),
        "b_a_final": ("kg/s", "adapted b_A at the end"),
        "b_h_estimate_error_final": ("1", "|b̂_H − b_H| / b_H at the end"),
    }.get(name, ("", ""))


def b_h_step_fields(steps) -> dict[str, list[float]]:
    """The ``b_h_t`` / ``b_h_v`` fields of the realistic loop's ``RPAR`` (zero-padded)."""
    pad = [0.0] * (MAX_B_H_STEPS - len(steps))
    return {"b_h_t": [t for t, _ in steps] + pad, "b_h_v": [b for _, b in steps] + pad}


def adaptation_summary(scenario: Scenario, realism=None) -> dict | None:
    """What ``aeroguide analyze`` reports of ``controller.adaptation`` (None with "none"):
    the method, the fallback b_A [kg/s], the range of b̂_H, the b_A the schedule reaches for an
    exact estimate of the scenario's b_H (``ratio · 4 b_H``, zero sd) next to Theorem 5's bound
    ``4 b_H``, and ``exact_limits``: the table of exact b_A limits the node flies with
    (``NodeConfig.b_a_limits`` of the node's sampled loop with ``realism``, the ideal one when
    None; :func:`aeroguide.sim.realistic_node.b_a_limit_table`), each row with the band
    ``[(1 + limit_margin) min, (1 − limit_margin) max]`` the schedule keeps to."""
    from aeroguide.realism import Realism
    from aeroguide.runtime.config import fallback_b_a
    from aeroguide.sim.realistic_node import node_config_for

    c, a = scenario.controller, scenario.adaptive
    if c.adaptation == "none":
        return None
    b_h = float(scenario.human.B_H[0, 0])
    table = node_config_for(scenario, realism or Realism.ideal()).b_a_limits
    m = a.limit_margin
    return {
        "method": c.adaptation,
        "fallback_b_a": fallback_b_a(scenario),
        "b_h_range": list(a.b_h_range),
        "scheduled_b_a": a.ratio * 4.0 * b_h,
        "paper_bound_b_a": 4.0 * b_h,
        "b_h_steps": [list(x) for x in scenario.human.b_h_steps],
        "note": (
            "the stability conditions, settling and linear analysis are for the fixed "
            "robot.b_a; with adaptation the planar b_A moves between the fallback and the "
            "schedule, within exact_limits"
        ),
        "limit_margin": m,
        "exact_limits": [
            {
                "b_h": b,
                "max_stable_b_a": hi,
                "min_stable_b_a": lo,
                "allowed_b_a": [(1.0 + m) * lo if lo else None, (1.0 - m) * hi if hi else None],
            }
            for b, hi, lo in table
        ],
    }


def refuse_in_ideal(scenarios) -> None:
    """Refuse ``human.b_h_steps`` and ``controller.adaptation`` in the ideal batch
    (:func:`aeroguide.sim.simulate_batch`, ``sweep``): its SIMD lanes have a constant b_H and
    no guidance node. One run (:func:`aeroguide.sim.simulate`) has both
    (:mod:`aeroguide.sim.piecewise`, :mod:`aeroguide.sim.ideal_adaptive`).

    Raises
    ------
    ValueError
        Naming the member, the field and where it runs instead.
    """
    for j, s in enumerate(scenarios):
        if not isinstance(s, Scenario):
            continue  # the gating rule's TypeError names it
        who = f"scenario {j}: " if len(scenarios) > 1 else ""
        if s.human.b_h_steps:
            raise ValueError(
                f"{who}human.b_h_steps = {[list(x) for x in s.human.b_h_steps]} is not "
                "available in the ideal batch (simulate_batch, sweep: a constant b_H per "
                "lane); one run has it (aeroguide simulate, simulate, simulate_realistic)"
            )
        if s.controller.adaptation != "none":
            raise ValueError(
                f"{who}controller.adaptation = {s.controller.adaptation!r} is not available "
                "in the ideal batch (simulate_batch, sweep: a fixed b_A per lane); it runs in "
                "the guidance node (aeroguide simulate, simulate, simulate_realistic, "
                "GuidanceNode)"
            )


def window_human(scenario: Scenario) -> tuple[Scenario | None, str | None]:
    """The scenario whose steady state the metrics window shows, or None and why not: with
    ``human.b_h_steps``, the human of the last step (planar b_H), unless that step lies
    inside the window.

    Examples
    --------
    >>> s = Scenario().with_updates({"human.b_h_steps": [[5.0, 15.0]]})
    >>> float(window_human(s)[0].human.B_H[0, 0])
    15.0
    >>> window_human(s.with_updates({"human.b_h_steps": [[40.0, 15.0]]}))[1]
    'b_H steps at 40 s, inside the metrics window (from 30 s): no steady state'
    """
    steps = scenario.human.b_h_steps
    if not steps:
        return scenario, None
    t_win = scenario.sim.duration - scenario.sim.window
    if steps[-1][0] > t_win:
        return None, (
            f"b_H steps at {steps[-1][0]:g} s, inside the metrics window (from {t_win:g} s): "
            "no steady state"
        )
    b_h = scenario.human.B_H.copy()
    b_h[0, 0] = b_h[1, 1] = steps[-1][1]
    return scenario.with_updates({"human.b_h": b_h.tolist(), "human.b_h_steps": []}), None


def gated_scenarios(scenario: Scenario) -> list[Scenario]:
    """The scenarios the gating rule checks for a run of ``scenario``: one per b_H the human
    has (``human.b_h`` and each of ``human.b_h_steps``), with adaptation at its fallback b_A
    (the b_A in use whenever the estimate is not trusted; the schedule keeps the adapted one
    below Theorem 5's bound at the estimate). Each step's scenario is named after the step."""
    from aeroguide.runtime.config import fallback_b_a

    if scenario.controller.adaptation == "none" and not scenario.human.b_h_steps:
        return [scenario]
    base = {"human.b_h_steps": []}
    if scenario.controller.adaptation != "none":
        base["robot.b_a"] = fallback_b_a(scenario)
    steps = [
        {**base, "human.b_h": b, "name": f"{scenario.name}, human.b_h_steps[{i}] from {t:g} s"}
        for i, (t, b) in enumerate(scenario.human.b_h_steps)
    ]  # named so that a refusal says which b_H it is
    return [scenario.with_updates(u) for u in (base, *steps)]


def reconverge_time(t: np.ndarray, est: np.ndarray, true: np.ndarray, t0: float, t1: float):
    """Time [s] from ``t0`` after which ``|est − true| ≤ tol·true`` on every sample in
    ``[t0, t1)`` (the last sample included when ``t1`` is the end); NaN if not at the last."""
    sel = (t >= t0) & ((t < t1) | (t1 >= t[-1]))
    ts = t[sel]
    if ts.size == 0:
        return math.nan
    bad = ~(np.abs(est[sel] - true[sel]) <= RECONVERGE_TOL * true[sel])
    if bad[-1]:
        return math.nan
    if not bad.any():
        return float(ts[0] - t0)
    return float(ts[int(np.flatnonzero(bad)[-1]) + 1] - t0)


def adaptation_signals(scenario: Scenario, rec: np.ndarray) -> dict[str, np.ndarray]:
    """The ``estimates`` signals of the adaptation (none with adaptation ``"none"``)."""
    if scenario.controller.adaptation == "none":
        return {}
    return {
        "b_h_est": rec[:, RL.RR_B_H_EST],
        "b_h_sd": rec[:, RL.RR_B_H_SD],
        "b_a": rec[:, RL.RR_B_A],
        "tank": rec[:, RL.RR_TANK],
    }


def b_h_signal(scenario: Scenario, rec: np.ndarray) -> dict[str, np.ndarray]:
    """The true ``b_h`` signal of ``states`` when b_H changes or is estimated."""
    if scenario.controller.adaptation == "none" and not scenario.human.b_h_steps:
        return {}
    return {"b_h": rec[:, RL.RR_B_H]}


def adaptation_metrics(scenario: Scenario, rec: np.ndarray) -> dict[str, float]:
    """The adaptation metrics (module docstring); none with adaptation ``"none"``."""
    if scenario.controller.adaptation == "none":
        return {}
    t, est, true = rec[:, RL.RR_T], rec[:, RL.RR_B_H_EST], rec[:, RL.RR_B_H]
    out = {
        "b_h_estimate_final": float(est[-1]),
        "b_a_final": float(rec[-1, RL.RR_B_A]),
        "b_h_estimate_error_final": float(abs(est[-1] - true[-1]) / true[-1]),
    }
    steps = scenario.human.b_h_steps
    for i, (t0, _) in enumerate(steps):
        t1 = steps[i + 1][0] if i + 1 < len(steps) else math.inf
        out[f"b_h_reconverge_time_{i}"] = reconverge_time(t, est, true, t0, t1)
    return out
