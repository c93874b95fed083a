"""``aeroguide scenario show | check``: print a scenario as TOML, or validate one.

Registered on :data:`aeroguide.cli.app` by :func:`register`.
"""

from __future__ import annotations

import typer

from aeroguide.cli.common import load
from aeroguide.cli.options import ScenarioArg, SetOpt

__all__ = ["register", "scenario_check", "scenario_show"]


def scenario_show(scenario_file: ScenarioArg = None, set_: SetOpt = None) -> None:
    """Print a scenario as TOML: the commented default, or a file with --set applied.

    The output can be saved and run: `aeroguide scenario show > my.toml;
    aeroguide simulate my.toml`.
    """
    if scenario_file is None and not set_:
        from aeroguide.io.scenario_file import default_scenario_text

        typer.echo(default_scenario_text(), nl=False)
        return
    from aeroguide.io.scenario_file import dump_scenario

    typer.echo(dump_scenario(load(scenario_file, set_)), nl=False)


def scenario_check(scenario_file: ScenarioArg = None, set_: SetOpt = None) -> None:
    """Validate a scenario (exit 0 if valid, 2 with every fault otherwise)."""
    s = load(scenario_file, set_)
    typer.echo(f"ok: scenario {s.name!r} is valid")


def register(app: typer.Typer) -> None:
    """Add the ``scenario`` command group (``show``, ``check``) to ``app``."""
    group = typer.Typer(
        help="Show or check scenario files.", no_args_is_help=True, add_completion=False
    )
    group.command("show")(scenario_show)
    group.command("check")(scenario_check)
    app.add_typer(group, name="scenario")
