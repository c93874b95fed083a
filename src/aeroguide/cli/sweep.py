"""``aeroguide sweep``: simulate a grid of scenarios in one batch and put every steady-state
metric next to the theorem's prediction (:mod:`aeroguide.experiments.sweep`).

Each ``--axis KEY=VALUES`` adds one dimension: ``human.b_h=10:60:6`` (6 values from 10 to 60),
``robot.b_a=[13, 60]`` (a TOML array) or ``controller.law=gamma,gamma_h``. Members that fail a
stability condition of the paper are refused unless ``--allow-unstable``, members whose step is
too coarse (:mod:`aeroguide.analysis.step_size`) unless ``--allow-coarse-step`` (then a
warning). ``--realistic`` runs the members with the scenario's ``[realism]`` (sensors,
estimator, tracking, subject) and takes ``realism.*`` and ``realism.subject.*`` keys as axes
too, ``--seeds N`` repeating each grid point with N spawned noise seeds
(:mod:`aeroguide.experiments.sweep_realistic`). Registered on
:data:`aeroguide.cli.app` by :func:`register`.

Examples
--------
>>> from typer.testing import CliRunner
>>> from aeroguide.cli import app
>>> r = CliRunner().invoke(app, ["sweep", "--axis", "human.b_h=0:10:3"])
>>> r.exit_code, "human.b_h" in r.stderr
(2, True)
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any

import typer

from aeroguide.cli.common import console, fail, fmt, load
from aeroguide.cli.engine import (
    ChunkOpt,
    EngineOpt,
    SchedulerOpt,
    WorkersOpt,
    engine_from,
    progress_bar,
)
from aeroguide.cli.options import (
    JsonOpt,
    ScenarioArg,
    SetOpt,
    allow_coarse_step_opt,
    allow_unstable_opt,
    force_opt,
    out_dir_opt,
)
from aeroguide.cli.outputs import WRITE_ERRORS, preflight, refuse
from aeroguide.cli.settled import UNSETTLED_MARK, unsettled_warning

__all__ = ["register", "sweep"]

OutOpt = out_dir_opt("Write sweep.csv and sweep.json into DIR.")
AllowUnstableOpt = allow_unstable_opt(
    "Simulate members that fail a stability condition of the paper."
)
ForceOpt = force_opt(
    "Replace sweep.csv, sweep.json and sweep.png in the --out folder left by an earlier run; "
    "nothing else is touched."
)
AllowCoarseStepOpt = allow_coarse_step_opt(
    "Simulate members whose sim.dt or sim.control_dt is too coarse for their fastest modes "
    "(reported as a warning)."
)

SHOWN_ROWS = 20
"""Rows printed in the summary table (all of them go to ``sweep.csv``)."""


def sweep(
    axis: Annotated[
        list[str],
        typer.Option(
            "--axis",
            "-a",
            metavar="KEY=VALUES",
            help="A sweep dimension, repeatable: KEY=START:STOP:COUNT, a TOML array "
            "KEY=\\[v1, v2] or KEY=v1,v2; realism.* and realism.subject.* keys with "
            "--realistic.",
            show_default=False,
        ),
    ],
    scenario_file: ScenarioArg = None,
    set_: SetOpt = None,
    realistic: Annotated[
        bool,
        typer.Option(
            "--realistic",
            help="Simulate with the scenario's \\[realism] (sensors, estimator, tracking, "
            "subject), as simulate --realistic, all members in batches.",
        ),
    ] = False,
    seeds: Annotated[
        int | None,
        typer.Option(
            "--seeds",
            metavar="N",
            help="--realistic: run each grid point with N noise seeds spawned from "
            "sim.seed (a sim.seed column); default: all at sim.seed.",
            show_default=False,
        ),
    ] = None,
    json_out: JsonOpt = False,
    out: OutOpt = None,
    allow_unstable: AllowUnstableOpt = False,
    allow_coarse_step: AllowCoarseStepOpt = False,
    plot: Annotated[
        str | None,
        typer.Option(
            "--plot",
            metavar="METRIC",
            help="Also write sweep.png (needs --out): METRIC, simulated and predicted, over "
            "one or two numeric axes, e.g. cable_force_planar_mean.",
            show_default=False,
        ),
    ] = None,
    force: ForceOpt = False,
    engine: EngineOpt = "local",
    scheduler: SchedulerOpt = None,
    workers: WorkersOpt = None,
    chunk: ChunkOpt = None,
) -> None:
    """Simulate every combination of the axes over a scenario, with the predicted values."""
    from pydantic import ValidationError

    from aeroguide.cli.gating import refusal_lines
    from aeroguide.experiments.sweep import check_plot_metric, run_sweep, write_sweep
    from aeroguide.experiments.sweep_realistic import check_axes, run_realistic_sweep
    from aeroguide.io.scenario_file import parse_axis
    from aeroguide.io.validation_errors import format_validation_error
    from aeroguide.sim.gating import RefusedScenarioError

    if plot is not None and out is None:
        fail(["aeroguide: error: --plot needs --out DIR (the figure is written as sweep.png)"])
    try:
        if plot is not None:
            check_plot_metric(plot)  # before the work
    except ValueError as exc:
        fail([f"aeroguide: error: --plot {plot}: {exc}"])
    if seeds is not None and (not realistic or seeds < 1):
        why = (
            "must be >= 1" if realistic else "only with --realistic (the ideal runs draw no noise)"
        )
        fail([f"aeroguide: error: --seeds {seeds}: {why}"])
    if seeds is not None and plot is not None:
        fail([f"aeroguide: error: --plot {plot}: not with --seeds (replicates are no plot axis)"])
    where = engine_from("sweep", engine, scheduler, workers, chunk)
    settings = None
    if realistic:
        from aeroguide.cli.realistic import load_realistic

        loaded = load_realistic(scenario_file, set_)
        base, settings = loaded.scenario, loaded.realism
    else:
        base = load(scenario_file, set_, realism_note="sweep --realistic")
    if out is not None:
        names = ["sweep.csv", *(["sweep.png"] if plot is not None else []), "sweep.json"]
        preflight("--out", out, files=names, force=force)
    axes: dict[str, list[Any]] = {}
    for text in axis:
        try:
            key, values = parse_axis(text)
        except ValueError as exc:
            fail([f"aeroguide: error: {exc}"])
        if key in axes:
            fail([f"aeroguide: error: --axis {text!r}: {key} is already an axis"])
        axes[key] = values
    try:
        check_axes(axes, realistic=realistic)
        opts = dict(allow_unstable=allow_unstable, allow_coarse_step=allow_coarse_step)
        with progress_bar("sweep", where.name == "dask" and not json_out) as progress:
            if realistic:
                result = run_realistic_sweep(
                    base, settings, axes, seeds=seeds, engine=where, progress=progress, **opts
                )
            else:
                result = run_sweep(base, axes, engine=where, progress=progress, **opts)
    except ValidationError as exc:
        lines = format_validation_error(exc)
        fail(["aeroguide: error: invalid sweep member:", *(f"  {line}" for line in lines)])
    except RefusedScenarioError as exc:
        fail(refusal_lines(exc))
    except ValueError as exc:
        fail([f"aeroguide: error: {exc}"])
    except MemoryError:
        n = math.prod(len(v) for v in axes.values())
        fail([f"aeroguide: error: not enough memory for the {n} members; use fewer values"])
    outputs: dict[str, str] = {}
    if out is not None:
        try:
            paths = write_sweep(result, out, plot_metric=plot, overwrite=force)
            outputs = {k: str(p) for k, p in paths.items()}
        except WRITE_ERRORS as exc:
            refuse("--out", out, exc)
        except ValueError as exc:  # the figure cannot be drawn; nothing was written
            fail([f"aeroguide: error: --plot {plot}: {exc}"])
    coarse = [c for c in result.coarse if c]
    warnings = [
        f"coarse step: {len(coarse)} of {len(result)} members, e.g. {'; '.join(c)}"
        for c in coarse[:1]
    ]
    warnings += unsettled_warning(result)
    if realistic:
        warnings += result.idle_axes()
    if json_out:
        typer.echo(result.to_json(outputs=outputs, warnings=warnings), nl=False)
        return
    for w in warnings:
        typer.echo(f"aeroguide: warning: {w}", err=True)
    _print(result, outputs)


def _print(result: Any, outputs: dict[str, str]) -> None:
    from rich.table import Table

    con = console()
    n_unstable = sum(1 for u in result.unstable if u)
    rate = result.scenario_steps / result.wall_s if result.wall_s > 0 else float("nan")
    con.print(
        f"{len(result)} members ({n_unstable} not certified stable), simulated in "
        f"{result.wall_s:.3g} s ({rate:.3g} scenario-steps/s)"
    )
    if getattr(result, "base_realism", None) is not None:
        con.print(
            "realistic runs ([realism]: sensors, estimator, tracking, subject); predicted: "
            "ideal sensing, passive human only"
        )
    rows = result.rows()
    table = Table(title="steady-state metrics (simulated / predicted by the theorem)")
    for key in result.axes:
        table.add_column(key, no_wrap=True)
    for name, unit in (("human_speed_mean", "m/s"), ("cable_force_planar_mean", "N")):
        table.add_column(f"{name.replace('_', ' ')} [{unit}]", justify="right", no_wrap=True)
    table.add_column("force error mean [N]", justify="right", no_wrap=True)
    table.add_column("slack", justify="right", no_wrap=True)
    if n_unstable:  # --allow-unstable let them through: say which rows are not certified
        table.add_column("stable", no_wrap=True)
    flags = result.convergence.flags

    def drift(j: int, m: str) -> str:
        return "" if flags[m][j] else UNSETTLED_MARK

    for j, row in enumerate(rows[:SHOWN_ROWS]):
        cells = [str(row[k]) for k in result.axes]
        mark = "" if row["saturated_at_end"] else "†"
        for m in ("human_speed_mean", "cable_force_planar_mean", "force_error_mean"):
            cells.append(f"{fmt(row[m])}{drift(j, m)} / {fmt(row[f'predicted_{m}'])}{mark}")
        cells.append(fmt(row["slack_fraction"]) + drift(j, "slack_fraction"))
        if n_unstable:
            cells.append("no" if result.unstable[j] else "yes")
        table.add_row(*cells)
    con.print(table)
    if n_unstable:
        con.print("stable: no = not certified stable, run because of --allow-unstable")
    if not all(row["saturated_at_end"] for row in rows):
        con.print(
            "† the law is no longer saturated at the end (the human reached the goal): the "
            "prediction is that of the saturated regime"
        )
    if not all(row["settled"] for row in rows):
        con.print(f"{UNSETTLED_MARK} still drifting in the window (unsettled: on stderr)")
    if len(rows) > SHOWN_ROWS:
        con.print(f"... {len(rows) - SHOWN_ROWS} more rows" + (" in sweep.csv" if outputs else ""))
    if outputs:
        names = ", ".join(Path(p).name for p in outputs.values())
        con.print(f"results written to {Path(outputs['json']).parent}/: {names}")


def register(app: typer.Typer) -> None:
    """Add the ``sweep`` command to ``app``."""
    app.command()(sweep)
