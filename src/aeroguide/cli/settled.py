"""Convergence in the CLI: the ``--until-settled`` / ``--max-duration`` options of
``simulate``, the ``unsettled: ...`` warnings and the ``convergence`` block of ``--json``,
and the settle-time estimate of ``analyze``.

``--until-settled`` is a plain flag with its cap in ``--max-duration MAX_S``: the issue asked
for ``--until-settled [MAX_S]``, an option with an optional value, but typer (0.29) parses
options itself and has dropped click's ``is_flag=False, flag_value=...`` (deprecated, "not
supported by Typer"): the bare flag then fails with "requires an argument".
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated, Any

import typer

from aeroguide.cli.common import fail

if TYPE_CHECKING:
    from aeroguide.experiments.sweep import Sweep
    from aeroguide.params import Scenario
    from aeroguide.sim.result import SimResult

__all__ = [
    "UNSETTLED_MARK",
    "MaxDurationOpt",
    "UntilSettledOpt",
    "convergence_json",
    "convergence_warnings",
    "run",
    "settling_json",
    "settling_lines",
    "unsettled_names",
    "unsettled_warning",
]

UNSETTLED_MARK = "*"
"""Appended to a metric value in the text table when it has not settled."""

UntilSettledOpt = Annotated[
    bool,
    typer.Option(
        "--until-settled",
        help="Extend the run (doubling sim.duration, from the start) until every "
        "steady-state metric passes the convergence check, up to --max-duration.",
    ),
]
MaxDurationOpt = Annotated[
    float | None,
    typer.Option(
        "--max-duration",
        metavar="MAX_S",
        help="Longest duration --until-settled may use, in seconds (default 600).",
        show_default=False,
    ),
]


def run(
    scenario: Scenario, until_settled: bool, max_duration: float | None, simulate, **kwargs: Any
) -> Any:
    """Run ``simulate(scenario, **kwargs)`` once, or until settled
    (:func:`aeroguide.sim.settle.simulate_until_settled`, which calls
    :func:`aeroguide.sim.simulate`); returns ``(result, durations)``."""
    if max_duration is not None and not until_settled:
        fail(["aeroguide: error: --max-duration needs --until-settled"])
    if not until_settled:
        return simulate(scenario, **kwargs), [scenario.sim.duration]
    from aeroguide.sim.settle import DEFAULT_MAX_DURATION, simulate_until_settled

    if max_duration is None:
        cap = max(DEFAULT_MAX_DURATION, scenario.sim.duration)
        return simulate_until_settled(scenario, cap, **kwargs)
    if not (max_duration < float("inf") and max_duration >= scenario.sim.duration):
        fail(
            [
                f"aeroguide: error: --max-duration {max_duration:g} must be finite and at least "
                f"sim.duration = {scenario.sim.duration:g} s"
            ]
        )
    return simulate_until_settled(scenario, max_duration, **kwargs)


def _check(result: SimResult) -> tuple[Any, str | None]:
    try:
        return result.convergence, None
    except ValueError as exc:
        return None, f"unsettled: convergence not checked: {exc}"


def convergence_warnings(result: SimResult, durations: list[float]) -> list[str]:
    """``unsettled: ...`` lines (empty when every metric settled)."""
    conv, why = _check(result)
    if conv is None:
        return [why]
    out = conv.warnings()
    if out and len(durations) > 1:
        out.append(
            f"unsettled: still not settled at --max-duration {durations[-1]:g} s "
            f"(tried {', '.join(f'{d:g}' for d in durations)} s)"
        )
    return out


def convergence_json(result: SimResult, durations: list[float]) -> dict[str, Any]:
    """The ``convergence`` block of ``simulate --json``."""
    import dataclasses

    conv, _ = _check(result)
    return {
        "checked": conv is not None,
        "converged": None if conv is None else conv.flags,
        "all_converged": None if conv is None else conv.converged,
        "duration_used": result.scenario.sim.duration,
        "durations_tried": durations,
        "checks": None if conv is None else {k: dataclasses.asdict(c) for k, c in conv.items()},
    }


def unsettled_names(result: SimResult) -> set[str]:
    """Metrics to mark in the text table."""
    conv, _ = _check(result)
    return set() if conv is None else {k for k, ok in conv.flags.items() if not ok}


def settling_json(scenario: Scenario) -> dict[str, Any] | None:
    """The ``settling`` block of ``analyze --json`` (``None`` without a steady state)."""
    from aeroguide.analysis.settling import settling_estimate

    try:
        est = settling_estimate(scenario)
    except ValueError:
        return None
    window_start = scenario.sim.duration - scenario.sim.window
    t1 = est.time_to_within(0.01)
    return {
        "tau": est.tau,
        "tau_quasi_static": est.tau_quasi_static,
        "felt_force_initial": est.felt_force_initial,
        "felt_force_steady": est.felt_force_steady,
        "time_to_within_5pct": est.time_to_within(0.05),
        "time_to_within_1pct": t1,
        "window_start": window_start,
        "settled_by_window_start": t1 <= window_start,
    }


def settling_lines(scenario: Scenario) -> list[str]:
    """Text lines of ``analyze`` on the time to settle."""
    d = settling_json(scenario)
    if d is None:
        return []
    verdict = (
        "before the metrics window starts"
        if d["settled_by_window_start"]
        else "AFTER the metrics window starts: lengthen sim.duration or use "
        "simulate --until-settled"
    )
    return [
        f"time to settle (aeroguide.analysis.settling): slowest time constant τ ≈ "
        f"{d['tau']:.3g} s (quasi-static closed form {d['tau_quasi_static']:.3g} s); the felt "
        f"force ‖f_c,xy‖ goes from {d['felt_force_initial']:.3g} N to within 5 % / 1 % of "
        f"{d['felt_force_steady']:.3g} N after ≈ {d['time_to_within_5pct']:.3g} s / "
        f"{d['time_to_within_1pct']:.3g} s, {verdict} (t = {d['window_start']:g} s)"
    ]


def unsettled_warning(sweep: Sweep) -> list[str]:
    """One ``unsettled: N of M members ...`` line for a sweep (empty when all settled), with
    the first unsettled member as the example (:mod:`aeroguide.sim.halves`)."""
    import numpy as np

    conv = sweep.convergence
    bad = [] if conv is None else np.flatnonzero(~conv.converged).tolist()
    if not bad:
        return []
    j = bad[0]
    lines = conv.describe(j)
    more = f" (and {len(lines) - 1} more metrics)" if len(lines) > 1 else ""
    return [
        f"unsettled: {len(bad)} of {len(sweep)} members have metrics still drifting in their "
        f"window ({getattr(conv, 'test', 'the two halves of the window compared')}; marked "
        f"{UNSETTLED_MARK}, "
        f"settled=false in the rows), e.g. member {j} ({sweep.label(j)}): {lines[0]}{more}"
    ]


def print_metrics(con: Any, result: SimResult, predicted: dict[str, float]) -> None:
    """The steady-state metrics table of a run (``predicted`` by name, when known), unsettled
    metrics marked :data:`UNSETTLED_MARK` with a footnote."""
    from rich.table import Table

    from aeroguide.cli.common import METRIC_INFO, fmt
    from aeroguide.sim.adaptation_result import adaptation_metric_info

    table = Table(title=f"steady-state metrics over the final {result.window:g} s window")
    for name, kw in (("metric", {}), ("quantity", {}), ("simulated", {"justify": "right"}),
                     ("predicted", {"justify": "right"}), ("unit", {})):  # fmt: skip
        table.add_column(name, no_wrap=True, **kw)
    unsettled = unsettled_names(result)
    for name, value in result.metrics.items():
        unit, meaning = METRIC_INFO.get(name) or adaptation_metric_info(name)
        mark = UNSETTLED_MARK if name in unsettled else ""
        table.add_row(name, meaning, fmt(value) + mark, fmt(predicted.get(name)), unit)
    con.print(table)
    if unsettled:
        con.print(f"{UNSETTLED_MARK} still drifting in the window (unsettled: on stderr)")
