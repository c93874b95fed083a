"""Command-line options shared by the commands (typer annotations)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

ScenarioArg = Annotated[
    Path | None,
    typer.Argument(
        metavar="SCENARIO.toml",
        help="Scenario file (TOML); default: the built-in scenario (`aeroguide scenario show`).",
        show_default=False,
    ),
]
SetOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--set",
        "-s",
        metavar="KEY=VALUE",
        help="Override a parameter; VALUE is a TOML value, a bare word is a string. "
        "Repeatable, e.g. --set human.b_h=15 --set controller.law=gamma_h.",
        show_default=False,
    ),
]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print exactly one JSON object on stdout.")]


def output_path(value: str | Path) -> Path | str:
    """Parser of an output folder option (``parser=output_path``): a :class:`~pathlib.Path`,
    except that an empty value stays ``""`` (``Path("")`` would be the current folder), so
    that :func:`aeroguide.cli.outputs.preflight` refuses it."""
    return Path(value) if str(value) else ""


def out_dir_opt(help: str) -> Any:
    """``--out/-o DIR``, with the command's own description of what it writes into DIR."""
    return Annotated[
        Path | None,
        typer.Option(
            "--out", "-o", metavar="DIR", help=help, show_default=False, parser=output_path
        ),
    ]


def allow_unstable_opt(help: str) -> Any:
    """``--allow-unstable``: run what fails a stability condition of the paper."""
    return Annotated[bool, typer.Option("--allow-unstable", help=help)]


def force_opt(help: str) -> Any:
    """``--force``: replace the command's own output files from an earlier run (``help`` says
    which); nothing else in the folder is touched."""
    return Annotated[bool, typer.Option("--force", help=help)]


def allow_coarse_step_opt(help: str) -> Any:
    """``--allow-coarse-step``: run a step too coarse for the fastest modes (a warning)."""
    return Annotated[bool, typer.Option("--allow-coarse-step", help=help)]
