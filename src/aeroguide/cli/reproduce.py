"""``aeroguide reproduce``: the paper's experimental validation in simulation, with a report.

Registered on :data:`aeroguide.cli.app` by :func:`register`. Runs
:func:`aeroguide.experiments.reproduce.run_reproduction` (3 subjects × 3 speeds × Γ, Γ_H and
Γ_H with online adaptation of b_A, then a walk whose speed changes, issue #11) and,
unless ``--no-sensitivity``, the variants of :data:`aeroguide.experiments.report.
SENSITIVITY_CASES`, then writes its files into DIR all or nothing (:func:`aeroguide.experiments.
report.write_outputs`), leaving every other file in DIR alone; both output folders are
checked before the first run (:mod:`aeroguide.cli.outputs`). ``--set KEY=VALUE`` changes any
field of :class:`~aeroguide.experiments.reproduce.ReproduceConfig` by dotted path, e.g.
``--set realism.tracking.mode=ideal``, ``--set population.tau_keep=0.5``,
``--set scenario.cable.k_c=800``. Invalid input: exit status 2, a message, no traceback; so is a
``dt`` / ``control_dt`` too coarse for the loop's fastest modes (:mod:`aeroguide.analysis.
step_size`) unless ``--allow-coarse-step``. The paper's Γ_H gain b_A = 180 kg/s at 0.075 m/s
exceeds the sufficient bound b_A < 4 b_H and is run all the same, as in the paper (report.md
says so). ``--subjects N`` runs a population study instead (:mod:`aeroguide.cli.population`).

Examples
--------
>>> from typer.testing import CliRunner
>>> from aeroguide.cli import app
>>> r = CliRunner().invoke(app, ["reproduce", "--set", "duration=-1"])
>>> r.exit_code, "duration" in r.stderr
(2, True)
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from aeroguide.cli.common import console, emit_summary, fail
from aeroguide.cli.engine import ChunkOpt, EngineOpt, SchedulerOpt, WorkersOpt, engine_from
from aeroguide.cli.extras import missing_extra, require_extra
from aeroguide.cli.options import allow_coarse_step_opt, force_opt, output_path
from aeroguide.cli.outputs import WRITE_ERRORS, bags_line, preflight, refuse, tree_size
from aeroguide.cli.population import subject_count
from aeroguide.experiments.engine import Engine

__all__ = ["register", "reproduce"]

ForceOpt = force_opt(
    "Replace the files an earlier run wrote into --out (report.md, summary.json, "
    "results.json, table1.csv, table1.md, the figures and the animation in figures/) and "
    "the run bags in --bag (each run's folder, only if it holds nothing but a bag); "
    "nothing else is touched."
)
AllowCoarseStepOpt = allow_coarse_step_opt(
    "Run even if dt or control_dt is too coarse for the loop's fastest modes (a warning)."
)


def _config(sets: list[str] | None, seed: int | None):
    """The reproduction settings with ``--set`` and ``--seed`` applied, or exit 2."""
    from aeroguide.experiments.reproduce import ReproduceConfig
    from aeroguide.io.settings import SettingsError, apply_overrides

    items = [*(sets or []), *([f"seed={seed}"] if seed is not None else [])]
    try:
        return apply_overrides(ReproduceConfig(), items, "--set", "population.spread=0")
    except SettingsError as exc:
        fail(
            [
                "aeroguide: error: invalid reproduction settings "
                "(`aeroguide reproduce --show-config` lists them):",
                *(f"  {line}" for line in exc.errors),
            ]
        )


def _show_config(config) -> None:
    from aeroguide import __version__
    from aeroguide.io.settings import settings_toml

    head = [
        f"aeroguide {__version__} reproduce settings (with --set applied).",
        "Change any with --set KEY=VALUE, KEY the dotted path: e.g. --set duration=120,",
        "--set realism.tracking.mode=ideal, --set scenario.cable.k_c=800.",
    ]
    typer.echo(settings_toml(config, head), nl=False)


def reproduce(
    out: Annotated[
        Path,
        typer.Option(
            "--out",
            "-o",
            metavar="DIR",
            help="Write the report, tables and figures into DIR.",
            parser=output_path,
        ),
    ] = Path("aeroguide-reproduce"),
    json_out: Annotated[
        bool, typer.Option("--json", help="Print the summary as one JSON object on stdout.")
    ] = False,
    set_: Annotated[
        list[str] | None,
        typer.Option(
            "--set",
            "-s",
            metavar="KEY=VALUE",
            help="Change a setting by dotted path (TOML value), e.g. --set duration=120 "
            "--set population.spread=0; --show-config lists every key.",
            show_default=False,
        ),
    ] = None,
    seed: Annotated[
        int | None, typer.Option("--seed", help="Master seed (subjects and noise).")
    ] = None,
    sensitivity: Annotated[
        bool,
        typer.Option("--sensitivity/--no-sensitivity", help="Also run the assumption variants."),
    ] = True,
    animation: Annotated[
        bool,
        typer.Option(
            "--animation/--no-animation",
            help="Write the animation of Γ and Γ_H (GIF; MP4 too with the video extra).",
        ),
    ] = True,
    show_config: Annotated[
        bool,
        typer.Option(
            "--show-config", help="Print the settings (with --set applied) as TOML and exit."
        ),
    ] = False,
    bag: Annotated[
        Path | None,
        typer.Option(
            "--bag",
            metavar="DIR",
            help="Also write each run as a ROS 2 bag (MCAP) in DIR, one folder per run "
            "named <law>_v<speed>_s<n> (needs the ros2 extra).",
            show_default=False,
            parser=output_path,
        ),
    ] = None,
    force: ForceOpt = False,
    allow_coarse_step: AllowCoarseStepOpt = False,
    subjects: Annotated[
        int | None,
        typer.Option(
            "--subjects",
            metavar="N",
            help="Population study: the paper's two laws at every speed (not the adaptive arm "
            "or the changing walk) for N subjects drawn from the population model "
            "(--show-config: population_model); the report gives per claim the share "
            "of subjects with a 95 % interval. No variants, animation or bags. Default: the "
            "paper's three subjects.",
            parser=subject_count,
            show_default=False,
        ),
    ] = None,
    engine: EngineOpt = "local",
    scheduler: SchedulerOpt = None,
    workers: WorkersOpt = None,
    chunk: ChunkOpt = None,
) -> None:
    """Reproduce the paper's experiment (3 subjects × 3 speeds × Γ, Γ_H) and write a report."""
    from aeroguide.experiments.report_files import output_names

    config = _config(set_, seed)
    if show_config:
        _show_config(config)
        return
    where = engine_from("reproduce", engine, scheduler, workers, chunk)
    if subjects is not None:
        from aeroguide.cli.population import reproduce_population

        reproduce_population(config, subjects, out, json_out=json_out, force=force,
                             allow_coarse_step=allow_coarse_step, bag=bag,
                             engine=where)  # fmt: skip
        return
    if where != Engine():
        fail(["aeroguide: error: --engine/--scheduler/--workers/--chunk: only with --subjects "
              "N (the paper's 18 runs are one batch in this process)"])  # fmt: skip
    preflight("--out", out, files=output_names(animation).values(), force=force)
    if bag is not None:
        require_extra("reproduce --bag", "ros2", "rosbags")
        preflight("--bag", bag, bags=bag_names(config), force=force)
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from aeroguide.cli.gating import refusal_lines
    from aeroguide.experiments.report import SENSITIVITY_CASES, run_sensitivity, write_outputs
    from aeroguide.experiments.reproduce import build_runs, run_reproduction
    from aeroguide.sim.gating import RefusedScenarioError
    from aeroguide.sim.realistic import gate_runs

    err = Console(stderr=True, highlight=False)
    runs = build_runs(config)[1]
    try:
        warnings = gate_runs(runs, allow_unstable=True, allow_coarse_step=allow_coarse_step)
    except RefusedScenarioError as exc:
        fail(refusal_lines(exc, "--set dt=... (or control_dt), the runs' sim.dt"))
    warnings = [w for w in warnings if w.startswith("coarse step")]  # b_A ≥ 4 b_H: in report.md
    for w in warnings:
        typer.echo(f"aeroguide: warning: {w}", err=True)
    n_runs = len(runs)
    cases = SENSITIVITY_CASES if sensitivity else ()
    with Progress(
        TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
        console=err, transient=True,
    ) as bar:  # fmt: skip
        task = bar.add_task("reproduction", total=n_runs * (1 + len(cases)) + 1)
        writing = ("--out", out)
        try:
            rep = run_reproduction(
                config,
                progress=lambda done, total: bar.update(task, completed=done),
                keep_samples=bag is not None,  # bags at the sensors' rates
                allow_coarse_step=allow_coarse_step,
            )
            sens = []
            for i, case in enumerate(cases):
                bar.update(task, description=f"variant {case[0]}", completed=n_runs * (1 + i))
                sens += run_sensitivity(config, (case,), allow_coarse_step=allow_coarse_step)
            bar.update(task, description="writing", completed=n_runs * (1 + len(cases)))
            paths, summary = write_outputs(rep, out, sens, animation=animation, overwrite=force)
            if bag is not None:
                bar.update(task, description="bags")
                writing = ("--bag", bag)
                paths["bags"] = write_bags(rep, bag, overwrite=force)
            bar.update(task, completed=n_runs * (1 + len(cases)) + 1)
        except ImportError as exc:
            missing_extra("reproduce --bag", "ros2", str(exc.name or "rosbags").split(".")[0])
        except WRITE_ERRORS as exc:
            refuse(*writing, exc)
        except ValueError as exc:
            fail([f"aeroguide: error: {exc}"])
    summary["outputs"] = {k: str(p) for k, p in paths.items()}
    if bag is not None:
        summary["outputs"]["bags_bytes"] = sum(tree_size(bag / n) for n in bag_names(config))
    summary.setdefault("warnings", []).extend(warnings)
    emit_summary(summary, json_out, lambda: _print(summary, out))


def bag_names(config) -> list[str]:
    """The bag folder of each run of a reproduction: ``<law>_v<speed>_s<subject>``."""
    from aeroguide.experiments.reproduce import build_runs

    return [_bag_name(run) for run in build_runs(config)[0]]


def _bag_name(run: dict) -> str:
    return f"{run['controller']}_v{run['speed']:g}_s{run['subject']}"


def write_bags(rep, target: Path, *, overwrite: bool = False) -> Path:
    """Write every run of a reproduction as a ROS 2 bag under ``target``, all or nothing.

    The bags are staged inside ``target`` and moved into place only when all are written
    (:class:`aeroguide.io.outdir.Staging`); other files in ``target`` are left alone, and a
    bag folder of the same name is replaced only with ``overwrite`` (and only if it holds
    nothing but a bag).
    """
    from aeroguide.cli.live import add_foxglove_channels
    from aeroguide.io.outdir import Staging
    from aeroguide.ros2 import write_bag

    names = [_bag_name(run) for run in rep.runs]
    with Staging(target, bags=names, overwrite=overwrite) as stage:
        for name, res in zip(names, rep.results, strict=True):
            add_foxglove_channels(res, write_bag(res, stage.bag(name)))  # + foxglove.mcap
    return Path(target)


def _print(summary: dict, out: Path) -> None:
    from rich.table import Table

    con = console()
    con.print(
        f"{summary['n_runs']} runs simulated in {summary['elapsed_s']:.2f} s "
        f"(seed {summary['seed']}); velocity-estimate delay "
        f"{1000 * summary['estimator_delay_s']:.1f} ms"
    )
    t = Table(title="the paper's claims in simulation")
    t.add_column("claim")
    t.add_column("measured")
    t.add_column("verdict", no_wrap=True)
    for c in summary["claims"] + (summary.get("adaptation") or {}).get("claims", []):
        t.add_row(c["claim"], c["measured"], c["verdict"])
    con.print(t)
    con.print(f"report: {out / 'report.md'}")
    if "bags" in summary["outputs"]:
        out_ = summary["outputs"]
        con.print(bags_line(out_["bags"], out_["bags_bytes"], summary["n_runs"]))


def register(app: typer.Typer) -> None:
    """Add the ``reproduce`` command to ``app``."""
    app.command("reproduce")(reproduce)
