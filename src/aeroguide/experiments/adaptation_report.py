"""The section of ``report.md`` on online adaptation of b_A (issue #11 item 5).

:func:`adaptation_summary` is what ``summary.json`` carries (``adaptation``: the claims of
:func:`aeroguide.experiments.claims.evaluate_adaptation_claims`, the per-speed comparison of
the arm ``gamma_h_adaptive`` with the hand-tuned Γ_H, and the changing walk per arm and
segment); :func:`adaptation_lines` renders it.
"""

from __future__ import annotations

import math

from aeroguide.experiments.claims import (
    ADAPT_FORCE_TOL,
    aggregate,
    evaluate_adaptation_claims,
    walk_aggregate,
)

__all__ = ["adaptation_lines", "adaptation_summary"]


def adaptation_summary(rep) -> dict | None:
    """``summary.json``'s ``adaptation`` block of a reproduction (None without adaptive arm)."""
    if rep.config.adaptation == "none":
        return None
    agg = aggregate(rep.runs)
    b_a = {}
    for r in rep.runs:
        if r["controller"] == "gamma_h_adaptive" and "b_a_final" in r:
            b_a.setdefault(r["speed"], []).append(r["b_a_final"])
    arms = []
    for v in sorted({v for (c, v) in agg if c == "gamma_h_adaptive"}):
        a, f = agg[("gamma_h_adaptive", v)], agg.get(("gamma_h", v), {})
        arms.append(
            {
                "speed": v,
                "b_a_hand_tuned": rep.config.b_a_gamma_h[list(rep.config.speeds).index(v)],
                "b_a_adapted_final": sum(b_a.get(v, [math.nan])) / max(1, len(b_a.get(v, []))),
                "force_error_hand_tuned": f.get("force_error_mean", math.nan),
                "force_error_adaptive": a["force_error_mean"],
                "force_error_std_hand_tuned": f.get("force_error_std", math.nan),
                "force_error_std_adaptive": a["force_error_std"],
                "gate_stops_adaptive": a.get("gate_stops", math.nan),
            }
        )
    walk = [{"arm": k[0], "segment": k[1], **v} for k, v in walk_aggregate(rep.walk).items()]
    return {
        "method": rep.config.adaptation,
        "tolerance": ADAPT_FORCE_TOL,
        "claims": evaluate_adaptation_claims(rep.runs, rep.walk),
        "arms": arms,
        "walk": walk,
        "walk_elapsed_s": rep.walk_elapsed,
    }


def _f(x: float, d: int = 3) -> str:
    return "—" if x is None or not math.isfinite(x) else f"{x:.{d}f}"


def adaptation_lines(rep, summary: dict) -> list[str]:
    """The report's section (empty without the ``adaptation`` block)."""
    ad = summary.get("adaptation")
    if not ad:
        return []
    c = rep.config
    lines = [
        "## Online adaptation of b_A (issue #11)",
        "",
        f'Arm `gamma_h_adaptive`: Γ_H with `controller.adaptation = "{ad["method"]}"` '
        f"(aeroguide.runtime.adaptation, default `[adaptive]` settings), robot.b_a = "
        f"{c.adaptive_b_a:g} kg/s at every speed (vertical B_A, cap of the fallback): no hand "
        "tuning. Same subjects, speeds, sensor noise and realism as the other arms.",
        "",
        "| v̄_H [m/s] | hand-tuned b_A [kg/s] | adapted b_A at the end [kg/s] | force error "
        "hand-tuned [N] | force error adaptive [N] | std hand-tuned / adaptive [N] |",
        "|---|---|---|---|---|---|",
    ]
    for a in ad["arms"]:
        lines.append(
            f"| {a['speed']:g} | {a['b_a_hand_tuned']:g} | {_f(a['b_a_adapted_final'], 0)} | "
            f"{_f(a['force_error_hand_tuned'])} | {_f(a['force_error_adaptive'])} | "
            f"{_f(a['force_error_std_hand_tuned'])} / {_f(a['force_error_std_adaptive'])} |"
        )
    if ad["walk"]:
        sp = " → ".join(f"{v:g}" for v in c.changing_speeds)
        lines += [
            "",
            f"Changing walk ({sp} m/s, {c.changing_segment:g} s per segment, the subject's own "
            "speed schedule `realism.Subject.speed_steps` with b_H = ‖γ‖/v̄ per segment; "
            f"metrics over the last {c.changing_window:g} s of each segment, stops and status "
            "over the whole segment; mean over subjects, status and stops the worst; "
            f"simulated in {ad['walk_elapsed_s']:.2f} s):",
            "",
            "| arm | segment | v̄_H [m/s] | b_H [kg/s] | b_A [kg/s] | force error [N] | "
            "std [N] | peak 3 s mean [N] | speed [m/s] | speed settles [s] | "
            "b̂_H within 10 % [s] | status | slack | stops |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        note = (
            '(— in "b̂_H within 10 %": the estimate did not come within 10 % of the '
            "subject's b_H in the segment, or the arm has no estimate.)"
        )
        for w in ad["walk"]:
            lines.append(
                f"| {w['arm']} | {w['segment']} | {w['speed']:g} | {_f(w['b_h'], 1)} | "
                f"{_f(w['b_a_mean'], 0)} | {_f(w['force_error_mean'])} | "
                f"{_f(w['force_error_std'])} | {_f(w['force_error_peak'])} | "
                f"{_f(w['human_speed_mean'])} | {_f(w['speed_settling_s'], 1)} | "
                f"{_f(w['b_h_reconverge_s'], 1)} | {', '.join(w['statuses'])} "
                f"({w['not_ok']} not ok) | {_f(w['slack_fraction'])} | "
                f"{w['gate_stops'] + w['stop_and_go_cycles']} |"
            )
        lines += ["", note]
    lines += [
        "",
        f'Claims (tolerance of "no worse": {100 * ad["tolerance"]:g} % of the fixed gain\'s '
        "force error):",
        "",
        "| claim | criterion | measured | verdict | why |",
        "|---|---|---|---|---|",
    ]
    for cl in ad["claims"]:
        lines.append(
            f"| {cl['claim']} | {cl['criterion']} | {cl['measured']} | **{cl['verdict']}** | "
            f"{cl['reason']} |"
        )
    lines += ["", *_what_it_buys(rep, summary)]
    return lines


def _what_it_buys(rep, summary: dict) -> list[str]:
    """The section's conclusion, from the measured numbers of this run."""
    c = rep.config
    verdict = {cl["id"]: cl["verdict"] == "confirmed" for cl in summary["adaptation"]["claims"]}
    lim = [r["max_stable_b_a"] for r in summary.get("b_a_tuning", [])
           if r.get("law") == "gamma_h"]  # fmt: skip
    out = []
    if lim:
        top = (
            "stable up to the cap"
            if any(x is None for x in lim)
            else (
                f"stable up to b_A = {min(lim):.0f} kg/s"
                if round(min(lim)) == round(max(lim))
                else f"stable up to b_A = {min(lim):.0f}–{max(lim):.0f} kg/s"
            )
        )
        out.append(
            f"- Stability: the node's sampled loop with this realism is {top} at Table I's "
            f"b_H (exact limits above), far above the slow-tuned {max(c.b_a_gamma_h):g} kg/s: "
            "a fixed gain tuned for the slow walk does not become linearly unstable when the "
            "human speeds up. What it does show at the fast speed is a larger force error and "
            "ripple"
            + (", which the stability map's check calls oscillating or growing in some runs"
               if verdict.get("walk_slow_tuned_fails_fast") else "")
            + "; the isotropic gain's vertical entry causes it (docs/adaptation.md)."
        )  # fmt: skip
    walk = summary["adaptation"]["walk"]
    if walk:
        e = {(w["arm"], w["segment"]): w["force_error_mean"] for w in walk}
        segs = sorted({w["segment"] for w in walk})
        lower = all(e[("fast_tuned", s)] < e[("slow_tuned", s)] for s in segs)
        out.append(
            "- Force error: the fast-tuned (lower) isotropic fixed gain has "
            + ("the lower force error in every segment, the slow walk included." if lower
               else "not the lower force error in every segment.")
        )  # fmt: skip
    ok = verdict.get("adaptive_no_worse_than_tuned") and verdict.get(
        "walk_adaptive_no_worse_than_best_fixed", True
    )
    calm = verdict.get("adaptive_taut_no_stops") and verdict.get("walk_adaptive_stable", True)
    out.append(
        "- Adaptation: no hand tuning; "
        + ("no instability, oscillation, slack or stop in any run; " if calm else
           "NOT free of instability, oscillation, slack or stops (claims above); ")
        + ("its force error is within the tolerance of the isotropic fixed gains everywhere. "
           if ok else "its force error is NOT within the tolerance of the isotropic fixed "
           "gains everywhere (claims above). ")
        + f"Its vertical B_A is robot.b_a = {c.adaptive_b_a:g} kg/s (adaptation sets the "
        "planar one), while the fixed arms damp the vertical with their planar b_A: a higher "
        "vertical B_A raises the planar force error, a higher planar one lowers it, and a fixed "
        "anisotropic gain (planar 180, vertical 32 kg/s) beats adaptation at every speed "
        "(docs/adaptation.md, measured)."
    )  # fmt: skip
    return out
