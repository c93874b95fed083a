"""``aeroguide reproduce --subjects N``: the population study
(:mod:`aeroguide.experiments.population`), called by :mod:`aeroguide.cli.reproduce`.

Every arm of the reproduction for N subjects drawn from :mod:`aeroguide.realism.population`;
writes the files of :data:`aeroguide.experiments.report_files.POPULATION_FILES` into DIR, all
or nothing. The assumption variants and the animation are not run, ``--bag`` is refused. A bad
N exits 2 with the option, the value and the rule.

Examples
--------
>>> from typer.testing import CliRunner
>>> from aeroguide.cli import app
>>> r = CliRunner().invoke(app, ["reproduce", "--subjects", "0"])
>>> r.exit_code, "--subjects" in r.stderr and "whole number >= 1" in r.stderr
(2, True)
"""

from __future__ import annotations

from pathlib import Path

import typer

from aeroguide.cli.common import console, emit_summary, fail
from aeroguide.cli.outputs import WRITE_ERRORS, preflight, refuse

__all__ = ["reproduce_population", "subject_count"]

RULE = "must be a whole number >= 1 (subjects drawn from the population)"


def subject_count(value: str) -> int:
    """Parser of ``--subjects``: a whole number >= 1, else a usage error (exit 2) that names
    the option, the value and the rule."""
    try:
        n = int(str(value).strip())
    except ValueError:
        n = 0
    if n < 1 or str(n) != str(value).strip().lstrip("+"):
        raise typer.BadParameter(f"{value!r} {RULE}")
    return n


def reproduce_population(
    config,
    n_subjects: int,
    out: Path,
    *,
    json_out: bool,
    force: bool,
    allow_coarse_step: bool,
    bag: Path | None,
    engine=None,
) -> None:
    """Run the population study and write its outputs (see the module notes)."""
    from aeroguide.experiments.report_files import POPULATION_FILES

    if bag is not None:
        fail(
            [
                "aeroguide: error: --bag is not available with --subjects (a bag per run of a "
                "population); `aeroguide simulate --realistic --bag` records one run"
            ]
        )
    preflight("--out", out, files=POPULATION_FILES.values(), force=force)
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from aeroguide.cli.gating import refusal_lines
    from aeroguide.experiments.population import member_runs, run_population
    from aeroguide.experiments.population_report import write_population_outputs
    from aeroguide.experiments.reproduce import LAWS
    from aeroguide.realism.population import draw_members
    from aeroguide.sim.gating import RefusedScenarioError
    from aeroguide.sim.realistic import gate_runs

    step_keys = "--set dt=... (or control_dt), the runs' sim.dt"
    first = member_runs(config, draw_members(config.population_model, config.seed, [0]))[1]
    try:  # the first subject before any run; every chunk is gated again as it runs
        warnings = gate_runs(first, allow_unstable=True, allow_coarse_step=allow_coarse_step)
    except RefusedScenarioError as exc:
        fail(refusal_lines(exc, step_keys))
    warnings = [w for w in warnings if w.startswith("coarse step")]
    for w in warnings:
        typer.echo(f"aeroguide: warning: {w}", err=True)
    total = n_subjects * len(config.speeds) * len(LAWS)
    err = Console(stderr=True, highlight=False)
    with Progress(
        TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
        console=err, transient=True,
    ) as bar:  # fmt: skip
        task = bar.add_task(f"population of {n_subjects}", total=total + 1)
        try:
            pop = run_population(
                config,
                n_subjects,
                progress=lambda done, _: bar.update(task, completed=done),
                allow_coarse_step=allow_coarse_step,
                engine=engine,
            )
            bar.update(task, description="writing")
            paths, summary = write_population_outputs(pop, out, overwrite=force)
            bar.update(task, completed=total + 1)
        except RefusedScenarioError as exc:
            fail(refusal_lines(exc, step_keys))
        except WRITE_ERRORS as exc:
            refuse("--out", out, exc)
    summary["outputs"] = {k: str(p) for k, p in paths.items()}
    summary["warnings"].extend(warnings)
    emit_summary(summary, json_out, lambda: _print(summary, out))


def _print(summary: dict, out: Path) -> None:
    from rich.table import Table

    con = console()
    con.print(
        f"{summary['n_subjects']} subjects, {summary['n_runs']} runs simulated in "
        f"{summary['elapsed_s']:.2f} s (seed {summary['seed']})"
    )
    t = Table(title="the paper's claims across subjects")
    t.add_column("claim")
    t.add_column("holds for", no_wrap=True)
    t.add_column("95 % interval", no_wrap=True)
    t.add_column("on the means", no_wrap=True)
    for c in summary["claims"]:
        lo, hi = c["share_ci95"]
        t.add_row(
            c["claim"],
            f"{c['subjects_confirmed']}/{c['subjects']}",
            f"{100 * lo:.0f}–{100 * hi:.0f} %",
            "holds" if c["verdict"] == "confirmed" else "does not hold",
        )
    con.print(t)
    con.print(f"report: {out / 'report.md'}")
