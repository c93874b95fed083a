"""``aeroguide simulate``: run a scenario, report the steady-state metrics over the final
window next to the theory's prediction, and optionally write the trajectory, a plot and a
ROS 2 bag.

A scenario that fails a required stability condition of the paper
(:func:`aeroguide.analysis.stability.unstable_reasons`) is refused unless ``--allow-unstable``
is given, one whose ``sim.dt`` or ``sim.control_dt`` is too coarse for its fastest modes
(:mod:`aeroguide.analysis.step_size`) unless ``--allow-coarse-step``; then the reasons become
warnings. The rule is the API's (:mod:`aeroguide.sim.gating`). Registered on
:data:`aeroguide.cli.app` by :func:`register`.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from aeroguide.cli.analyze import predicted_metrics, prediction
from aeroguide.cli.common import (
    LAW_NAMES,
    METRIC_INFO,
    console,
    emit_json,
    fail,
    fmt,
    json_safe,
    load,
    version,
)
from aeroguide.cli.options import (
    JsonOpt,
    ScenarioArg,
    SetOpt,
    allow_coarse_step_opt,
    allow_unstable_opt,
    out_dir_opt,
)

if TYPE_CHECKING:
    from aeroguide.sim.result import SimResult

__all__ = ["register", "simulate"]

OutOpt = out_dir_opt("Write trajectory.npz, run.json and trajectory.png into DIR.")
AllowUnstableOpt = allow_unstable_opt(
    "Run even if a stability condition of the paper fails (reported as warnings)."
)
AllowCoarseStepOpt = allow_coarse_step_opt(
    "Run even if sim.dt or sim.control_dt is too coarse for the scenario's fastest modes "
    "(reported as a warning; `aeroguide analyze` shows the limits)."
)


def _saturated_fraction(result: SimResult) -> float:
    """Fraction of the metrics window in which the planar guidance force is saturated."""
    import numpy as np

    s = result.scenario
    in_win = result.t >= result.t[-1] - result.window - 1e-12
    g_xy = np.hypot(result.gamma[in_win, 0], result.gamma[in_win, 1])
    return float(np.mean(g_xy >= s.controller.gamma_max * (1.0 - 1e-9)))


def simulate(
    scenario_file: ScenarioArg = None,
    set_: SetOpt = None,
    json_out: JsonOpt = False,
    out: OutOpt = None,
    allow_unstable: AllowUnstableOpt = False,
    allow_coarse_step: AllowCoarseStepOpt = False,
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
    scenario = load(scenario_file, set_)
    from aeroguide.cli.gating import gate_or_fail

    warnings = gate_or_fail(
        [scenario], allow_unstable=allow_unstable, allow_coarse_step=allow_coarse_step
    )
    from aeroguide.sim import simulate as run

    try:
        result = run(scenario, allow_unstable=True, allow_coarse_step=True)  # gated above
    except MemoryError:
        n = scenario.sim.n_steps // scenario.sim.record_every + 1
        fail(
            [
                f"aeroguide: error: not enough memory to record {n} samples; raise "
                "sim.record_every or sim.dt, or shorten sim.duration"
            ]
        )
    except ValueError as exc:  # the simulator rejecting an input the schema allowed
        fail([f"aeroguide: error: {exc}"])
    import numpy as np

    if not np.all(np.isfinite(result.final_state)):
        warnings.append("the state became non-finite during the run (diverged)")

    ss, why_not = prediction(scenario)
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
            fail([f"aeroguide: error: cannot write the results to {out}: {exc.strerror or exc}"])
    if bag is not None:
        from aeroguide.cli.bag import write_sim_bag

        outputs["bag"] = write_sim_bag(result, bag, bag_rate)

    non_finite: list[str] = []
    metrics = json_safe(dict(result.metrics), non_finite, "metrics")
    if non_finite:
        warnings.append(f"non-finite values reported as null: {', '.join(non_finite)}")
    if json_out:
        predicted = None
        if ss is not None:
            predicted = {
                "theorem": ss.theorem,
                "equations": list(ss.equations),
                "metrics": predicted_metrics(ss),
                "v_star": ss.v_star,
                "f_c": ss.f_c,
                "gamma": ss.gamma,
                "saturated_fraction_of_window": sat,
            }
        emit_json(
            {
                "aeroguide_version": version(),
                "scenario": scenario.model_dump(mode="json"),
                "metrics": metrics,
                "window": result.window,
                "predicted": json_safe(predicted),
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
    con = console()
    con.print(f"scenario {s.name!r}: law {LAW_NAMES[s.controller.law]}")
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
    pred = predicted_metrics(ss) if ss is not None else {}
    for name, value in result.metrics.items():
        unit, meaning = METRIC_INFO.get(name, ("", ""))
        table.add_row(name, meaning, fmt(value), fmt(pred.get(name)), unit)
    con.print(table)
    if ss is not None:
        con.print(
            f"predicted: constant velocity v* = {fmt(ss.human_speed, 'm/s')} with felt force "
            f"‖f_c,xy‖ = {fmt(ss.felt_force_planar, 'N')} ({ss.theorem}: "
            f"{', '.join(ss.equations)})"
        )
    elif why_not:
        con.print(f"no predicted steady state: {why_not}")
    if outputs:
        where = Path(next(iter(outputs.values()))).parent
        names = ", ".join(Path(p).name for p in outputs.values())
        con.print(f"results written to {where}{'/' if str(where)[-1:] != '/' else ''}: {names}")


def register(app: typer.Typer) -> None:
    """Add the ``simulate`` command to ``app``."""
    app.command()(simulate)
