"""Command-line interface: ``aeroguide simulate | analyze | scenario show | scenario check``,
and the ROS 2 commands ``plant | node | evaluate`` (:mod:`aeroguide.cli.ros2`,
:mod:`aeroguide.cli.bag`).

Every command reads a scenario from an optional TOML file plus ``--set KEY=VALUE`` overrides
(:mod:`aeroguide.io.scenario_file`). Bad input ends with exit status 2 and a message on stderr
that names every faulty field with its value and the rule it breaks, never a traceback.

``simulate`` refuses a scenario that fails a required stability condition of the paper
(:func:`aeroguide.analysis.stability.unstable_reasons`) unless ``--allow-unstable`` is given;
then the reasons become warnings. With ``--json`` stdout holds exactly one JSON object.

Heavy modules (the numba simulator, matplotlib) are imported inside the commands, so that
``aeroguide --help`` stays fast.

Examples
--------
>>> from typer.testing import CliRunner
>>> r = CliRunner().invoke(app, ["simulate", "--set", "sim.duration=1", "--json"])
>>> r.exit_code, sorted(json.loads(r.stdout))[:3]
(0, ['aeroguide_version', 'metrics', 'outputs'])
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, NoReturn

import typer

from aeroguide.cli.options import JsonOpt, ScenarioArg, SetOpt

if TYPE_CHECKING:
    from aeroguide.params import Scenario
    from aeroguide.sim.result import SimResult

__all__ = ["METRIC_INFO", "app", "main"]

EXIT_BAD_INPUT = 2
"""Exit status for invalid input (scenario, options, files) and refused unstable scenarios."""

METRIC_INFO = {
    "human_speed_mean": ("m/s", "mean ‖v_H,xy‖"),
    "human_speed_std": ("m/s", "std ‖v_H,xy‖"),
    "cable_force_planar_mean": ("N", "mean ‖f_c,xy‖"),
    "force_error_mean": ("N", "mean ‖γ_xy−f_c,xy‖"),
    "force_error_std": ("N", "std ‖γ_xy−f_c,xy‖"),
    "slack_fraction": ("1", "slack time share"),
}
"""Unit and meaning of each of :data:`aeroguide.sim.result.METRIC_NAMES`."""

_LAW_NAMES = {
    "gamma": "Γ, robot-state law (eqn:controller)",
    "gamma_h": "Γ_H = Γ + B_A v_H, human-state-aware law (eqn:controllerVelFeedback)",
}

app = typer.Typer(
    name="aeroguide",
    help="Force-based guidance of a walking human by a tethered aerial robot "
    "(Allenspach et al., RA-L 2022): simulate scenarios and check the paper's theorems.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)
scenario_app = typer.Typer(
    help="Show or check scenario files.", no_args_is_help=True, add_completion=False
)
app.add_typer(scenario_app, name="scenario")


# ---------------------------------------------------------------------------- helpers


def _version() -> str:
    from aeroguide import __version__

    return __version__


def _fail(lines: list[str], code: int = EXIT_BAD_INPUT) -> NoReturn:
    for line in lines:
        typer.echo(line, err=True)
    raise typer.Exit(code)


def _load(path: Path | None, sets: list[str] | None) -> Scenario:
    """Load a scenario or exit 2 with every fault on stderr."""
    from pydantic import ValidationError

    from aeroguide.io.scenario_file import ScenarioError, format_validation_error, load_scenario

    try:
        return load_scenario(path, sets or [])
    except ScenarioError as exc:
        _fail([f"aeroguide: error: {exc}"])
    except ValidationError as exc:  # defensive: load_scenario converts these
        _fail(
            [
                "aeroguide: error: invalid scenario:",
                *map("  {}".format, format_validation_error(exc)),
            ]
        )


def _json_safe(obj: Any, non_finite: list[str] | None = None, path: str = "") -> Any:
    from aeroguide.io.output import to_json_safe

    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        obj = {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)}
    return to_json_safe(obj, path, non_finite)


def _emit_json(payload: dict[str, Any]) -> None:
    typer.echo(json.dumps(payload, indent=2, allow_nan=False, ensure_ascii=False))


def _console():
    from rich.console import Console

    return Console(highlight=False, markup=False, emoji=False)


def _fmt(v: float, unit: str = "") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—" if v is None else str(v)
    return f"{v:.4g}" + (f" {unit}" if unit and unit != "1" else "")


def _stability(scenario: Scenario) -> list[str]:
    from aeroguide.analysis.stability import unstable_reasons

    return list(unstable_reasons(scenario))


def _prediction(scenario: Scenario) -> tuple[Any | None, str | None]:
    """The saturated steady state of the scenario's law, or ``None`` and why not."""
    from aeroguide.analysis.theory import saturated_steady_state

    try:
        return saturated_steady_state(scenario), None
    except ValueError as exc:
        return None, str(exc)


def _predicted_metrics(ss: Any) -> dict[str, float]:
    """Steady-state values of the metrics on the constant-velocity trajectory."""
    return {
        "human_speed_mean": ss.human_speed,
        "human_speed_std": 0.0,
        "cable_force_planar_mean": ss.felt_force_planar,
        "force_error_mean": ss.force_error,
        "force_error_std": 0.0,
        "slack_fraction": 0.0,
    }


def _saturated_fraction(result: SimResult) -> float:
    """Fraction of the metrics window in which the planar guidance force is saturated."""
    import numpy as np

    s = result.scenario
    in_win = result.t >= result.t[-1] - result.window - 1e-12
    g_xy = np.hypot(result.gamma[in_win, 0], result.gamma[in_win, 1])
    return float(np.mean(g_xy >= s.controller.gamma_max * (1.0 - 1e-9)))


# --------------------------------------------------------------------------- commands


def _version_callback(value: bool) -> None:
    if value:
        typer.echo(f"aeroguide {_version()}")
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


@app.command()
def simulate(
    scenario_file: ScenarioArg = None,
    set_: SetOpt = None,
    json_out: JsonOpt = False,
    out: Annotated[
        Path | None,
        typer.Option(
            "--out",
            "-o",
            metavar="DIR",
            help="Write trajectory.npz, run.json and trajectory.png into DIR.",
            show_default=False,
        ),
    ] = None,
    allow_unstable: Annotated[
        bool,
        typer.Option(
            "--allow-unstable",
            help="Run even if a stability condition of the paper fails (reported as warnings).",
        ),
    ] = False,
    bag: Annotated[
        Path | None,
        typer.Option(
            "--bag",
            metavar="DIR",
            help="Also write the run as a ROS 2 bag (MCAP storage) directory DIR.",
            show_default=False,
        ),
    ] = None,
    bag_rate: Annotated[
        list[str] | None,
        typer.Option(
            "--bag-rate",
            metavar="ROLE=HZ",
            help="Publishing rate of one bag topic role, repeatable (default: force topics "
            "at up to 1 kHz, the others at up to 100 Hz).",
            show_default=False,
        ),
    ] = None,
) -> None:
    """Simulate a scenario and report the steady-state metrics over the final window."""
    scenario = _load(scenario_file, set_)
    warnings: list[str] = []
    reasons = _stability(scenario)
    if reasons and not allow_unstable:
        _fail(
            [
                "aeroguide: error: the scenario fails the paper's stability conditions:",
                *(f"  - {r}" for r in reasons),
                "Rerun with --allow-unstable to simulate it anyway.",
            ]
        )
    warnings += [f"unstable: {r}" for r in reasons]

    from aeroguide.sim import simulate as run

    try:
        result = run(scenario)
    except MemoryError:
        n = scenario.sim.n_steps // scenario.sim.record_every + 1
        _fail(
            [
                f"aeroguide: error: not enough memory to record {n} samples; raise "
                "sim.record_every or sim.dt, or shorten sim.duration"
            ]
        )
    except ValueError as exc:  # the simulator rejecting an input the schema allowed
        _fail([f"aeroguide: error: {exc}"])
    import numpy as np

    if not np.all(np.isfinite(result.final_state)):
        warnings.append("the state became non-finite during the run (diverged)")

    ss, why_not = _prediction(scenario)
    sat = _saturated_fraction(result)
    if ss is not None and sat < 1.0:
        warnings.append(
            f"the guidance force was saturated in only {100 * sat:.0f}% of the metrics window "
            f"(the human is near a goal); the predicted steady state ({ss.theorem}) holds in "
            "the saturated regime"
        )

    outputs: dict[str, str] = {}
    if out is not None:
        from aeroguide.io.output import write_run

        try:
            paths = write_run(result, out, steady_state=ss)
            outputs = {k: str(p) for k, p in paths.items()}
        except OSError as exc:
            _fail([f"aeroguide: error: cannot write the results to {out}: {exc.strerror or exc}"])
    if bag is not None:
        from aeroguide.cli.bag import write_sim_bag

        outputs["bag"] = write_sim_bag(result, bag, bag_rate)

    non_finite: list[str] = []
    metrics = _json_safe(dict(result.metrics), non_finite, "metrics")
    if non_finite:
        warnings.append(f"non-finite values reported as null: {', '.join(non_finite)}")
    if json_out:
        predicted = None
        if ss is not None:
            predicted = {
                "theorem": ss.theorem,
                "equations": list(ss.equations),
                "metrics": _predicted_metrics(ss),
                "v_star": ss.v_star,
                "f_c": ss.f_c,
                "gamma": ss.gamma,
                "saturated_fraction_of_window": sat,
            }
        _emit_json(
            {
                "aeroguide_version": _version(),
                "scenario": scenario.model_dump(mode="json"),
                "metrics": metrics,
                "window": result.window,
                "predicted": _json_safe(predicted),
                "warnings": warnings,
                "outputs": outputs,
            }
        )
        return
    for w in warnings:
        typer.echo(f"aeroguide: warning: {w}", err=True)
    _print_summary(result, ss, why_not, outputs)


def _print_summary(result: SimResult, ss: Any, why_not: str | None, outputs: dict) -> None:
    from rich.table import Table

    s = result.scenario
    con = _console()
    con.print(f"scenario {s.name!r}: law {_LAW_NAMES[s.controller.law]}")
    con.print(
        f"b_H = {s.human.B_H[0, 0]:g} kg/s, b_A = {s.robot.B_A[0, 0]:g} kg/s, "
        f"‖γ_xy‖ ≤ {s.controller.gamma_max:g} N, T = {s.sim.duration:g} s, "
        f"dt = {s.sim.dt:g} s, {s.sim.method}/{s.sim.control_mode}"
    )
    table = Table(title=f"steady-state metrics over the final {result.window:g} s window")
    table.add_column("metric", no_wrap=True)
    table.add_column("quantity", no_wrap=True)
    table.add_column("simulated", justify="right", no_wrap=True)
    table.add_column("predicted", justify="right", no_wrap=True)
    table.add_column("unit", no_wrap=True)
    pred = _predicted_metrics(ss) if ss is not None else {}
    for name, value in result.metrics.items():
        unit, meaning = METRIC_INFO.get(name, ("", ""))
        table.add_row(name, meaning, _fmt(value), _fmt(pred.get(name)), unit)
    con.print(table)
    if ss is not None:
        con.print(
            f"predicted: constant velocity v* = {_fmt(ss.human_speed, 'm/s')} with felt force "
            f"‖f_c,xy‖ = {_fmt(ss.felt_force_planar, 'N')} ({ss.theorem}: "
            f"{', '.join(ss.equations)})"
        )
    elif why_not:
        con.print(f"no predicted steady state: {why_not}")
    if outputs:
        where = Path(next(iter(outputs.values()))).parent
        names = ", ".join(Path(p).name for p in outputs.values())
        con.print(f"results written to {where}{'/' if str(where)[-1:] != '/' else ''}: {names}")


@app.command()
def analyze(
    scenario_file: ScenarioArg = None,
    set_: SetOpt = None,
    json_out: JsonOpt = False,
) -> None:
    """Predicted steady state and the paper's stability conditions for a scenario."""
    scenario = _load(scenario_file, set_)
    from aeroguide.analysis.stability import stability_conditions, unstable_reasons
    from aeroguide.analysis.theory import regulation_equilibrium

    conditions = stability_conditions(scenario)
    reasons = unstable_reasons(scenario)
    ss, why_not = _prediction(scenario)
    x_eq = regulation_equilibrium(scenario)
    law = scenario.controller.law
    reg_theorem = "thm:stability" if law == "gamma" else "thm:stability:velFeedback"
    if json_out:
        _emit_json(
            _json_safe(
                {
                    "aeroguide_version": _version(),
                    "scenario": scenario.model_dump(mode="json"),
                    "law": law,
                    "stable": not reasons,
                    "conditions": [dataclasses.asdict(c) for c in conditions],
                    "unstable_reasons": reasons,
                    "saturated_steady_state": (_json_safe(ss) if ss is not None else None),
                    "saturated_steady_state_unavailable": why_not,
                    "regulation_equilibrium": {
                        "theorem": reg_theorem,
                        "equations": ["eqn:regulation:pRRef"],
                        "p_h": x_eq[0:3],
                        "v_h": x_eq[3:6],
                        "p_r": x_eq[6:9],
                        "v_r": x_eq[9:12],
                    },
                }
            )
        )
        return
    _print_analysis(scenario, conditions, reasons, ss, why_not, x_eq, reg_theorem)


def _print_analysis(scenario, conditions, reasons, ss, why_not, x_eq, reg_theorem) -> None:
    from rich.table import Table

    con = _console()
    con.print(f"scenario {scenario.name!r}: law {_LAW_NAMES[scenario.controller.law]}")
    table = Table(title="stability conditions (sufficient)")
    for col, kw in (
        ("condition", {}),
        ("theorem", {}),
        ("margin", {"justify": "right"}),
        ("holds", {"justify": "center"}),
    ):
        table.add_column(col, **kw)
    for c in conditions:
        verdict = "yes" if c.holds else ("NO" if c.required else "no (informational)")
        table.add_row(c.name, c.theorem.replace(", ", "\n"), f"{c.value + 0.0:.4g}", verdict)
    con.print(table)
    for c in conditions:
        con.print(f"  {c.name}: margin = {c.expression}" + (f"; {c.note}" if c.note else ""))
    if reasons:
        con.print("NOT certified stable:")
        for r in reasons:
            con.print(f"  - {r}")
    else:
        con.print("all required conditions hold: the theorems certify asymptotic stability")

    if ss is not None:
        t = Table(title=f"saturated steady state ({ss.theorem})")
        t.add_column("quantity")
        t.add_column("value", justify="right")
        t.add_column("equation", overflow="fold")
        eq_v, eq_f = ss.equations
        t.add_row("v* [m/s]", _vec(ss.v_star), eq_v)
        t.add_row("‖v*_xy‖ [m/s]", f"{ss.human_speed:.4g}", eq_v)
        t.add_row("γ [N]", _vec(ss.gamma), "eqn:controller")
        t.add_row("f_c [N]", _vec(ss.f_c), eq_f)
        t.add_row("‖f_c,xy‖ felt [N]", f"{ss.felt_force_planar:.4g}", eq_f)
        t.add_row("‖γ_xy − f_c,xy‖ [N]", f"{ss.force_error:.4g}", eq_f)
        t.add_row("cable length [m]", f"{ss.cable_length:.4g}", "eqn:cableForce")
        t.add_row("ground reaction [N]", f"{ss.ground_reaction:.4g}", "eqn:humanModel")
        con.print(t)
    elif why_not:
        con.print(f"no saturated steady state: {why_not}")
    con.print(
        f"regulation equilibrium ({reg_theorem}, eqn:regulation:pRRef): "
        f"p_H = {_vec(x_eq[0:3])} m, p_R = {_vec(x_eq[6:9])} m, zero velocities"
    )


def _vec(v) -> str:
    return "[" + ", ".join(f"{x:.4g}" for x in v) + "]"


@scenario_app.command("show")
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

    typer.echo(dump_scenario(_load(scenario_file, set_)), nl=False)


@scenario_app.command("check")
def scenario_check(scenario_file: ScenarioArg = None, set_: SetOpt = None) -> None:
    """Validate a scenario (exit 0 if valid, 2 with every fault otherwise)."""
    s = _load(scenario_file, set_)
    typer.echo(f"ok: scenario {s.name!r} is valid")


from aeroguide.cli.ros2 import register as _register_ros2  # noqa: E402  (needs `app`)

_register_ros2(app)

from aeroguide.cli.reproduce import register as _register_reproduce  # noqa: E402

_register_reproduce(app)


def main(argv: list[str] | None = None) -> None:
    """Entry point of the ``aeroguide`` console script."""
    app(args=argv if argv is not None else sys.argv[1:], prog_name="aeroguide")
