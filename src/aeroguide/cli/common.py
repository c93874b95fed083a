"""Helpers shared by the CLI commands: exit on bad input, scenario loading, JSON output,
the console and number formatting, the metric and law descriptions.

Light on purpose (no numpy, numba or matplotlib at import), so that ``aeroguide --help`` stays
fast.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

import typer

from aeroguide.metrics_table import info

if TYPE_CHECKING:
    from aeroguide.params import Scenario

EXIT_BAD_INPUT = 2
"""Exit status for invalid input (scenario, options, files) and refused unstable scenarios."""

METRIC_INFO = info()
"""Unit and meaning of every metric (:data:`aeroguide.metrics_table.METRICS`)."""


def law_name(law: str) -> str:
    """The meaning of a law name (:data:`aeroguide.params.LAWS`, imported when needed)."""
    from aeroguide.params import LAWS

    return LAWS[law]


_BOOLS = {"true", "false", "yes", "no", "on", "off", "1", "0"}
FLAG_VALUE_HINT = "(flags such as --json take no value)"
"""Added when a word of :data:`_BOOLS` after a flag was read as an argument."""


def version() -> str:
    from aeroguide import __version__

    return __version__


def fail(lines: list[str], code: int = EXIT_BAD_INPUT) -> NoReturn:
    for line in lines:
        typer.echo(line, err=True)
    raise typer.Exit(code)


def load(path: Path | None, sets: list[str] | None, realism_note: str = "") -> Scenario:
    """Load a scenario or exit 2 with every fault on stderr.

    A ``[realism]`` section is checked and ignored; with ``realism_note`` (the command that
    would use it) a note on stderr says so.
    """
    from pydantic import ValidationError

    from aeroguide.io.scenario_file import (
        ScenarioError,
        format_validation_error,
        load_scenario_file,
    )

    try:
        loaded = load_scenario_file(path, sets or [])
        if loaded.realism is not None and realism_note:
            typer.echo(
                f"aeroguide: note: the [realism] section is used only by {realism_note}; "
                "ignored here",
                err=True,
            )
        return loaded.scenario
    except ScenarioError as exc:
        flag_value = path is not None and not path.exists() and path.name.lower() in _BOOLS
        hint = [FLAG_VALUE_HINT] if flag_value else []
        fail([f"aeroguide: error: {exc}", *hint])
    except ValidationError as exc:  # defensive: load_scenario converts these
        fail(
            [
                "aeroguide: error: invalid scenario:",
                *map("  {}".format, format_validation_error(exc)),
            ]
        )


def json_safe(obj: Any, non_finite: list[str] | None = None, path: str = "") -> Any:
    from aeroguide.io.output import to_json_safe

    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        obj = {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)}
    return to_json_safe(obj, path, non_finite)


def emit_json(payload: dict[str, Any]) -> None:
    typer.echo(json.dumps(payload, indent=2, allow_nan=False, ensure_ascii=False))


def emit_summary(summary: dict[str, Any], json_out: bool, show: Any) -> None:
    """A study's ``summary`` as JSON with ``--json``, else its ``warnings`` on stderr and
    ``show()`` (the human-readable view)."""
    if json_out:
        emit_json(json_safe(summary))
        return
    for w in summary["warnings"]:
        typer.echo(f"aeroguide: warning: {w}", err=True)
    show()


def console():
    """The stdout console; its tables fit the terminal (:func:`aeroguide.cli.layout.fit_tables`)."""
    from rich.console import Console

    from aeroguide.cli.layout import fit_tables

    return fit_tables(Console(highlight=False, markup=False, emoji=False))


def fmt(v: float, unit: str = "") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—" if v is None else str(v)
    return f"{v:.4g}" + (f" {unit}" if unit and unit != "1" else "")
