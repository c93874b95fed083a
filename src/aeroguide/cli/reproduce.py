"""``aeroguide reproduce``: the paper's experimental validation in simulation, with a report.

Registered on :data:`aeroguide.cli.app` by :func:`register`. Runs
:func:`aeroguide.experiments.reproduce.run_reproduction` (3 subjects × 3 speeds × Γ, Γ_H) and,
unless ``--no-sensitivity``, the variants of :data:`aeroguide.experiments.report.
SENSITIVITY_CASES`, then writes DIR atomically (:func:`aeroguide.experiments.report.
write_outputs`). ``--set KEY=VALUE`` changes any field of
:class:`~aeroguide.experiments.reproduce.ReproduceConfig` by dotted path, e.g.
``--set realism.tracking.mode=ideal``, ``--set population.tau_keep=0.5``,
``--set scenario.cable.k_c=800``. Invalid input: exit status 2, a message, no traceback; so is a
``dt`` / ``control_dt`` too coarse for the loop's fastest modes (:mod:`aeroguide.analysis.
step_size`) unless ``--allow-coarse-step``. The paper's Γ_H gain b_A = 180 kg/s at 0.075 m/s
exceeds the sufficient bound b_A < 4 b_H and is run all the same, as in the paper (report.md
says so).

Examples
--------
>>> from typer.testing import CliRunner
>>> from aeroguide.cli import app
>>> r = CliRunner().invoke(app, ["reproduce", "--set", "duration=-1"])
>>> r.exit_code, "duration" in r.stderr
(2, True)
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from aeroguide.cli.common import fail
from aeroguide.cli.options import allow_coarse_step_opt

__all__ = ["register", "reproduce"]

AllowCoarseStepOpt = allow_coarse_step_opt(
    "Run even if dt or control_dt is too coarse for the loop's fastest modes (a warning)."
)


def _config(sets: list[str] | None, seed: int | None):
    from pydantic import ValidationError

    from aeroguide.experiments.reproduce import ReproduceConfig
    from aeroguide.io.scenario_file import parse_override

    updates = {}
    errors = []
    for text in sets or []:
        try:
            key, value = parse_override(text)
            updates[key] = value
        except ValueError as exc:
            errors.append(str(exc))
    if seed is not None:
        updates["seed"] = seed
    if errors:
        fail(["aeroguide: error: invalid --set:", *(f"  {e}" for e in errors)])
    try:
        return ReproduceConfig().with_updates(updates)
    except ValidationError as exc:
        fail(
            [
                "aeroguide: error: invalid reproduction settings:",
                *(f"  {line}" for line in _validation_lines(exc)),
            ]
        )
    except ValueError as exc:
        fail([f"aeroguide: error: {exc}"])


def _validation_lines(exc) -> list[str]:
    """``dotted.path: value=<v>: <rule>`` for each error of a pydantic ValidationError."""
    lines = []
    for e in exc.errors():
        loc = ".".join(str(p) for p in e["loc"] if not str(p).startswith("function-"))
        rule = e["msg"].removeprefix("Value error, ")
        value = e.get("input")
        shown = "" if isinstance(value, dict) else f" value={value!r}:"
        lines.append(f"{loc or '(settings)'}:{shown} {rule}")
    return lines


def reproduce(
    out: Annotated[
        Path,
        typer.Option("--out", "-o", metavar="DIR", help="Output directory (replaced atomically)."),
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
            help="Change a setting by dotted path (TOML value), e.g. --set speeds=\\[0.1,0.2] "
            "--set realism.estimator.method=kalman --set population.spread=0.",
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
        bool, typer.Option("--animation/--no-animation", help="Write the top-view GIF.")
    ] = True,
    bag: Annotated[
        Path | None,
        typer.Option(
            "--bag",
            metavar="DIR",
            help="Also write each run as a ROS 2 bag (MCAP) in DIR/<law>_v<speed>_s<subject>/ "
            "(replaced atomically; needs the ros2 extra).",
            show_default=False,
        ),
    ] = None,
    allow_coarse_step: AllowCoarseStepOpt = False,
) -> None:
    """Reproduce the paper's experiment (3 subjects × 3 speeds × Γ, Γ_H) and write a report."""
    config = _config(set_, seed)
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
        try:
            rep = run_reproduction(
                config,
                progress=lambda done, total: bar.update(task, completed=done),
                allow_coarse_step=allow_coarse_step,
            )
            sens = []
            for i, case in enumerate(cases):
                bar.update(task, description=f"variant {case[0]}", completed=n_runs * (1 + i))
                sens += run_sensitivity(config, (case,), allow_coarse_step=allow_coarse_step)
            bar.update(task, description="writing", completed=n_runs * (1 + len(cases)))
            paths, summary = write_outputs(rep, out, sens, animation=animation)
            if bag is not None:
                bar.update(task, description="bags")
                paths["bags"] = write_bags(rep, bag)
            bar.update(task, completed=n_runs * (1 + len(cases)) + 1)
        except ImportError as exc:
            fail([f"aeroguide: error: --bag needs the ros2 extra (pip install 'aeroguide[ros2]'): "
                   f"{exc}"])  # fmt: skip
        except ValueError as exc:
            fail([f"aeroguide: error: {exc}"])
        except OSError as exc:
            fail([f"aeroguide: error: cannot write {exc.filename or out}: {exc.strerror or exc}"])
    summary["outputs"] = {k: str(p) for k, p in paths.items()}
    summary.setdefault("warnings", []).extend(warnings)
    if json_out:
        from aeroguide.io.output import to_json_safe

        typer.echo(json.dumps(to_json_safe(summary), indent=2, allow_nan=False, ensure_ascii=False))
        return
    _print(summary, out)


def write_bags(rep, target: Path) -> Path:
    """Write every run of a reproduction as a ROS 2 bag under ``target``, atomically.

    The bags go to a temporary sibling folder, which replaces ``target`` only when all are
    written; on any error nothing is left behind and an existing ``target`` is kept.
    """
    import shutil
    import tempfile

    from aeroguide.io.ros2 import write_bag

    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.parent))
    try:
        for run, res in zip(rep.runs, rep.results, strict=True):
            name = f"{run['controller']}_v{run['speed']:g}_s{run['subject']}"
            write_bag(res, tmp / name)
        old = None
        if target.exists():
            old = target.with_name(f".{target.name}.old")
            shutil.rmtree(old, ignore_errors=True)
            target.rename(old)
        tmp.rename(target)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return target


def _print(summary: dict, out: Path) -> None:
    from rich.console import Console
    from rich.table import Table

    con = Console(highlight=False, markup=False, emoji=False)
    con.print(
        f"{summary['n_runs']} runs simulated in {summary['elapsed_s']:.2f} s "
        f"(seed {summary['seed']}); velocity-estimate delay "
        f"{1000 * summary['estimator_delay_s']:.1f} ms"
    )
    t = Table(title="the paper's claims in simulation")
    t.add_column("claim")
    t.add_column("measured")
    t.add_column("verdict", no_wrap=True)
    for c in summary["claims"]:
        t.add_row(c["claim"], c["measured"], c["verdict"])
    con.print(t)
    con.print(f"report: {out / 'report.md'}")


def register(app: typer.Typer) -> None:
    """Add the ``reproduce`` command to ``app``."""
    app.command("reproduce")(reproduce)
