"""The paper's tuning of b_A explained (issue 10 item 5): exact limits at Table I's speeds.

For each row of Table ``tab:damping_summary`` (b_H = ‖γ_xy‖ / v̄_H) the reproduction's scenario
under Γ_H with the reproduction's realism (sensors, estimator, tracking; the guidance node's
lifted loop, :mod:`aeroguide.analysis.node_loop`) gives:

- ``max_stable_b_a``, ``min_stable_b_a``: the exact limits of the isotropic b_A [kg/s], found
  by :func:`aeroguide.analysis.linear_report.b_a_limits` (``None`` when still stable at the
  cap / floor) to its relative precision :data:`RTOL`;
- ``time_constant_s``: the dominant in-plane time constant at the paper's b_A (180 / 100 /
  60 kg/s), and ``settling_from_rest_s``: the time until the felt force stays within 5 % of its
  steady value when the walk starts from rest below a vertical cable (``start = "rest"``, as
  the experiments started: ``τ ln(|f₀ − f*| / (0.05 f*))``);
- ``walk_s``: the time of a room-sized walk, :data:`ROOM_WALK_M` at v̄_H, and
  ``felt_share_at_walk_end``: the share ``1 − e^(−walk_s/τ)`` of the steady felt force reached
  by then (from a vertical cable, f₀ = 0).

The same for Γ at its b_A (13 kg/s): its limits and time constant.

Examples
--------
>>> from aeroguide.experiments.reproduce import ReproduceConfig
>>> rows = tuning_rows(ReproduceConfig())
>>> [(r["b_a"], round(r["min_stable_b_a"], 1), round(r["max_stable_b_a"], 1)) for r in rows[:3]]
[(180.0, 9.3, 1392.6), (100.0, 9.3, 1392.6), (60.0, 9.3, 1392.6)]
"""

from __future__ import annotations

import math
from typing import Any

from aeroguide.analysis.linear_report import B_A_CAP, B_A_FLOOR, b_a_limits
from aeroguide.analysis.linear_report import RTOL as LINEAR_RTOL
from aeroguide.analysis.node_loop import node_spectrum

__all__ = [
    "ROOM_WALK_M",
    "RTOL",
    "b_a_limits_many",
    "tuning_lines",
    "tuning_rows",
]

ROOM_WALK_M = 8.0
"""Length of a room-sized walk [m] (an assumption: the paper says only "the limited room
size"; 8 m fits a typical motion-capture hall)."""
RTOL = LINEAR_RTOL
"""Relative precision of the limits (:func:`aeroguide.analysis.linear_report.b_a_limits`)."""


def b_a_limits_many(scenarios, realism, floor=B_A_FLOOR, cap=B_A_CAP):
    """``(max, min)`` stable isotropic b_A [kg/s] of each scenario's node loop with ``realism``
    (lists, ``None`` where still stable at the cap / floor, or nowhere stable): the one search,
    :func:`aeroguide.analysis.linear_report.b_a_limits`, per scenario."""

    def evaluate(sc):
        return node_spectrum(sc, realism, vectors=False)

    limits = [b_a_limits(s, evaluate, floor, cap) for s in scenarios]
    return [hi for hi, _ in limits], [lo for _, lo in limits]


def _settle(tau: float, f0: float, fs: float) -> float:
    gap, tol = abs(f0 - fs), 0.05 * fs
    return 0.0 if gap <= tol else tau * math.log(gap / tol)


_CACHE: dict[str, list[dict[str, Any]]] = {}


def tuning_rows(config: Any) -> list[dict[str, Any]]:
    """One dictionary per Table I speed under Γ_H, then one per speed for Γ (module notes);
    computed once per configuration in a process."""
    key = config.model_dump_json()
    if key not in _CACHE:
        _CACHE[key] = _rows(config)
    return [dict(r) for r in _CACHE[key]]


def _rows(config: Any) -> list[dict[str, Any]]:
    from aeroguide.analysis.linearisation import LoopParams
    from aeroguide.experiments.stability_map import felt_planar
    from aeroguide.experiments.table import table1_rows

    table = table1_rows(config)
    rest = config.with_updates({"start": "rest"}).base_scenario()
    sc = [
        rest.with_updates(
            {"controller.law": "gamma_h", "human.b_h": r["b_h"], "robot.b_a": r["b_a"]}
        )
        for r in table
    ]
    sc += [
        rest.with_updates({"controller.law": "gamma", "human.b_h": r["b_h"],
                           "robot.b_a": config.b_a_gamma})
        for r in table
    ]  # fmt: skip
    b_max, b_min = b_a_limits_many(sc, config.realism)
    tau = node_spectrum(sc, config.realism).time_constant()
    p = LoopParams.of(sc)
    f_s, f_0 = felt_planar(p.steady_points()[0], p), felt_planar(p.x0, p)
    rows = []
    for j, s in enumerate(sc):
        r = table[j % len(table)]
        walk = ROOM_WALK_M / r["v_mean"]
        rows.append(
            {
                "law": s.controller.law,
                "v_mean": r["v_mean"],
                "b_h": r["b_h"],
                "four_b_h": r["four_b_h"],
                "b_a": s.robot.b_a,
                "max_stable_b_a": b_max[j],
                "min_stable_b_a": b_min[j],
                "time_constant_s": float(tau[j]),
                "settling_from_rest_s": _settle(float(tau[j]), float(f_0[j]), float(f_s[j])),
                "walk_s": walk,
                "felt_share_at_walk_end": 1.0 - math.exp(-walk / float(tau[j])),
            }
        )
    return rows


def _lim(x: float | None, none: str) -> str:
    return none if x is None else f"{x:.4g}"


def tuning_lines(rows: list[dict[str, Any]], config: Any) -> list[str]:
    """The report's section (markdown lines)."""
    gh = [r for r in rows if r["law"] == "gamma_h"]
    g = [r for r in rows if r["law"] == "gamma"]
    lines = [
        "## The paper's tuning of b_A against the exact limits",
        "",
        "Exact linear analysis of the guidance node's sampled loop with this reproduction's "
        "realism (aeroguide.analysis.node_loop; `aeroguide analyze --realistic`, "
        "`aeroguide stability --realistic`) at b_H = ‖γ_xy‖/v̄_H of Table I. Settling: the "
        f"felt force within 5 % of its steady value, starting from rest below a vertical "
        f"cable; walk: a room-sized walk of {ROOM_WALK_M:g} m (an assumption) at v̄_H.",
        "",
        "| v̄_H [m/s] | b_H [kg/s] | 4 b_H [kg/s] | paper's b_A [kg/s] | exact stable b_A "
        "[kg/s] | τ at the paper's b_A [s] | settling from rest [s] | walk [s] | felt force "
        "reached at the walk's end |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in gh:
        lines.append(
            f"| {r['v_mean']:g} | {r['b_h']:g} | {r['four_b_h']:g} | {r['b_a']:g} | "
            f"{_lim(r['min_stable_b_a'], '0')} – {_lim(r['max_stable_b_a'], '∞')} | "
            f"{r['time_constant_s']:.3g} | {r['settling_from_rest_s']:.3g} | "
            f"{r['walk_s']:.3g} | {100 * r['felt_share_at_walk_end']:.0f} % |"
        )
    hi = [r["max_stable_b_a"] for r in gh]
    lo = [r["min_stable_b_a"] for r in gh]
    slow = [r for r in gh if r["settling_from_rest_s"] > r["walk_s"]]
    lines += [
        "",
        f"- **Upper limit.** The exact largest stable b_A is {_lim(max(hi, key=_key), '∞')} "
        "kg/s at every speed: it does not depend on b_H. It is the node's RK4 step of the "
        "admittance, `b_A < 2.7853 M_A / T` (docs/stability.md), not the paper's sufficient "
        "bound 4 b_H (160 / 120 / 60 kg/s). The paper's 180 / 100 / 60 kg/s are all far inside "
        "the exact region; 180 > 4 b_H = 160 kg/s is stable, as the paper observed, and the "
        "linear model needs no underestimated human damping (the paper's explanation) to "
        "show it: the bound is only sufficient.",
        f"- **Lower limit.** {_lim(min(lo, key=_key), '0')}–{_lim(max(lo, key=_key), '0')} "
        "kg/s, the robot bouncing on the cable through the force sensor's latency and the "
        f"hold (docs/stability.md). Γ's b_A = {config.b_a_gamma:g} kg/s is "
        f'{_ratio(config.b_a_gamma, g)} above it: "a minimum dissipative action is '
        'required to maintain the system stability" is confirmed, with the number.',
        "- **Settling.** Under Γ_H the felt force settles with τ ≈ b_A l̄_c / ‖f_c‖ "
        "(docs/stability.md): the higher b_A, the *slower* it reaches the desired cable force. "
        "The paper's \"Γ_H demands b_A as high as possible, in order to reach steady-state "
        "velocity and thus the desired cable force faster\" holds for the human's velocity "
        "(its mode m_H/b_H does not depend on b_A) and is **contradicted for the cable force**."
        + (
            " From rest, at "
            + ", ".join(f"{r['v_mean']:g} m/s" for r in slow)
            + " the felt force has not settled by the end of a room-sized walk."
            if slow
            else ""
        ),
        f"- Γ at b_A = {config.b_a_gamma:g} kg/s settles with τ = "
        + " / ".join(f"{r['time_constant_s']:.2g}" for r in g)
        + " s at the three speeds: its felt force (γ − b_A v, eqn:cableForce_posCtrlSat) is "
        "reached well within any walk.",
        _stop_go_line(g, config),
    ]
    return lines


def _stop_go_line(rows: list[dict[str, Any]], config: Any) -> str:
    """Issue 10 item 6 in one bullet: Γ's steady felt force against the stop threshold."""
    f_stop = config.population.f_perceive
    felt = [config.gamma_xy - config.b_a_gamma * r["v_mean"] for r in rows]
    low = [f"{r['v_mean']:g}" for r, f in zip(rows, felt, strict=True) if f <= f_stop]
    return (
        "- **Stop-and-go under Γ.** The steady felt planar force γ − b_A v̄_H is "
        + " / ".join(f"{f:.3g}" for f in felt)
        + f" N at the three speeds against the nominal subject's stop threshold {f_stop:g} N"
        + (f": at {', '.join(low)} m/s there is no steady walk" if low else "")
        + ". Where it is not above the threshold the subject stops and goes (force level); "
        "the exact loop with the reactive subject's speed keeping, oral feedback and reaction "
        "delay as states finds no unstable or lightly damped mode of Γ's own, and a small "
        "margin lets the subject's oscillation detector (not linear) stop it too "
        '(docs/stability.md, "Stop-and-go under Γ").'
    )


def _key(x: float | None) -> float:
    return math.inf if x is None else x


def _ratio(b: float, rows: list[dict[str, Any]]) -> str:
    lo = max((r["min_stable_b_a"] or 0.0) for r in rows)
    return f"{100 * (b / lo - 1):.0f} %" if lo > 0 else "far"
