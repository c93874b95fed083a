"""``aeroguide scenario show | check``: print a scenario as TOML, or validate one.

``scenario check`` exits 0 if the scenario is valid and ``aeroguide simulate`` would accept
it, 1 if it is valid but fails a required stability condition or the step-size check (each
reason on stderr), 2 if it is invalid.

Registered on :data:`aeroguide.cli.app` by :func:`register`.
"""

from __future__ import annotations

from typing import Annotated

import typer

from aeroguide.cli.common import load
from aeroguide.cli.options import ScenarioArg, SetOpt

__all__ = ["register", "scenario_check", "scenario_show"]


RealisticOpt = Annotated[
    bool,
    typer.Option(
        "--realistic",
        help="As `simulate --realistic` reads it: with the \\[realism] section (its defaults "
        "if absent) and the realistic time grid.",
    ),
]


def scenario_show(
    scenario_file: ScenarioArg = None, set_: SetOpt = None, realistic: RealisticOpt = False
) -> None:
    """Print a scenario as TOML: the commented default, or a file with --set applied
    (with its \\[realism] section, if any).

    The output can be saved and run: `aeroguide scenario show > my.toml;
    aeroguide simulate my.toml`.
    """
    if scenario_file is None and not set_ and not realistic:
        from aeroguide.io.scenario_file import default_scenario_text

        typer.echo(default_scenario_text(), nl=False)
        return
    from aeroguide.cli.realistic import load_realistic
    from aeroguide.io.scenario_file import dump_scenario

    f = load_realistic(scenario_file, set_, realistic)
    typer.echo(dump_scenario(f.scenario, f.realism), nl=False)


def scenario_check(
    scenario_file: ScenarioArg = None, set_: SetOpt = None, realistic: RealisticOpt = False
) -> None:
    """Validate a scenario: exit 0 if simulate accepts it, 1 if it is valid but fails a
    required stability condition or the step-size check, 2 with every fault if invalid
    (the \\[realism] section included)."""
    from aeroguide.cli.gating import EXIT_CHECK_FAILED, refusals

    if realistic:
        from aeroguide.cli.realistic import load_realistic, realistic_refusals

        f = load_realistic(scenario_file, set_)
        s, reasons = f.scenario, realistic_refusals(f.scenario, f.realism)
    else:
        s = load(scenario_file, set_)
        reasons = refusals(s)
    if reasons:
        typer.echo(f"scenario {s.name!r} is valid but simulate would refuse it:", err=True)
        for r in reasons:
            typer.echo(f"  - {r}", err=True)
        raise typer.Exit(EXIT_CHECK_FAILED)
    typer.echo(f"ok: scenario {s.name!r} is valid" + (" (realistic)" if realistic else ""))


def register(app: typer.Typer) -> None:
    """Add the ``scenario`` command group (``show``, ``check``) to ``app``."""
    group = typer.Typer(
        help="Show or check scenario files.", no_args_is_help=True, add_completion=False
    )
    group.command("show")(scenario_show)
    group.command("check")(scenario_check)
    app.add_typer(group, name="scenario")
