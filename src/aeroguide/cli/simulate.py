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

from aeroguide.cli import settled
from aeroguide.cli.analyze import predicted_metrics, prediction
from aeroguide.cli.common import (
    console,
    emit_json,
    fail,
    fmt,
    json_safe,
    law_name,
    load,
    version,
)
from aeroguide.cli.extras import require_extra
from aeroguide.cli.live import (
    DEFAULT_FOXGLOVE,
    FoxgloveAddressOpt,
    LiveOpt,
    SpeedOpt,
    live_player,
)
from aeroguide.cli.options import (
    JsonOpt,
    ScenarioArg,
    SetOpt,
    allow_coarse_step_opt,
    allow_unstable_opt,
    force_opt,
    out_dir_opt,
    output_path,
)
from aeroguide.cli.outputs import WRITE_ERRORS, preflight, refuse, tree_size, written_lines
from aeroguide.cli.settled import MaxDurationOpt, UntilSettledOpt
from aeroguide.metrics_table import help_text

if TYPE_CHECKING:
    from aeroguide.sim.result import SimResult

__all__ = ["register", "simulate"]

OutOpt = out_dir_opt(
    "Write trajectory.npz, run.json, trajectory.png and the animation top_side_view.gif "
    "(.mp4 too with the video extra) into DIR."
)
AllowUnstableOpt = allow_unstable_opt(
    "Run even if a stability condition of the paper fails (reported as warnings)."
)
ForceOpt = force_opt(
    "Replace trajectory.npz, run.json, trajectory.png and the animation (top_side_view.gif, "
    ".mp4) in the --out folder and a bag in the --bag folder left by an earlier run; "
    "nothing else is touched (a --bag folder that holds other files is refused)."
)
RealisticOpt = Annotated[
    bool,
    typer.Option(
        "--realistic",
        help="Simulate with realistic sensors, velocity estimator, vehicle tracking and "
        "subject (the \\[realism] section; see below).",
    ),
]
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
            help="Also write the run as a ROS 2 bag (MCAP storage) into the folder DIR "
            "(new or empty).",
            show_default=False,
            parser=output_path,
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
    until_settled: UntilSettledOpt = False,
    max_duration: MaxDurationOpt = None,
    force: ForceOpt = False,
    live: LiveOpt = False,
    speed: SpeedOpt = 1.0,
    foxglove_address: FoxgloveAddressOpt = DEFAULT_FOXGLOVE,
    realistic: RealisticOpt = False,
) -> None:
    """Simulate a scenario and report the steady-state metrics over the final window.

    --realistic: one run with the realism of `aeroguide reproduce` (sensors, velocity
    estimator, vehicle tracking) from the scenario's \\[realism] section (--set realism.KEY=V);
    default subject: the scenario's \\[human] as the paper's passive mass–damper
    (--set realism.subject.kind=reactive: the reproduction's subject 1 at 0.1 m/s); without
    sim.dt and sim.control_dt set, the reproduction's 1/800 s and 0.01 s. Without
    --realistic a \\[realism] section is checked and ignored (a note says so).
    """
    if realistic:
        from aeroguide.cli.realistic import simulate_realistic_cli

        extra = {"--until-settled": until_settled, "--max-duration": max_duration, "--live": live}
        if flags := [f for f, v in extra.items() if v not in (None, False)]:
            fail([f"aeroguide: error: {flags[0]} is not available with --realistic"])
        return simulate_realistic_cli(
            scenario_file, set_, json_out=json_out, out=out, bag=bag, bag_rate=bag_rate,
            allow_unstable=allow_unstable, allow_coarse_step=allow_coarse_step, force=force,
        )  # fmt: skip
    play_live = live_player(live, speed, foxglove_address)  # options checked before the run
    if bag is not None:
        require_extra("simulate --bag", "ros2", "rosbags")
    scenario = load(scenario_file, set_, realism_note="simulate --realistic")
    if bag is not None and scenario.controller.adaptation != "none":
        fail(
            [
                f"aeroguide: error: --bag with controller.adaptation = "
                f"{scenario.controller.adaptation!r}: the node's streams are written by "
                "simulate --realistic --bag (-s realism.sensing.mode=ideal: exact sensing)"
            ]
        )
    if out is not None:
        from aeroguide.io.output import FILES

        preflight("--out", out, files=FILES.values(), force=force)
    if bag is not None:
        preflight("--bag", bag, bags=["."], force=force, apart=[out])
    from aeroguide.cli.gating import gate_or_fail
    from aeroguide.sim.adaptation_result import gated_scenarios

    warnings = gate_or_fail(
        gated_scenarios(scenario), allow_unstable=allow_unstable,
        allow_coarse_step=allow_coarse_step,
    )  # every b_H of human.b_h_steps; with adaptation at the fallback b_A  # fmt: skip
    from aeroguide.cli.bag import bag_recording
    from aeroguide.sim import simulate as run

    scenario = bag_recording(scenario, bag, bag_rate)
    try:
        result, durations = settled.run(
            scenario, until_settled, max_duration, run, allow_unstable=True,
            allow_coarse_step=True, trajectory=bool(out or bag or play_live),
        )  # gated above; a trajectory only for the outputs that need one  # fmt: skip
    except MemoryError:
        n = scenario.sim.n_steps // scenario.sim.record_every + 1
        fail(
            [
                f"aeroguide: error: not enough memory to record {n} samples; raise "
                "sim.record_dt, or shorten sim.duration"
            ]
        )
    except ValueError as exc:  # the simulator rejecting an input the schema allowed
        fail([f"aeroguide: error: {exc}"])
    scenario = result.scenario  # --until-settled may have lengthened sim.duration
    import numpy as np

    if not np.all(np.isfinite(result.final_state)):
        warnings.append("the state became non-finite during the run (diverged)")

    warnings += settled.convergence_warnings(result, durations)
    from aeroguide.sim.adaptation_result import window_human

    s_win, why_not = window_human(scenario)  # with human.b_h_steps: the last step's human
    ss, why_not = (None, why_not) if s_win is None else prediction(s_win)
    sat = _saturated_fraction(result)
    if ss is not None and sat < 1.0:
        warnings.append(
            f"the guidance force was saturated in only {100 * sat:.0f}% of the metrics window "
            f"(the human is near a goal); the predicted steady state ({ss.theorem}) holds in "
            "the saturated regime"
        )

    outputs: dict[str, Any] = {}
    if out is not None:
        from aeroguide.io.output import write_run

        if result.is_realistic:  # controller.adaptation: the node's run (sim.ideal_adaptive)
            from aeroguide.io.realistic_output import write_realistic_run as write_run
        try:
            paths = write_run(result, out, steady_state=ss, overwrite=force)
            outputs = {k: str(p) for k, p in paths.items()}
        except WRITE_ERRORS as exc:
            refuse("--out", out, exc)
    if bag is not None:
        from aeroguide.cli.bag import write_sim_bag

        outputs["bag"] = write_sim_bag(result, bag, bag_rate, force=force)
        outputs["bag_bytes"] = tree_size(bag)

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
                "convergence": json_safe(settled.convergence_json(result, durations)),
                "predicted": json_safe(predicted),
                "warnings": warnings,
                "outputs": outputs,
            }
        )
        if play_live:
            play_live(result)
        return
    for w in warnings:
        typer.echo(f"aeroguide: warning: {w}", err=True)
    if len(durations) > 1:
        typer.echo(f"--until-settled: ran {', '.join(f'{d:g}' for d in durations)} s")
    _print_summary(result, ss, why_not, outputs)
    if play_live:
        play_live(result)


def _print_summary(result: SimResult, ss: Any, why_not: str | None, outputs: dict) -> None:

    s = result.scenario
    con = console()
    con.print(f"scenario {s.name!r}: law {law_name(s.controller.law)}")
    b_h = " → ".join(f"{b:g}" for b in [s.human.B_H[0, 0], *(b for _, b in s.human.b_h_steps)])
    b_a = f"b_A = {s.robot.B_A[0, 0]:g} kg/s"
    if s.controller.adaptation != "none":
        b_a = f"planar b_A adapted ({s.controller.adaptation}), vertical {s.robot.B_A[2, 2]:g} kg/s"
    con.print(
        f"b_H = {b_h} kg/s, {b_a}, "
        f"‖γ_xy‖ ≤ {s.controller.gamma_max:g} N, T = {s.sim.duration:g} s, "
        f"dt = {s.sim.dt:g} s, {s.sim.method}/{s.sim.control_mode}"
    )
    settled.print_metrics(con, result, predicted_metrics(ss) if ss is not None else {})
    if ss is not None:
        con.print(
            f"predicted: constant velocity v* = {fmt(ss.human_speed, 'm/s')} with felt force "
            f"‖f_c,xy‖ = {fmt(ss.felt_force_planar, 'N')} ({ss.theorem}: "
            f"{', '.join(ss.equations)})"
        )
    elif why_not:
        con.print(f"no predicted steady state: {why_not}")
    for line in written_lines(outputs):
        con.print(line)


def register(app: typer.Typer) -> None:
    """Add the ``simulate`` command to ``app``."""
    app.command(epilog=help_text())(simulate)
