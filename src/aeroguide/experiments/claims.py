"""The paper's experimental claims, checked against a reproduction.

Each claim quotes section EXPERIMENTAL VALIDATION (or the introduction) and has a precise,
measurable criterion on the steady-state metrics of the runs
(:data:`aeroguide.sim.realistic_result.REALISTIC_METRIC_NAMES`), aggregated as the mean over
subjects per law and speed. The verdict is "confirmed" or "not confirmed"; the reason says which
numbers decided it. Thresholds are module constants.

Examples
--------
>>> runs = [{"controller": c, "speed": v, "subject": 1, "force_error_mean": e,
...          "force_error_std": 0.1, "human_speed_mean": v, "human_speed_std": 0.01,
...          "cable_force_planar_mean": 3.0 - e, "slack_fraction": 0.0,
...          "near_zero_force_fraction": 0.0, "stop_and_go_cycles": 0}
...         for c, v, e in [("gamma", 0.1, 1.0), ("gamma", 0.2, 2.0),
...                         ("gamma_h", 0.1, 0.2), ("gamma_h", 0.2, 0.25)]]
>>> agg = aggregate(runs)
>>> agg[("gamma", 0.2)]["force_error_mean"]
2.0
>>> {c["id"]: c["verdict"] for c in evaluate_claims(runs, gamma_xy=3.0)}["gamma_error_grows"]
'confirmed'
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "ADAPT_FORCE_TOL",
    "NEAR_ZERO_SHARE",
    "SPEED_INDEPENDENT_SHARE",
    "aggregate",
    "evaluate_adaptation_claims",
    "evaluate_claims",
    "walk_aggregate",
]

NEAR_ZERO_SHARE = 0.1
"""The felt planar force "nears zero" if its window mean is below this share of ‖γ_xy‖, or if
it is below that share during at least this share of the window (``near_zero_force_fraction``),
or if the cable is slack during at least this share."""
SPEED_INDEPENDENT_SHARE = 0.1
"""Γ_H's force error is "nearly independent of speed" if its per-speed means span less than this
share of ‖γ_xy‖ (0.3 N for the paper's 3 N)."""

_KEYS = (
    "force_error_mean",
    "force_error_std",
    "human_speed_mean",
    "human_speed_std",
    "cable_force_planar_mean",
    "slack_fraction",
    "near_zero_force_fraction",
    "stop_and_go_cycles",
    "gate_stops",
)


def aggregate(runs: list[dict]) -> dict[tuple[str, float], dict[str, float]]:
    """Mean over subjects of each metric, per ``(controller, speed)``."""
    out: dict = {}
    for r in runs:
        out.setdefault((r["controller"], r["speed"]), []).append(r)
    return {
        k: {m: float(np.mean([r[m] for r in rs])) for m in _KEYS if m in rs[0]} | {"n": len(rs)}
        for k, rs in out.items()
    }


def _slope(runs: list[dict], law: str) -> float:
    rs = [r for r in runs if r["controller"] == law]
    x = np.array([r["human_speed_mean"] for r in rs])
    y = np.array([r["force_error_mean"] for r in rs])
    return float(np.polyfit(x, y, 1)[0]) if x.size >= 2 and np.ptp(x) > 0 else float("nan")


def _fmt(values) -> str:
    return ", ".join(f"{v:.3g}" for v in values)


def evaluate_claims(runs: list[dict], gamma_xy: float, b_a_limit: dict | None = None) -> list[dict]:
    """Check each claim; returns dicts ``id, claim, source, criterion, measured, verdict, reason``.

    Parameters
    ----------
    runs : list of dict
        ``results.json`` entries.
    gamma_xy : float
        ‖γ_xy‖ [N].
    b_a_limit : dict, optional
        ``speed -> (b_A used, 4 b_H)`` for the claim on the tuning above the limit.
    """
    agg = aggregate(runs)
    speeds = sorted({v for (_, v) in agg})
    g = [agg[("gamma", v)] for v in speeds if ("gamma", v) in agg]
    h = [agg[("gamma_h", v)] for v in speeds if ("gamma_h", v) in agg]
    near = NEAR_ZERO_SHARE * gamma_xy
    claims = []

    def add(cid, claim, source, criterion, measured, ok, reason_ok, reason_fail):
        claims.append(
            {
                "id": cid,
                "claim": claim,
                "source": source,
                "criterion": criterion,
                "measured": measured,
                "verdict": "confirmed" if ok else "not confirmed",
                "reason": reason_ok if ok else reason_fail,
            }
        )

    if len(g) == len(speeds) and len(h) == len(speeds):
        e_g = [a["force_error_mean"] for a in g]
        e_h = [a["force_error_mean"] for a in h]
        add(
            "gamma_error_grows",
            "Under Γ the mean force error grows with the walking speed.",
            "EXPERIMENTAL VALIDATION, fig:all_force_vel; eqn:cableForce_posCtrlSat",
            "mean force error strictly increasing over the speeds",
            f"Γ force error [N] at v̄ = {_fmt(speeds)}: {_fmt(e_g)}",
            bool(np.all(np.diff(e_g) > 0)),
            f"the felt force is γ − b_A v (eqn:cableForce_posCtrlSat; fit slope "
            f"{_slope(runs, 'gamma'):.3g} N·s/m, b_A of Γ)",
            "the error does not increase at every step of speed",
        )
        top = g[-1]
        nz = (
            top["cable_force_planar_mean"] < near
            or top["near_zero_force_fraction"] >= NEAR_ZERO_SHARE
            or top["slack_fraction"] >= NEAR_ZERO_SHARE
        )
        add(
            "gamma_felt_near_zero",
            "Under Γ at the highest speed the felt force nears zero (the cable can go slack).",
            "INTRODUCTION; EXPERIMENTAL VALIDATION",
            f"at v̄ = {speeds[-1]:g}: mean ‖f_c,xy‖ < {near:.3g} N, or ‖f_c,xy‖ < {near:.3g} N "
            f"or slack during ≥ {NEAR_ZERO_SHARE:.0%} of the window",
            f"mean ‖f_c,xy‖ = {top['cable_force_planar_mean']:.3g} N, near-zero share "
            f"{top['near_zero_force_fraction']:.3g}, slack share {top['slack_fraction']:.3g}",
            nz,
            "the felt force is near zero for a substantial share of the window",
            f"the subjects walk at {top['human_speed_mean']:.3g} m/s (instructed "
            f"{speeds[-1]:g} m/s), so the felt force γ − b_A v settles at "
            f"{top['cable_force_planar_mean']:.3g} N, above zero; the cable never goes slack",
        )
        gates = [a.get("gate_stops", np.nan) for a in g]
        add(
            "gamma_stop_and_go",
            "Under Γ the walk turns stop-and-go at high speed.",
            "EXPERIMENTAL VALIDATION (fig:time_force_vel)",
            "at the highest speed, at least one stop per run on average: a stop-and-go cycle "
            "of the body's speed, or a stop of the subject's gate (it stops walking when the "
            "felt force drops below its threshold: the paper's 'stop and wait for tension')",
            f"cycles per run at v̄ = {_fmt(speeds)}: {_fmt([a['stop_and_go_cycles'] for a in g])}"
            f"; gate stops per run: {_fmt(gates)}",
            g[-1]["stop_and_go_cycles"] >= 1.0 or gates[-1] >= 1.0,  # NaN: not reported
            "the subjects stop and walk again"
            + ("" if g[-1]["stop_and_go_cycles"] >= 1.0 else
               " at the gate: they stop walking when the felt force drops below their "
               "threshold, but brake only briefly (the body speed stays above 0.02 m/s or "
               "stops for < 0.3 s)"),
            "no stop (speed below 0.02 m/s for ≥ 0.3 s, then walking again; no stop of a "
            "subject's gate) occurs: the felt force γ − b_A v stays above the force at which "
            "the subjects stop, so they keep walking",
        )  # fmt: skip
        sd_e = [a["force_error_std"] for a in g]
        sd_v = [a["human_speed_std"] for a in g]
        add(
            "gamma_oscillation_grows",
            "Under Γ the standard deviations of force error and velocity grow with speed.",
            "EXPERIMENTAL VALIDATION, fig:all_force_vel",
            "both std increase from the lowest to the highest speed",
            f"Γ std force error [N]: {_fmt(sd_e)}; std speed [m/s]: {_fmt(sd_v)}",
            sd_e[-1] > sd_e[0] and sd_v[-1] > sd_v[0],
            "both spreads grow (gait ripple and speed keeping scale with speed)",
            "at least one spread does not grow",
        )
        add(
            "gamma_h_below_gamma",
            "Under Γ_H the force error is below Γ's at every speed.",
            "EXPERIMENTAL VALIDATION, fig:all_force_vel",
            "mean Γ_H force error < mean Γ force error at each speed",
            f"Γ_H: {_fmt(e_h)} N vs Γ: {_fmt(e_g)} N",
            all(a < b for a, b in zip(e_h, e_g, strict=True)),
            "Γ_H renders f_c ≈ γ (eqn:cableForce_posCtrlHVelSat)",
            "at some speed Γ_H's error is not below Γ's",
        )
        spread = max(e_h) - min(e_h)
        add(
            "gamma_h_speed_independent",
            "Under Γ_H the force error is nearly independent of the walking speed.",
            "EXPERIMENTAL VALIDATION, fig:all_force_vel",
            f"per-speed means of Γ_H span < {SPEED_INDEPENDENT_SHARE * gamma_xy:.3g} N",
            f"span {spread:.3g} N; fit slopes Γ_H {_slope(runs, 'gamma_h'):.3g}, "
            f"Γ {_slope(runs, 'gamma'):.3g} N·s/m",
            spread < SPEED_INDEPENDENT_SHARE * gamma_xy,
            "the residual error (velocity-estimate noise and gait ripple times b_A) hardly "
            "changes with speed; the small positive slope matches the paper's remark",
            "the residual error changes with speed by more than the threshold",
        )
        slack_h = max(r["slack_fraction"] for r in runs if r["controller"] == "gamma_h")
        add(
            "gamma_h_taut",
            "Under Γ_H the cable remains taut at all times.",
            "EXPERIMENTAL VALIDATION (summary); CONCLUSIONS",
            "slack_fraction = 0 (no sample with zero tension) in every Γ_H run",
            f"largest Γ_H slack share {slack_h:.3g}",
            slack_h == 0.0,
            "tension never reached zero",
            "some Γ_H run had zero tension",
        )
        cyc_h = max(r["stop_and_go_cycles"] for r in runs if r["controller"] == "gamma_h")
        gate_h = [r.get("gate_stops", np.nan) for r in runs if r["controller"] == "gamma_h"]
        gate_h = max((x for x in gate_h if np.isfinite(x)), default=0)  # NaN: not reported
        add(
            "gamma_h_no_stop_and_go",
            "Under Γ_H the walk is continuous (no stop-and-go).",
            "EXPERIMENTAL VALIDATION (summary)",
            "zero stop-and-go cycles and zero gate stops in every Γ_H run",
            f"largest count {cyc_h}; largest gate stops {gate_h:g}",
            cyc_h == 0 and gate_h == 0,
            "no stops",
            "a Γ_H run had stops",
        )
    if b_a_limit:
        over = [v for v, (b_a, lim) in b_a_limit.items() if b_a >= lim]
        ok_runs = [
            r for r in runs
            if r["controller"] == "gamma_h" and r["speed"] in over
            and r["slack_fraction"] == 0.0 and np.isfinite(r["force_error_mean"])
            and r["force_error_mean"] < 0.5 * gamma_xy
        ]  # fmt: skip
        n_over = sum(1 for r in runs if r["controller"] == "gamma_h" and r["speed"] in over)
        add(
            "b_a_above_limit_stable",
            "b_A above 4 b_H (180 > 160 kg/s at 0.075 m/s) can still be stable in practice.",
            "EXPERIMENTAL VALIDATION, tab:damping_summary",
            "every Γ_H run with b_A ≥ 4 b_H stays taut with a force error below ‖γ‖/2",
            f"{len(ok_runs)} of {n_over} such runs (speeds {_fmt(over)})",
            n_over > 0 and len(ok_runs) == n_over,
            "the condition b_A < 4 b_H of Theorem thm:stability:velFeedback:diagonalDamping is "
            "sufficient, not necessary (even the passive mass–damper of variant paper_model stays "
            "stable); reactive subjects add damping (speed keeping, stiffening)",
            "the run with b_A above the limit did not stay stable" if n_over else "no such run",
        )
    return claims


ADAPT_FORCE_TOL = 0.05
"""Relative tolerance of "no worse than the best fixed Γ_H gain": the adaptive arm's mean force
error may exceed the fixed gain's by this share. The arms are compared on common random numbers
(the same subjects, sensor noise and speeds), so the ratio of the two three-subject means is
much steadier than either: over seeds 0–3 it moved by at most ±4 % (at 0.075 m/s; ±0.6 % at
0.2 m/s), which the tolerance covers."""


def walk_aggregate(walk: list[dict]) -> dict[tuple[str, int], dict]:
    """Per ``(arm, segment)``: the mean over subjects of the numeric columns, the worst
    status and the largest stop counts."""
    out: dict = {}
    for r in walk:
        out.setdefault((r["arm"], r["segment"]), []).append(r)
    keys = ("speed", "b_h", "b_a_mean", "force_error_mean", "force_error_std",
            "cable_force_planar_mean", "human_speed_mean", "force_error_peak",
            "speed_settling_s", "b_h_reconverge_s")  # fmt: skip
    agg = {}
    for k, rs in out.items():
        a = {m: float(np.mean([r[m] for r in rs])) for m in keys if m in rs[0]}
        a["not_ok"] = sum(r["status"] != "ok" for r in rs)
        a["statuses"] = sorted({r["status"] for r in rs})
        a["slack_fraction"] = max(r["slack_fraction"] for r in rs)
        a["gate_stops"] = max(r["gate_stops"] for r in rs)
        a["stop_and_go_cycles"] = max(r["stop_and_go_cycles"] for r in rs)
        a["n"] = len(rs)
        agg[k] = a
    return agg


def evaluate_adaptation_claims(runs: list[dict], walk: list[dict]) -> list[dict]:
    """The expectations of issue #11 item 5 on the arm ``gamma_h_adaptive`` and the changing
    walk (:mod:`aeroguide.experiments.changing_walk`), as :func:`evaluate_claims` gives them.

    Examples
    --------
    >>> runs = [{"controller": c, "speed": 0.1, "subject": 1, "force_error_mean": e,
    ...          "force_error_std": 0.0, "slack_fraction": 0.0, "stop_and_go_cycles": 0,
    ...          "gate_stops": 0} for c, e in [("gamma_h", 0.10), ("gamma_h_adaptive", 0.105)]]
    >>> [c["verdict"] for c in evaluate_adaptation_claims(runs, [])]
    ['confirmed', 'confirmed']
    """
    claims: list[dict] = []

    def add(cid, claim, criterion, measured, ok, reason_ok, reason_fail):
        claims.append({"id": cid, "claim": claim, "source": "issue #11 item 5",
                       "criterion": criterion, "measured": measured,
                       "verdict": "confirmed" if ok else "not confirmed",
                       "reason": reason_ok if ok else reason_fail})  # fmt: skip

    agg = aggregate(runs)
    speeds = sorted(v for (c, v) in agg if c == "gamma_h_adaptive" and ("gamma_h", v) in agg)
    tol = 1.0 + ADAPT_FORCE_TOL
    if speeds:
        ad = [agg[("gamma_h_adaptive", v)]["force_error_mean"] for v in speeds]
        fx = [agg[("gamma_h", v)]["force_error_mean"] for v in speeds]
        worse = [v for v, a, f in zip(speeds, ad, fx, strict=True) if a > tol * f]
        add(
            "adaptive_no_worse_than_tuned",
            "Without hand tuning, adaptation's force error is no worse than the paper's "
            "hand-tuned Γ_H gain at every speed.",
            f"mean force error of gamma_h_adaptive ≤ {tol:g} × gamma_h's at each speed",
            f"adaptive {_fmt(ad)} N vs hand-tuned {_fmt(fx)} N at v̄ = {_fmt(speeds)} m/s",
            not worse,
            "adaptation matches the hand tuning within the tolerance",
            f"worse beyond the tolerance at v̄ = {_fmt(worse)} m/s",
        )
        bad = [
            r for r in runs if r["controller"] == "gamma_h_adaptive"
            and (r["slack_fraction"] > 0 or r["stop_and_go_cycles"] > 0
                 or r.get("gate_stops", 0) > 0 or not np.isfinite(r["force_error_mean"]))
        ]  # fmt: skip
        add(
            "adaptive_taut_no_stops",
            "With adaptation the cable stays taut and the walk continuous at every speed.",
            "zero slack, stop-and-go cycles and gate stops in every gamma_h_adaptive run",
            f"{len(bad)} of {sum(r['controller'] == 'gamma_h_adaptive' for r in runs)} runs "
            "with slack or stops",
            not bad,
            "no slack, no stops",
            "some adaptive run had slack or stops",
        )
    if not walk:
        return claims
    w = walk_aggregate(walk)
    segs = sorted({s for (_, s) in w})
    v = [w[("adaptive", s)]["speed"] for s in segs]
    e = {arm: [w[(arm, s)]["force_error_mean"] for s in segs] for arm in
         ("slow_tuned", "fast_tuned", "adaptive")}  # fmt: skip
    best = [min(a, b) for a, b in zip(e["slow_tuned"], e["fast_tuned"], strict=True)]
    worse = [x for x, a, b in zip(v, e["adaptive"], best, strict=True) if a > tol * b]
    add(
        "walk_adaptive_no_worse_than_best_fixed",
        "On a walk whose speed changes, adaptation's force error is no worse than the better "
        "fixed Γ_H gain (tuned for the slow or the fast speed) in every segment.",
        f"mean force error of the adaptive arm ≤ {tol:g} × min(slow-, fast-tuned) per segment",
        f"adaptive {_fmt(e['adaptive'])}, slow-tuned {_fmt(e['slow_tuned'])}, fast-tuned "
        f"{_fmt(e['fast_tuned'])} N at v̄ = {_fmt(v)} m/s",
        not worse,
        "within the tolerance of the better fixed gain in every segment",
        f"worse beyond the tolerance at v̄ = {_fmt(worse)} m/s",
    )
    fast = max(segs, key=lambda s: w[("adaptive", s)]["speed"])
    slow_bad = w[("slow_tuned", fast)]
    ad_bad = sum(w[("adaptive", s)]["not_ok"] for s in segs)
    ad_stops = max(w[("adaptive", s)]["gate_stops"] + w[("adaptive", s)]["stop_and_go_cycles"]
                   for s in segs)  # fmt: skip
    add(
        "walk_adaptive_stable",
        "With adaptation the changing walk never becomes unstable, oscillating or stop-and-go.",
        "every adaptive segment of every subject has the status ok (stability map's check: "
        "no divergence, growth, slack or felt-force oscillation above 0.1 ‖γ‖) and no stops",
        f"{ad_bad} adaptive segments not ok; most stops in a segment {ad_stops}",
        ad_bad == 0 and ad_stops == 0,
        "all segments ok",
        "some adaptive segment was not ok or had stops",
    )
    add(
        "walk_slow_tuned_fails_fast",
        "The fixed b_A tuned for the slow walk oscillates or stops once the human speeds up "
        "(a forced oscillation or stop-and-go, not a linear instability).",
        f"in the fastest segment ({w[('adaptive', fast)]['speed']:g} m/s) a slow-tuned run is "
        "not ok (diverged, growing, oscillating) or has stops",
        f"{slow_bad['not_ok']} of {slow_bad['n']} slow-tuned runs not ok "
        f"({', '.join(slow_bad['statuses'])}); most stops "
        f"{slow_bad['gate_stops'] + slow_bad['stop_and_go_cycles']}",
        slow_bad["not_ok"] > 0 or slow_bad["gate_stops"] + slow_bad["stop_and_go_cycles"] > 0,
        "a forced oscillation: the felt force's peak-to-peak in 1 s exceeds 0.1 ‖γ‖ (gait "
        "ripple × b_A); the node's loop stays linearly stable (report: exact limits of b_A)",
        "every slow-tuned run stays ok: the exact upper limit of b_A of the node's loop does "
        "not fall with b_H (report: exact limits of b_A)",
    )
    return claims
