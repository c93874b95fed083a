"""``aeroguide analyze``: the predicted steady state (Theorems 2 and 5), the regulation
equilibrium (Theorem 1), the paper's stability conditions and the step-size check
(:mod:`aeroguide.analysis.step_size`) for a scenario.

Exit status: 0 if ``aeroguide simulate`` would accept the scenario, 1 if a required stability
condition or the step-size check fails (the report is printed all the same), 2 for bad input.

Registered on :data:`aeroguide.cli.app` by :func:`register`.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

import typer

from aeroguide.cli.common import console, emit_json, json_safe, law_name, load, version
from aeroguide.cli.linear_view import RealisticOpt, linear_block, linear_lines
from aeroguide.cli.options import JsonOpt, ScenarioArg, SetOpt
from aeroguide.cli.settled import settling_json, settling_lines

if TYPE_CHECKING:
    from aeroguide.params import Scenario

__all__ = ["analyze", "predicted_metrics", "prediction", "register"]


def prediction(scenario: Scenario) -> tuple[Any | None, str | None]:
    """The saturated steady state of the scenario's law, or ``None`` and why not."""
    from aeroguide.analysis.theory import saturated_steady_state

    try:
        return saturated_steady_state(scenario), None
    except ValueError as exc:
        return None, str(exc)


def predicted_metrics(ss: Any) -> dict[str, float]:
    """Steady-state values of the metrics on the constant-velocity trajectory."""
    return {
        "human_speed_mean": ss.human_speed,
        "human_speed_std": 0.0,
        "cable_force_planar_mean": ss.felt_force_planar,
        "force_error_mean": ss.force_error,
        "force_error_std": 0.0,
        "slack_fraction": 0.0,
    }


def analyze(
    scenario_file: ScenarioArg = None,
    set_: SetOpt = None,
    json_out: JsonOpt = False,
    realistic: RealisticOpt = False,
) -> None:
    """Predicted steady state, the paper's stability conditions and the step-size check.

    Exit status 1 when a required condition fails (simulate would refuse the scenario) or a
    reactive subject has no steady walk (``"linear": {"walk": false, "reason": ...}``), 2 for
    bad input.
    """
    realism = subject = None
    if realistic:  # the [realism] section and the realistic time grid, as simulate --realistic
        from aeroguide.cli.realistic import load_realistic

        loaded = load_realistic(scenario_file, set_)
        scenario, realism = loaded.scenario, loaded.realism.realism()
        subject = loaded.realism.subject.build(scenario)
    else:
        scenario = load(scenario_file, set_)
    from aeroguide.cli.gating import EXIT_CHECK_FAILED, print_step_size, refusals, step_size_report

    step = step_size_report(scenario)
    status = EXIT_CHECK_FAILED if refusals(scenario) else 0
    from aeroguide.analysis.stability import stability_conditions, unstable_reasons
    from aeroguide.analysis.theory import regulation_equilibrium

    conditions = stability_conditions(scenario)
    reasons = unstable_reasons(scenario)
    ss, why_not = prediction(scenario)
    x_eq = regulation_equilibrium(scenario)
    law = scenario.controller.law
    reg_theorem = "thm:stability" if law == "gamma" else "thm:stability:velFeedback"
    linear = linear_block(scenario, realistic, realism, subject)
    if realistic and linear.get("stable") is False:  # simulate --realistic refuses it
        status = EXIT_CHECK_FAILED
    if linear.get("walk") is False:  # the reactive subject stops: a finding, exit 1
        status = EXIT_CHECK_FAILED
    from aeroguide.sim.adaptation_result import adaptation_summary

    adaptive = adaptation_summary(scenario, realism)  # None (and no key) without adaptation
    if json_out:
        emit_json(
            json_safe(
                {
                    **({"adaptation": adaptive} if adaptive else {}),
                    "aeroguide_version": version(),
                    "scenario": scenario.model_dump(mode="json"),
                    "law": law,
                    "stable": (not reasons) if law in ("gamma", "gamma_h") else None,
                    "conditions": [dataclasses.asdict(c) for c in conditions],
                    "unstable_reasons": reasons,
                    "step_size": step,
                    "saturated_steady_state": (json_safe(ss) if ss is not None else None),
                    "saturated_steady_state_unavailable": why_not,
                    "settling": settling_json(scenario),
                    "linear": linear,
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
    else:
        _print_analysis(scenario, conditions, reasons, ss, why_not, x_eq, reg_theorem)
        print_step_size(console(), step)
        for line in linear_lines(linear):
            console().print(line)
        if adaptive:
            console().print(
                f"adaptation {adaptive['method']}: b_A from b̂_H, fallback "
                f"{adaptive['fallback_b_a']:g} kg/s; at b_H = {adaptive['paper_bound_b_a'] / 4:g} "
                f"kg/s the schedule gives {adaptive['scheduled_b_a']:g} kg/s "
                f"(Theorem 5: < {adaptive['paper_bound_b_a']:g}); note: {adaptive['note']}"
            )
            for row in adaptive["exact_limits"]:
                lo, hi = row["allowed_b_a"]
                parts = ([f"≥ {lo:.4g}"] if lo else []) + ([f"≤ {hi:.4g}"] if hi else [])
                band = f"b_A {' and '.join(parts)} kg/s" if parts else "every b_A searched"
                console().print(
                    f"  exact limits (margin {adaptive['limit_margin']:g}) at "
                    f"b_H = {row['b_h']:.4g} kg/s: {band}"
                )
    if status:
        raise typer.Exit(status)


def _print_analysis(scenario, conditions, reasons, ss, why_not, x_eq, reg_theorem) -> None:
    from rich.table import Table

    con = console()
    con.print(f"scenario {scenario.name!r}: law {law_name(scenario.controller.law)}")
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
    elif scenario.controller.law not in ("gamma", "gamma_h"):
        con.print(
            f"the paper's theorems do not cover law {scenario.controller.law!r}: nothing is "
            "certified"
        )
    else:
        con.print(
            "all required conditions hold: the theorems certify asymptotic stability (of the "
            "paper's ideal model; the loop as it runs: the linear block below)"
        )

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
        for line in settling_lines(scenario):
            con.print(line)
    elif why_not:
        con.print(f"no saturated steady state: {why_not}")
    con.print(
        f"regulation equilibrium ({reg_theorem}, eqn:regulation:pRRef): "
        f"p_H = {_vec(x_eq[0:3])} m, p_R = {_vec(x_eq[6:9])} m, zero velocities"
    )


def _vec(v) -> str:
    return "[" + ", ".join(f"{x:.4g}" for x in v) + "]"


def register(app: typer.Typer) -> None:
    """Add the ``analyze`` command to ``app``."""
    app.command()(analyze)
