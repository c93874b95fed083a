"""Output of ``aeroguide reproduce --subjects N``: the population study's tables, figures and
``report.md``.

:func:`write_population_outputs` writes the files of
:data:`aeroguide.experiments.report_files.POPULATION_FILES` into the target folder, all or
nothing, touching nothing else in it (:mod:`aeroguide.io.outdir`):

- ``results.csv``: one row per run (:data:`~aeroguide.experiments.population.RUN_COLUMNS`;
  ``unsettled`` joined by ``;``), in order subject → speed → law; the bytes depend on the
  settings and N only, not on the chunking;
- ``subjects.csv``: one row per subject, its traits and whether each claim holds for it;
- ``summary.json``: the summary also printed by ``--json`` (claims with the share of subjects
  and its 95 % interval, the distribution of each metric per arm, warnings);
- ``table1.csv``, ``table1.md``, ``figures/damping.png``: as the reproduction;
- ``figures/population_metrics.png``, ``figures/claim_shares.png``
  (:func:`~aeroguide.experiments.figures.fig_population_metrics`,
  :func:`~aeroguide.experiments.figures.fig_claim_shares`);
- ``report.md``.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path
from typing import Any

import numpy as np

from aeroguide.experiments import figures as F
from aeroguide.experiments.population import (
    CI_METHOD,
    RUN_COLUMNS,
    Population,
    claim_shares,
    subject_rows,
)
from aeroguide.experiments.report_files import POPULATION_FILES
from aeroguide.experiments.table import table1_csv, table1_markdown, table1_rows
from aeroguide.io.outdir import Staging
from aeroguide.realism.population import POPULATION_TRAITS

__all__ = [
    "DISTRIBUTION_KEYS",
    "distributions",
    "render_population_report",
    "results_csv",
    "summarize_population",
    "write_population_outputs",
]

DISTRIBUTION_KEYS = (
    "force_error_mean",
    "force_error_std",
    "cable_force_planar_mean",
    "human_speed_mean",
    "human_speed_std",
    "slack_fraction",
    "near_zero_force_fraction",
    "stop_and_go_cycles",
    "gate_stops",
)
"""Metrics whose distribution across subjects the summary gives per arm."""


def distributions(runs: list[dict]) -> list[dict]:
    """Per arm ``(controller, speed)``: ``n`` and, per metric of :data:`DISTRIBUTION_KEYS`, the
    mean, the 5th, 50th and 95th percentile across subjects and the share of subjects with a
    value > 0."""
    arms: dict = {}
    for r in runs:
        arms.setdefault((r["controller"], r["speed"]), []).append(r)
    out = []
    for (law, v), rs in sorted(arms.items()):
        d: dict[str, Any] = {"controller": law, "speed": v, "n": len(rs)}
        for k in DISTRIBUTION_KEYS:
            x = np.array([r[k] for r in rs], dtype=float)
            p5, p50, p95 = np.percentile(x, [5, 50, 95])
            d[k] = {"mean": float(x.mean()), "p5": float(p5), "median": float(p50),
                    "p95": float(p95), "share_positive": float(np.mean(x > 0))}  # fmt: skip
        out.append(d)
    return out


def _unsettled(runs: list[dict]) -> list[dict]:
    keys = ("controller", "speed", "subject", "unsettled")
    return [{k: r[k] for k in keys} for r in runs if r["unsettled"]]


def summarize_population(pop: Population) -> dict:
    """The summary of ``summary.json`` and ``--json``."""
    from aeroguide import __version__

    bad = _unsettled(pop.runs)
    warnings = []
    if bad:
        n_sub = len({r["subject"] for r in bad})
        warnings.append(
            f"unsettled: {len(bad)} of {len(pop.runs)} runs ({n_sub} of {pop.n_subjects} "
            "subjects) have metrics that still drift in the window (results.csv: unsettled)"
        )
    return {
        "warnings": warnings,
        "unsettled_runs": bad,
        "aeroguide_version": __version__,
        "seed": pop.config.seed,
        "n_subjects": pop.n_subjects,
        "n_runs": len(pop.runs),
        "elapsed_s": pop.elapsed,
        "chunk_subjects": pop.chunk,
        "engine": pop.engine,
        "ci_method": CI_METHOD,
        "claims": claim_shares(pop.runs, pop.config),
        "distributions": distributions(pop.runs),
        "table1": table1_rows(pop.config),
        "config": pop.config.model_dump(mode="json"),
    }


def _csv(rows: list[dict], columns) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(columns), lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ";".join(v) if isinstance(v, list) else v for k, v in r.items()})
    return buf.getvalue()


def results_csv(runs: list[dict]) -> str:
    """``results.csv`` text: header :data:`RUN_COLUMNS` and one line per run (floats as
    ``repr``, exact)."""
    return _csv(runs, RUN_COLUMNS)


def _pct(x: float) -> str:
    return f"{100 * x:.1f} %"


def _population_lines(pop: Population) -> list[str]:
    c = pop.config
    nominal = c.population
    med = {
        "pace": "1 × v̄_H",
        "m_h": f"{nominal.m_h:g} kg",
        "b_h": "‖γ_xy‖ / v̄_H",
        "tau_keep": f"{nominal.tau_keep:g} s",
        "reaction_delay": f"{nominal.reaction_delay:g} s",
        "f_perceive": f"{nominal.f_perceive:g} N",
        "tau_stop": f"{nominal.tau_stop:g} s",
        "stiffening": f"{nominal.stiffening:g}",
        "osc_ref": f"{nominal.osc_ref:g} N",
        "gait_ratio": f"{nominal.gait_ratio:g}",
        "step_frequency": f"{nominal.step_frequency_ref:g} Hz · √(v̄_H / {nominal.v_ref:g} m/s)",
    }
    rows = [f"| {t} | {med[t]} | {getattr(c.population_model, t):g} |" for t in POPULATION_TRAITS]
    return [
        "## Population",
        "",
        f"{pop.n_subjects} subjects drawn from the population model of "
        "`aeroguide.realism.population` (seed "
        f"{c.seed}; subject i from `SeedSequence(seed).spawn(N)[i]`): every trait is its "
        "median times a log-normal factor exp(σ z), independent between traits. Units, sources "
        "and assumptions: the module's docstring and docs/population.md. Change a spread with "
        "`--set population_model.<trait>=σ`, a median with `--set population.<field>=...`.",
        "",
        "| trait | median | σ of ln |",
        "|---|---|---|",
        *rows,
    ]


def _claim_rows(claims: list[dict]) -> list[str]:
    rows = [
        "| claim | criterion (per subject: on its runs; means: on the means over subjects) "
        "| holds on the means | subjects for which it holds | share [95 % interval] |",
        "|---|---|---|---|---|",
    ]
    for cl in claims:
        lo, hi = cl["share_ci95"]
        rows.append(
            f"| {cl['claim']} | {cl['criterion']} | {cl['verdict']} | "
            f"{cl['subjects_confirmed']} of {cl['subjects']} | "
            f"{_pct(cl['share'])} [{_pct(lo)}, {_pct(hi)}] |"
        )
    return rows


def _dist_rows(dists: list[dict]) -> list[str]:
    def cell(d):
        return f"{d['median']:.3g} [{d['p5']:.3g}, {d['p95']:.3g}]"

    rows = [
        "| law | v̄_H [m/s] | force error [N] | felt ‖f_c,xy‖ [N] | speed [m/s] | slack share "
        "| subjects with slack | near-zero felt force share | stop-and-go cycles | gate stops |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for a in dists:
        rows.append(
            f"| {a['controller']} | {a['speed']:g} | {cell(a['force_error_mean'])} | "
            f"{cell(a['cable_force_planar_mean'])} | {cell(a['human_speed_mean'])} | "
            f"{cell(a['slack_fraction'])} | {_pct(a['slack_fraction']['share_positive'])} | "
            f"{cell(a['near_zero_force_fraction'])} | {cell(a['stop_and_go_cycles'])} | "
            f"{cell(a['gate_stops'])} |"
        )
    return rows


def render_population_report(pop: Population, summary: dict, files: dict[str, str]) -> str:
    """``report.md`` of a population study."""
    c = pop.config
    n_bad = len(summary["unsettled_runs"])
    lines = [
        "# Population study of the experimental validation (Allenspach et al., RA-L 2022)",
        "",
        f"The paper's arms of the reproduction (Γ and Γ_H at v̄_H = "
        f"{', '.join(f'{v:g}' for v in c.speeds)} m/s, the gains of Table I, realistic sensing, "
        f"estimation and tracking, {c.duration:g} s runs, metrics over the last {c.window:g} s) "
        f"for each of {pop.n_subjects} subjects: {summary['n_runs']} runs in "
        f"{pop.elapsed:.1f} s. The paper had three subjects (`aeroguide reproduce` without "
        "`--subjects`). The adaptive arm and the changing walk of `aeroguide reproduce` are "
        "not run per subject.",
        "",
        *_population_lines(pop),
        "",
        "## Table I (tab:damping_summary)",
        "",
        table1_markdown(table1_rows(c)),
        "## The paper's claims across subjects",
        "",
        "A claim holds *for a subject* if its criterion holds on that subject's runs alone (as "
        "the reproduction applies it to the means over its three subjects). The share of "
        "subjects for which it holds has an exact (Clopper–Pearson) 95 % interval: the "
        "subjects are independent draws, so the interval covers the share in the modelled "
        "population, not in people (the population model is an assumption).",
        "",
        *_claim_rows(summary["claims"]),
        "",
        "## Figures",
        "",
    ]
    for key, title in (
        ("claim_shares", "Share of subjects for which each claim holds, with its 95 % interval"),
        ("population_metrics", "Distribution across subjects of the steady-state metrics per "
         "speed and law (boxes: quartiles; whiskers: 5th–95th percentile)"),
        ("damping", "Admittance damping against the limit 4 b_H (fig:damping)"),
    ):  # fmt: skip
        lines += [f"![{title}]({files[key]})", "", f"*{title}.*", ""]
    lines += [
        "## Steady-state metrics across subjects",
        "",
        "Median [5th, 95th percentile] over the subjects, one value per subject and arm.",
        "",
        *_dist_rows(summary["distributions"]),
        "",
        "## Convergence of the steady-state metrics",
        "",
        f"{n_bad} of {summary['n_runs']} runs have a metric that still drifts in the window "
        "(aeroguide.analysis.convergence; results.csv: `converged`, `unsettled`). Their numbers "
        "are kept and counted."
        if n_bad
        else f"All {summary['n_runs']} runs pass the drift test (aeroguide.analysis.convergence).",
        "",
        "## Limits",
        "",
        "- The population model (its medians, spreads and the independence of the traits) is "
        "an assumption, documented trait by trait; the shares are those of the modelled "
        "population.",
        "- The assumption variants of the reproduction (`--sensitivity`) are not run for a "
        "population; change one assumption with `--set` and run the population again.",
        "- The Γ_H arms above the sufficient bound b_A < 4 b_H run deliberately, as in the "
        "paper and in the reproduction.",
        "",
    ]
    return "\n".join(lines)


def write_population_outputs(
    pop: Population, out_dir: str | Path, *, overwrite: bool = False
) -> tuple[dict[str, Path], dict]:
    """Write every file of a population study into ``out_dir`` atomically; the paths and the
    summary. Raises as :func:`aeroguide.experiments.report.write_outputs`."""
    names = POPULATION_FILES
    with Staging(out_dir, files=names.values(), overwrite=overwrite) as st:
        summary = summarize_population(pop)
        F.fig_damping(pop.config).savefig(st.file(names["damping"]), dpi=110)
        F.fig_population_metrics(pop.runs, pop.config.speeds).savefig(
            st.file(names["population_metrics"]), dpi=110
        )
        F.fig_claim_shares(summary["claims"]).savefig(st.file(names["claim_shares"]), dpi=110)
        rows = table1_rows(pop.config)
        st.file(names["table1_csv"]).write_text(table1_csv(rows), encoding="utf-8")
        st.file(names["table1_md"]).write_text(table1_markdown(rows), encoding="utf-8")
        st.file(names["results_csv"]).write_text(results_csv(pop.runs), encoding="utf-8")
        subjects = subject_rows(pop)
        st.file(names["subjects_csv"]).write_text(
            _csv(subjects, list(subjects[0])), encoding="utf-8"
        )
        summary["outputs"] = dict(names)
        st.file(names["summary"]).write_text(_dumps(summary), encoding="utf-8")
        st.file(names["report"]).write_text(
            render_population_report(pop, summary, names), encoding="utf-8"
        )
    out = Path(out_dir)
    return {k: out / v for k, v in names.items()}, summary


def _dumps(obj: Any) -> str:
    from aeroguide.io.output import to_json_safe

    return json.dumps(to_json_safe(obj), indent=2, allow_nan=False, ensure_ascii=False) + "\n"
