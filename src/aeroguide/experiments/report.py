"""Output of ``aeroguide reproduce``: results, Table I, figures, animation and ``report.md``.

:func:`write_outputs` writes the files below (:func:`output_names`) into the target folder, all
or nothing, and touches nothing else in it (:mod:`aeroguide.io.outdir`): files of these
names from an earlier run are replaced only with ``overwrite=True`` (``--force``). Files:

- ``results.json``: list of runs (``controller``, ``speed``, ``subject``, gains, seed and the
  metrics of :data:`aeroguide.sim.realistic_result.REALISTIC_METRIC_NAMES`, ``converged``
  and ``unsettled``, the drift test of :mod:`aeroguide.analysis.convergence`);
- ``summary.json``: the summary also printed by ``--json`` (claims, aggregates, sensitivity,
  ``unsettled_runs`` and ``warnings``);
- ``table1.csv``, ``table1.md``: Table ``tab:damping_summary`` (:mod:`~.table`);
- ``figures/damping.png``, ``figures/time_force_vel.png``, ``figures/all_force_vel.png``,
  ``figures/top_side_view.gif`` and, with ``imageio-ffmpeg``, ``.mp4`` (:mod:`~.figures`);
- ``report.md``: everything side by side with the paper's claims and a verdict per claim,
  and the exact limits of b_A at Table I's speeds (:mod:`~.tuning`; also ``summary.json``'s
  ``b_a_tuning``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from aeroguide.experiments import figures as F
from aeroguide.experiments.adaptation_report import adaptation_lines, adaptation_summary
from aeroguide.experiments.claims import aggregate, evaluate_claims
from aeroguide.experiments.report_files import FIGURES, output_names
from aeroguide.experiments.reproduce import ReproduceConfig, Reproduction, run_reproduction
from aeroguide.experiments.table import b_a_limits, table1_csv, table1_markdown, table1_rows
from aeroguide.experiments.tuning import tuning_lines, tuning_rows
from aeroguide.io.outdir import Staging

__all__ = [
    "SENSITIVITY_CASES",
    "output_names",
    "render_report",
    "run_sensitivity",
    "summarize",
    "write_outputs",
]

SENSITIVITY_CASES: tuple[tuple[str, str, dict[str, Any]], ...] = (
    (
        "paper_model",
        "ideal sensing, estimator and tracking, passive mass–damper subjects b_H = ‖γ‖/v̄ "
        "(the paper's model: Theorems 2 and 5)",
        {
            "subjects": "passive",
            "realism.sensing.mode": "ideal",
            "realism.estimator.method": "measured",
            "realism.tracking.mode": "ideal",
        },
    ),
    ("tracking_1hz", "vehicle tracking bandwidth 1 Hz instead of 4 Hz",
     {"realism.tracking.omega_n": 2.0 * math.pi}),
    ("strict_speed_keeping", "subjects keep the instructed speed 5× more strictly "
     "(τ_keep = 0.3 s)", {"population.tau_keep": 0.3}),
    ("hesitant_subjects", "subjects stop below 1.0 N of felt force and walk again above "
     "1.5 N (instead of 0.3 / 0.8 N)",
     {"population.f_perceive": 1.0, "population.f_follow": 1.5}),
    ("no_gait_ripple", "no gait ripple of the handle velocity (α = 0)",
     {"population.gait_ratio": 0.0}),
    ("estimator_fd", "finite-difference velocity estimate (τ = 50 ms) instead of SG",
     {"realism.estimator.method": "finite_difference"}),
    ("estimator_kalman", "constant-velocity Kalman filter instead of SG",
     {"realism.estimator.method": "kalman"}),
    ("from_rest", "the robot starts straight above the standing subject (vertical cable, as "
     "`aeroguide simulate`) instead of at the steady-state cable angle", {"start": "rest"}),
)  # fmt: skip
"""Variants run by default next to the reproduction: ``(name, description, updates)``."""


def _above_bound_note(config: ReproduceConfig) -> list[str]:
    """The report's disclosure of the Γ_H arms above the sufficient bound b_A < 4 b_H."""
    over = [(v, b, lim) for v, (b, lim) in b_a_limits(config).items() if b >= lim]
    if not over:
        return []
    arms = ", ".join(f"b_A = {b:g} ≥ 4 b_H = {lim:g} kg/s at {v:g} m/s" for v, b, lim in over)
    return [
        f"- Γ_H with {arms} does not satisfy the sufficient stability bound b_A < 4 b_H "
        "(Theorem thm:stability:velFeedback:diagonalDamping), and neither do the paper's own "
        "gains; the reproduction runs these arms deliberately (`allow_unstable=True`, "
        "`--allow-unstable` for `aeroguide simulate`), which the simulators refuse otherwise."
    ]


def _claims(rep: Reproduction) -> list[dict]:
    return evaluate_claims(rep.runs, rep.config.gamma_xy, b_a_limits(rep.config))


def run_sensitivity(
    config: ReproduceConfig, cases=SENSITIVITY_CASES, *, allow_coarse_step: bool = False
) -> list[dict]:
    """Run each variant of ``cases`` and return its aggregates and claim verdicts (the
    paper's two laws: no adaptive arm, no changing walk)."""
    out = []
    for name, description, updates in cases:
        cfg = config.with_updates({**updates, "adaptation": "none"})
        rep = run_reproduction(cfg, allow_coarse_step=allow_coarse_step)
        agg = aggregate(rep.runs)
        out.append(
            {
                "name": name,
                "description": description,
                "updates": updates,
                "aggregate": [{"controller": k[0], "speed": k[1], **v} for k, v in agg.items()],
                "verdicts": {c["id"]: c["verdict"] for c in _claims(rep)},
                "unsettled_runs": _unsettled(rep.runs),
                "elapsed": rep.elapsed,
            }
        )
    return out


def _unsettled(runs: list[dict]) -> list[dict]:
    keys = ("controller", "speed", "subject", "unsettled")
    return [{k: r[k] for k in keys} for r in runs if r.get("unsettled")]


def _warnings(runs: list[dict], sensitivity: list[dict]) -> list[str]:
    out = []
    if bad := _unsettled(runs):
        out.append(
            f"unsettled: {len(bad)} of {len(runs)} runs have metrics that still drift in the "
            "window (results.json: unsettled; report.md: Convergence)"
        )
    for case in sensitivity:
        if case.get("unsettled_runs"):
            out.append(
                f"unsettled: variant {case['name']}: {len(case['unsettled_runs'])} of "
                f"{len(runs)} runs"
            )
    return out


def _start_taus(config: ReproduceConfig) -> list[tuple[float, float]]:
    """(b_A, τ) of Γ_H per speed (:mod:`aeroguide.analysis.settling`)."""
    from aeroguide.analysis.settling import settling_estimate

    base = config.base_scenario().with_updates({"controller.law": "gamma_h"})
    return [
        (b, settling_estimate(base.with_updates({"robot.b_a": b})).tau) for b in config.b_a_gamma_h
    ]


def summarize(rep: Reproduction, sensitivity: list[dict] | None = None) -> dict:
    """The summary of ``summary.json`` and ``--json``."""
    from aeroguide import __version__

    agg = aggregate(rep.runs)
    return {
        "warnings": _warnings(rep.runs, sensitivity or []),
        "unsettled_runs": _unsettled(rep.runs),
        "aeroguide_version": __version__,
        "seed": rep.config.seed,
        "n_runs": len(rep.runs),
        "elapsed_s": rep.elapsed,
        "estimator_delay_s": rep.estimator_delay,
        "claims": _claims(rep),
        "aggregate": [{"controller": k[0], "speed": k[1], **v} for k, v in agg.items()],
        "table1": table1_rows(rep.config),
        "sensitivity": sensitivity or [],
        "adaptation": adaptation_summary(rep),
        "config": rep.config.model_dump(mode="json"),
    }


def _row(a: dict) -> str:
    return (
        f"{a['force_error_mean']:.3f} ± {a['force_error_std']:.3f} | "
        f"{a['cable_force_planar_mean']:.3f} | {a['human_speed_mean']:.3f} ± "
        f"{a['human_speed_std']:.3f} | {a['slack_fraction']:.3f} | "
        f"{a['near_zero_force_fraction']:.3f} | {a['stop_and_go_cycles']:.1f} | "
        f"{a.get('gate_stops', float('nan')):.1f}"
    )


def _errs(rows: list[dict]) -> str:
    return ", ".join(f"{a['force_error_mean']:.3f}" for a in rows)


def render_report(rep: Reproduction, summary: dict, files: dict[str, str]) -> str:
    """``report.md``: setup, Table I, figures, claims with verdicts, aggregates, sensitivity."""
    c = rep.config
    rz = c.realism
    lines = [
        "# Reproduction of the experimental validation (Allenspach et al., RA-L 2022)",
        "",
        f"{len(rep.runs)} simulated runs: {c.n_subjects} subjects × {len(c.speeds)} instructed "
        f"speeds ({', '.join(f'{v:g}' for v in c.speeds)} m/s) × laws Γ and Γ_H; "
        f"‖γ_xy‖ = {c.gamma_xy:g} N, M_A = {c.M_a:g} kg, b_A = {c.b_a_gamma:g} kg/s for Γ and "
        f"{' / '.join(f'{b:g}' for b in c.b_a_gamma_h)} kg/s for Γ_H, rest length {c.l_c:g} m, "
        f"k_c = {c.scenario.cable.k_c:g} N/m. Each run lasts {c.duration:g} s; the metrics "
        f"are over the last {c.window:g} s (steady-state window). Seed {c.seed}; simulated in "
        f"{rep.elapsed:.2f} s (wall time, including any first-run compilation).",
        "",
        f"Sensing: {rz.sensing.mode}; force {rz.sensing.force.rate:g} Hz, handle "
        f"{rz.sensing.handle.rate:g} Hz, robot pose {rz.sensing.robot.rate:g} Hz. Human "
        f"velocity: {rz.estimator.summary()}; delay of the estimate behind the true velocity "
        f"{1000 * rep.estimator_delay:.1f} ms (estimator group delay at 0 Hz plus handle "
        f"latency). Tracking: {rz.tracking.mode}, ω_n = {rz.tracking.omega_n / (2 * math.pi):g} "
        f"Hz, ζ = {rz.tracking.zeta:g}. Subjects: {c.subjects} (aeroguide.realism.subject).",
        "",
        "## Table I (tab:damping_summary)",
        "",
        table1_markdown(table1_rows(c)),
        "## Figures",
        "",
    ]
    for key, title in (
        ("damping", "Admittance damping against the limit 4 b_H (fig:damping)"),
        ("time_force_vel", "Force error and human speed in the window, mean ± std over "
         "subjects (fig:time_force_vel)"),
        ("all_force_vel", "Per-run means with 0.125 × std bars and linear fits "
         "(fig:all_force_vel)"),
        ("animation", "Top and side view of Γ and Γ_H for one subject at the highest speed, "
         "time-compressed"),
    ):  # fmt: skip
        if key in files:
            lines += [f"![{title}]({files[key]})", "", f"*{title}.*", ""]
    lines += [
        "## The paper's claims against the simulation",
        "",
        "| claim | source | criterion | measured | verdict | why |",
        "|---|---|---|---|---|---|",
    ]
    for cl in summary["claims"]:
        lines.append(
            f"| {cl['claim']} | {cl['source']} | {cl['criterion']} | {cl['measured']} | "
            f"**{cl['verdict']}** | {cl['reason']} |"
        )
    lines += [
        "",
        "## Steady-state metrics (mean over subjects)",
        "",
        "| law | v̄_H [m/s] | force error [N] | felt ‖f_c,xy‖ [N] | speed [m/s] | slack share "
        "| near-zero share | stop-and-go cycles | gate stops |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for a in summary["aggregate"]:
        lines.append(f"| {a['controller']} | {a['speed']:g} | {_row(a)} |")
    if summary["sensitivity"]:
        lines += [
            "",
            "## Sensitivity to the assumptions",
            "",
            "Each variant reruns all runs with one assumption changed (`--set` can change any).",
            "",
            "| variant | change | Γ force error per speed [N] | Γ_H force error per speed [N] "
            "| Γ at top speed: slack share, speed std [m/s], stop-and-go cycles "
            "| claims not confirmed | runs unsettled |",
            "|---|---|---|---|---|---|---|",
        ]
        for case in summary["sensitivity"]:
            ag = case["aggregate"]
            eg = [a for a in ag if a["controller"] == "gamma"]
            eh = [a for a in ag if a["controller"] == "gamma_h"]
            failed = [k for k, v in case["verdicts"].items() if v != "confirmed"]
            lines.append(
                f"| {case['name']} | {case['description']} | "
                f"{_errs(eg)} | {_errs(eh)} | "
                f"{eg[-1]['slack_fraction']:.3f}, {eg[-1]['human_speed_std']:.3f}, "
                f"{eg[-1]['stop_and_go_cycles']:.1f} | {', '.join(failed) or '—'} | "
                f"{len(case.get('unsettled_runs', []))} of {len(rep.runs)} |"
            )
        lines += _from_rest_lines(rep, summary["sensitivity"])
    if "b_a_tuning" in summary:
        lines += ["", *tuning_lines(summary["b_a_tuning"], rep.config)]
    lines += ["", *adaptation_lines(rep, summary)]
    lines += ["", *_convergence_lines(rep, summary)]
    lines += [
        "",
        "## Assumptions and limits",
        "",
        _start_line(rep.config),
        "- The paper gives the sensor rates, ‖γ_xy‖, M_A, the b_A values and the rest length; "
        "sensor noise, biases and latencies, the estimator window and order, the tracking "
        "bandwidth and limits, the cable stiffness and every subject trait are assumptions "
        "documented in `aeroguide.realism` and `aeroguide.params`.",
        "- The MPC is replaced by a second-order tracking model with velocity feed-forward; "
        "with a tracking bandwidth below the cable–admittance mode √(k_c/M_A) the Γ loop "
        "bounces (see variant `tracking_1hz`).",
        "- The subject model is built from the paper's description (mass–damper, gait ripple, "
        "speed keeping along the felt force, reaction delay, stiffening and slowing when the "
        "force oscillates, a stop/go decision with hysteresis). It was not tuned to reproduce "
        "the claims.",
        "- Under Γ the steady felt force is γ − b_A v (eqn:cableForce_posCtrlSat): it reaches "
        "zero only above γ/b_A = 0.23 m/s. Stop-and-go therefore needs subjects that stop at a "
        "felt force above γ − b_A v̄ (variant `hesitant_subjects` shows the resulting "
        "slow-and-go), or speed oscillations large enough to slacken the cable.",
        "- Human speed and force error are computed on the true handle velocity and the true "
        "cable force; the controller only sees measurements and estimates.",
        *_above_bound_note(rep.config),
        "",
    ]
    return "\n".join(lines)


def _convergence_lines(rep: Reproduction, summary: dict) -> list[str]:
    from aeroguide.analysis.convergence import RTOL

    bad = summary["unsettled_runs"]
    head = [
        "## Convergence of the steady-state metrics",
        "",
        f"Each metric is checked for drift over its window (aeroguide.analysis.convergence: "
        f"the line fitted to 10 block values may change by at most {100 * RTOL:g} % of the "
        "metric's scale over the window, unless the change is within 3 standard errors of "
        "the blocks' scatter; the gait ripple is averaged out over its period first). The "
        f"window starts after a warm-up of {rep.config.duration - rep.config.window:g} s: the "
        "subjects start from standing and their oral pace feedback brings the average speed "
        "to the instructed one with time constants of about 15–35 s (aeroguide.realism.subject).",
        "",
    ]
    if not bad:
        return [*head, f"All {len(rep.runs)} runs pass."]
    rows = [f"| {r['controller']} | {r['speed']:g} | {r['subject']} | "
            f"{', '.join(r['unsettled'])} |" for r in bad]  # fmt: skip
    return [
        *head,
        f"**{len(bad)} of {len(rep.runs)} runs do not pass**: their window means still move "
        "(mostly the speed, still corrected by the subjects' oral pace feedback, an integral "
        f"action with τ_oral = {rep.config.population.tau_oral} s). Their numbers are kept; a "
        "longer warm-up (a larger `duration` at the same `window`) settles them.",
        "",
        "| law | v̄_H [m/s] | subject | unsettled metrics |",
        "|---|---|---|---|",
        *rows,
    ]


def _start_line(config: ReproduceConfig) -> str:
    pairs = _start_taus(config)
    taus = ", ".join(f"{t:.0f} s at b_A = {b:g} kg/s" for b, t in pairs)
    warm, slow = config.duration - config.window, max(t for _, t in pairs)
    if config.start == "rest":
        return (
            "- Initial state: the robot starts straight above the standing subject (vertical "
            f"cable). Under Γ_H the cable then inclines with time constants of {taus} "
            "(b_A ‖l_c‖ / ‖f_c‖, aeroguide.analysis.settling)."
        )
    angle = math.degrees(math.atan2(config.gamma_xy, config.scenario.controller.f_z))
    return (
        f"- Initial state: the robot starts at the steady-state cable angle, {angle:.1f}° from "
        f"the vertical (taut cable with f_c = γ = [{config.gamma_xy:g}, 0, "
        f"{config.scenario.controller.f_z:g}] N, eqn:cableForce_posCtrlHVelSat, "
        "ReproduceConfig.base_scenario), not at rest below a vertical cable: from rest, Γ_H "
        f"would incline the cable with time constants of {taus} (b_A ‖l_c‖ / ‖f_c‖, "
        f"aeroguide.analysis.settling): after the {warm:g} s warm-up, e^(−{warm:g}/{slow:.0f})"
        f" ≈ {100 * math.exp(-warm / slow):.0f} % of that start-up would be left. Variant "
        "`from_rest` shows the effect."
    )


def _from_rest_lines(rep: Reproduction, sensitivity: list[dict]) -> list[str]:
    case = next((c for c in sensitivity if c["name"] == "from_rest"), None)
    if case is None or rep.config.start == "rest":
        return []
    eh = [a for a in case["aggregate"] if a["controller"] == "gamma_h"]
    felt = ", ".join(f"{a['cable_force_planar_mean']:.2f}" for a in eh)
    n_bad = len(case["unsettled_runs"])
    return [
        "",
        f"Variant `from_rest`: starting below a vertical cable, Γ_H's felt force per speed is "
        f"{felt} N against {rep.config.gamma_xy:g} N (eqn:cableForce_posCtrlHVelSat) and "
        f"{n_bad} of {len(rep.runs)} runs fail the convergence check: with the paper's large "
        "b_A the cable is still inclining during the window, so this variant measures the "
        "start-up, not the steady state the claims are about. The main runs avoid it by "
        "starting at the steady-state cable angle (see the assumptions).",
    ]


def write_outputs(
    rep: Reproduction,
    out_dir: str | Path,
    sensitivity: list[dict] | None = None,
    animation: bool = True,
    *,
    overwrite: bool = False,
) -> tuple[dict[str, Path], dict]:
    """Write every output file into ``out_dir`` atomically; return the paths and the summary.

    Other files in ``out_dir`` are left alone; files of the names of :func:`output_names` are
    replaced only with ``overwrite``.

    Raises
    ------
    aeroguide.io.outdir.OutputPathError
        A file in the way of the folder, or files of these names without ``overwrite``.
    OSError
        On any write error (then nothing is left behind).
    """
    names = output_names(animation)
    rel = {k: v for k, v in names.items() if k in FIGURES}
    with Staging(out_dir, files=names.values(), overwrite=overwrite) as st:
        F.fig_damping(rep.config).savefig(st.file(rel["damping"]), dpi=110)
        F.fig_time_force_vel(rep).savefig(st.file(rel["time_force_vel"]), dpi=110)
        F.fig_all_force_vel(rep).savefig(st.file(rel["all_force_vel"]), dpi=110)
        if animation:  # figures/top_side_view.gif (and .mp4 with imageio-ffmpeg)
            for key, write in F.animation_writers(rep).items():
                with open(st.file(rel[key]), "wb") as f:
                    write(f)
        summary = summarize(rep, sensitivity)
        summary["b_a_tuning"] = tuning_rows(rep.config)
        rows = table1_rows(rep.config)
        st.file("table1.csv").write_text(table1_csv(rows), encoding="utf-8")
        st.file("table1.md").write_text(table1_markdown(rows), encoding="utf-8")
        st.file("results.json").write_text(_dumps(rep.runs), encoding="utf-8")
        summary["outputs"] = names
        st.file("summary.json").write_text(_dumps(summary), encoding="utf-8")
        st.file("report.md").write_text(render_report(rep, summary, rel), encoding="utf-8")
    out = Path(out_dir)
    return {k: out / v for k, v in names.items()}, summary


def _dumps(obj: Any) -> str:
    from aeroguide.io.output import to_json_safe

    return json.dumps(to_json_safe(obj), indent=2, allow_nan=False, ensure_ascii=False) + "\n"
