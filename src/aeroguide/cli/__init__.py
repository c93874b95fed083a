"""Command-line interface: ``aeroguide simulate | analyze | sweep | scenario show | check``,
and the ROS 2 commands ``plant | node | evaluate | replay`` (:mod:`aeroguide.cli.ros2`,
:mod:`aeroguide.cli.bag`, :mod:`aeroguide.cli.replay`).

Every command reads a scenario from an optional TOML file plus ``--set KEY=VALUE`` overrides
(:mod:`aeroguide.io.scenario_file`). Bad input ends with exit status 2 and a message on stderr
that names every faulty field with its value and the rule it breaks, never a traceback.
Commands that write check their output folders before any computation and never overwrite
what they did not create unless ``--force`` (:mod:`aeroguide.cli.outputs`).

``simulate``, ``sweep`` and ``reproduce`` refuse a scenario that fails a required stability
condition of the paper (:func:`aeroguide.analysis.stability.unstable_reasons`) unless
``--allow-unstable`` is given, and a step too coarse for its fastest modes
(:mod:`aeroguide.analysis.step_size`) unless ``--allow-coarse-step``; then the reasons become
warnings. It is the API's rule (:mod:`aeroguide.sim.gating`). ``analyze`` and ``scenario
check`` exit with status 1 exactly when ``simulate`` would refuse the scenario. With
``--json`` stdout holds exactly one JSON object.

Heavy modules (the numba simulator, matplotlib) are imported inside the commands, so that
``aeroguide --help`` stays fast.

Examples
--------
>>> import json
>>> from typer.testing import CliRunner
>>> r = CliRunner().invoke(app, ["simulate", "--set", "sim.duration=1", "--json"])
>>> r.exit_code, sorted(json.loads(r.stdout))[:3]
(0, ['aeroguide_version', 'convergence', 'metrics'])
"""

from __future__ import annotations

import sys
from typing import Annotated

import typer

from aeroguide.cli import (
    analyze,
    layout,
    replay,
    reproduce,
    ros2,
    scenario,
    simulate,
    stability,
    sweep,
)
from aeroguide.cli.common import METRIC_INFO, version

__all__ = ["METRIC_INFO", "app", "main"]

app = typer.Typer(
    name="aeroguide",
    help="Force-based guidance of a walking human by a tethered aerial robot "
    "(Allenspach et al., RA-L 2022): simulate scenarios and check the paper's theorems.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _version_callback(value: bool) -> None:
    if value:
        typer.echo(f"aeroguide {version()}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_version_callback, is_eager=True, help="Print the version."
        ),
    ] = False,
) -> None:
    """Force-based guidance of a walking human by a tethered aerial robot."""


for _module in (simulate, analyze, sweep, scenario, ros2, reproduce, replay, stability):
    _module.register(app)
layout.finish(app)  # help rewrapped to the terminal, flags without a value placeholder


def main(argv: list[str] | None = None) -> None:
    """Entry point of the ``aeroguide`` console script.

    A module of an optional extra that a command imports without checking first
    (:func:`aeroguide.cli.extras.require_extra`) still ends in one line and exit status 2.
    SIGTERM ends a command with status 143 after its clean-up (:mod:`aeroguide.cli.terminate`).
    """
    from aeroguide.cli.terminate import sigterm_exits

    args = argv if argv is not None else sys.argv[1:]
    try:
        with sigterm_exits():  # SIGTERM exits normally: staged outputs are removed
            app(args=args, prog_name="aeroguide")
    except ModuleNotFoundError as exc:
        from aeroguide.cli.extras import extra_of, missing_extra_message

        extra = extra_of(exc.name)
        if extra is None:
            raise
        command = next((a for a in args if not a.startswith("-")), "")
        typer.echo(missing_extra_message(command, extra, str(exc.name).split(".")[0]), err=True)
        sys.exit(2)
