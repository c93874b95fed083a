"""``aeroguide simulate --realistic``: one run with the realism of ``aeroguide reproduce``.

Called by :func:`aeroguide.cli.simulate.simulate`. The scenario file's ``[realism]`` section
(:class:`~aeroguide.realism.settings.RealismSettings`; ``--set realism.KEY=VALUE``) gives the
sensors, the velocity estimator, the vehicle tracking and the subject; without it, the
reproduction's defaults and a passive subject (the scenario's ``[human]``). A scenario that
sets neither ``sim.dt`` nor ``sim.control_dt`` runs on the reproduction's grid, 1/800 s and
0.01 s (:data:`aeroguide.io.scenario_file.REALISTIC_DT`). Gated as ``simulate``
(:func:`aeroguide.sim.realistic.gate_runs`: the subject's m_H and b_H, the tracking model's
modes). Outputs as ``simulate``: ``--out`` (:mod:`aeroguide.io.realistic_output`), ``--bag``
with every topic at its own sensor's or the law's rate (as ``reproduce --bag``; ``--bag-rate``
lowers a role by an integer factor), ``--json``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import typer

from aeroguide.cli.common import console, emit_json, fail, fmt, json_safe, version
from aeroguide.cli.outputs import WRITE_ERRORS, preflight, refuse, tree_size, written_lines

__all__ = [
    "load_realistic",
    "realistic_refusals",
    "simulate_realistic_cli",
]


def load_realistic(path: Path | None, sets: list[str] | None, realistic: bool = True):
    """The scenario and its realism settings
    (:func:`aeroguide.io.scenario_file.load_scenario_file`), or exit 2 with every fault."""
    from aeroguide.io.scenario_file import ScenarioError, load_scenario_file

    try:
        return load_scenario_file(path, sets or [], realistic=realistic)
    except ScenarioError as exc:
        fail([f"aeroguide: error: {exc}"])


def realistic_refusals(scenario: Any, settings: Any) -> list[str]:
    """What ``simulate --realistic`` would refuse the run for (tagged lines, as
    :func:`aeroguide.cli.gating.refusals`); empty if it accepts it."""
    from aeroguide.sim.realistic import gate_runs
    from aeroguide.sim.realistic_result import RealisticRun

    realism = settings.realism()
    run = RealisticRun(scenario, settings.subject.build(scenario), realism)
    gated = gate_runs([run], allow_unstable=True, allow_coarse_step=True)
    return gated + linear_refusals(scenario, realism, run.subject)


def linear_refusals(scenario: Any, realism: Any, subject: Any = None) -> list[str]:
    """``["unstable: ..."]`` when the loop as it flies (the node with these sensors, estimator
    and tracking, linearised about the scenario's operating point with its human; a reactive
    ``subject`` in the loop, :mod:`aeroguide.analysis.subject_loop`) is unstable
    (:func:`aeroguide.analysis.linear_report.sampled_loop_verdict`); empty otherwise, or
    when the timing does not fit the linear model (the simulator reports that itself)."""
    from aeroguide.analysis.linear_report import sampled_loop_verdict

    try:
        stable, radius = sampled_loop_verdict(scenario, realism, subject)
    except ValueError:
        return []
    if stable:
        return []
    return [
        f"unstable: the loop as it flies (node, sensors, estimator, tracking; exact linear "
        f"analysis, `aeroguide analyze --realistic`) has spectral radius {radius:.6g} > 1 per "
        "control period"
    ]


def simulate_realistic_cli(
    scenario_file: Path | None,
    set_: list[str] | None,
    *,
    json_out: bool,
    out: Path | None,
    bag: Path | None,
    bag_rate: list[str] | None,
    allow_unstable: bool,
    allow_coarse_step: bool,
    force: bool,
) -> None:
    """The body of ``simulate --realistic`` (module notes)."""
    from aeroguide.cli.extras import require_extra

    if bag is not None:
        require_extra("simulate --bag", "ros2", "rosbags")
    loaded = load_realistic(scenario_file, set_)
    scenario, settings = loaded.scenario, loaded.realism
    from aeroguide.cli.bag import bag_recording, parse_bag_rates

    rates = parse_bag_rates(bag_rate) or None
    scenario = bag_recording(scenario, bag, bag_rate)  # the bag's ground truth at ≤ 1 kHz
    if out is not None:
        from aeroguide.io.output import FILES

        preflight("--out", out, files=FILES.values(), force=force)
    if bag is not None:
        preflight("--bag", bag, bags=["."], force=force, apart=[out])
    from aeroguide.cli.gating import refusal_lines
    from aeroguide.sim.gating import RefusedScenarioError
    from aeroguide.sim.realistic import gate_runs, simulate_realistic
    from aeroguide.sim.realistic_result import RealisticRun

    subject = settings.subject.build(scenario)
    realism = settings.realism()
    try:
        warnings = gate_runs(
            [RealisticRun(scenario, subject, realism)],
            allow_unstable=allow_unstable,
            allow_coarse_step=allow_coarse_step,
        )
        linear = linear_refusals(scenario, realism, subject)  # before the run, as the others
        if linear and not allow_unstable:
            fail([f"aeroguide: error: {linear[0].removeprefix('unstable: ')}",
                  "Rerun with --allow-unstable to simulate anyway."])  # fmt: skip
        warnings += linear
        result = simulate_realistic(
            scenario, subject, realism, record_every=scenario.sim.record_every,
            keep_samples=bag is not None, trajectory=out is not None or bag is not None,
            allow_unstable=True, allow_coarse_step=True,
        )  # fmt: skip
    except RefusedScenarioError as exc:
        fail(refusal_lines(exc))
    except MemoryError:
        fail(["aeroguide: error: not enough memory for the run; raise sim.record_dt, or "
              "shorten sim.duration"])  # fmt: skip
    except ValueError as exc:  # the simulator rejecting an input the schema allowed
        fail([f"aeroguide: error: {exc}"])
    import numpy as np

    from aeroguide.io.realistic_output import convergence_of

    if not np.all(np.isfinite(result.final_state)):
        warnings.append("the state became non-finite during the run (diverged)")
    conv, why = convergence_of(result)
    warnings += [why] if conv is None else conv.warnings()
    ss, why_not = None, "a reactive subject (speed keeping, gait) is not the paper's mass–damper"
    if subject is None:
        from aeroguide.cli.analyze import prediction
        from aeroguide.sim.adaptation_result import window_human

        s_win, why_not = window_human(result.scenario)  # with human.b_h_steps: the last one's
        ss, why_not = (None, why_not) if s_win is None else prediction(s_win)
    outputs: dict[str, Any] = {}
    if out is not None:
        from aeroguide.io.realistic_output import write_realistic_run

        try:
            paths = write_realistic_run(result, out, steady_state=ss, overwrite=force)
            outputs = {k: str(p) for k, p in paths.items()}
        except WRITE_ERRORS as exc:
            refuse("--out", out, exc)
    if bag is not None:
        outputs["bag"] = _write_bag(result, bag, rates, force)
        outputs["bag_bytes"] = tree_size(bag)
    non_finite: list[str] = []
    metrics = json_safe(dict(result.metrics), non_finite, "metrics")
    if non_finite:
        warnings.append(f"non-finite values reported as null: {', '.join(non_finite)}")
    if json_out:
        from aeroguide.cli.analyze import predicted_metrics

        emit_json(
            {
                "aeroguide_version": version(),
                "realistic": True,
                "scenario": scenario.model_dump(mode="json"),
                "realism": settings.model_dump(mode="json"),
                "subject": result.subject.model_dump(mode="json"),
                "metrics": metrics,
                "window": result.window,
                "effective": json_safe(dict(result.effective)),
                "convergence": json_safe(
                    {
                        "checked": conv is not None,
                        "converged": None if conv is None else conv.flags,
                        "all_converged": None if conv is None else conv.converged,
                    }
                ),
                "predicted": None
                if ss is None
                else json_safe(
                    {
                        "theorem": ss.theorem,
                        "equations": list(ss.equations),
                        "metrics": predicted_metrics(ss),
                    }
                ),
                "warnings": warnings,
                "outputs": outputs,
            }
        )
        return
    for w in warnings:
        typer.echo(f"aeroguide: warning: {w}", err=True)
    _print_summary(result, settings, ss, why_not, outputs)


def _write_bag(result: Any, path: Path, rates: dict[str, float] | None, force: bool) -> str:
    from aeroguide.cli.live import add_foxglove_channels
    from aeroguide.ros2 import BagError, write_bag

    try:
        written = write_bag(result, path, rates=rates, overwrite=force)
        add_foxglove_channels(result, written)
        return str(written)
    except WRITE_ERRORS as exc:
        refuse("--bag", path, exc)
    except BagError as exc:
        fail([f"aeroguide: error: --bag: {exc}"])


def _print_summary(result: Any, settings: Any, ss: Any, why_not: str | None, outputs) -> None:
    from aeroguide.cli import settled
    from aeroguide.cli.common import law_name

    s, sub, rz = result.scenario, result.subject, settings
    con = console()
    con.print(f"scenario {s.name!r} (realistic): law {law_name(s.controller.law)}")
    kind = "" if not sub.is_reactive else f" (v̄_H = {sub.v_target:g} m/s)"
    con.print(
        f"subject {rz.subject.kind}{kind}: m_H = {sub.m_h:.4g} kg, b_H = {sub.b_h:.4g} kg/s;"
        f" sensing {rz.sensing.mode}, estimator {rz.estimator.method}, tracking "
        f"{rz.tracking.mode}; T = {s.sim.duration:g} s, dt = {s.sim.dt:g} s, control "
        f"{s.sim.control_period:g} s"
    )
    from aeroguide.cli.analyze import predicted_metrics

    pred = predicted_metrics(ss) if ss is not None else {}
    settled.print_metrics(con, result, pred)
    if ss is not None:
        con.print(
            f"predicted (ideal sensing): v* = {fmt(ss.human_speed, 'm/s')}, ‖f_c,xy‖ = "
            f"{fmt(ss.felt_force_planar, 'N')} ({ss.theorem})"
        )
    elif why_not:
        con.print(f"no predicted steady state: {why_not}")
    for line in written_lines(outputs):
        con.print(line)
