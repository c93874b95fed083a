"""The one table of steady-state metrics: name, unit, definition, running sums, finalisation.

Every metric a simulator, the SIL plant or the bag evaluator reports is declared once here:
its name (a public JSON key), unit, definition, the running sums over the metrics window it
is computed from and how it is finalised from them (``kind``). The numbers are made in two
steps everywhere (:mod:`aeroguide.analysis.metric_sums`):

1. **accumulation**, once per physics-step sample of the window: the compiled loops (single
   run ``sim.kernel``, SIMD batch ``sim.lanes``, realistic ``sim.realistic_kernel``, the SIL
   plant ``sim.plant``) call the one inlinable ``sample_terms`` and add its terms to their
   running sums; arrays of samples (a recorded trajectory, the plant's log, a bag) give the
   same sums through ``sample_sums``;
2. **finalisation**, once, by ``finalise`` from this table, for floats or arrays of sums.

The sums (``n`` samples; ``speed`` Σ‖v_H,xy‖, ``speed2`` Σ‖v_H,xy‖², ``force`` Σ‖f_c,xy‖,
``err`` Σ‖γ_xy − f_c,xy‖, ``err2`` its squares, ``slack`` samples with zero tension, then the
realistic simulator's ``near``, ``track``, ``verr2``, ``nve``, ``gstop``) are over the samples
``t_k ≥ T − window``. ``stop_and_go_cycles`` is an event count on the recorded speed, not a
running sum (``aeroguide.analysis.metrics.stop_and_go_cycles``): ``kind = "events"``.

Pure data, no numpy: the CLI reads units and meanings from here without loading the
numerics.

Examples
--------
>>> METRICS["human_speed_std"].unit, METRICS["human_speed_std"].sums
('m/s', ('n', 'speed', 'speed2'))
>>> info(["slack_fraction"])
{'slack_fraction': ('1', 'slack time share')}
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Literal

__all__ = ["METRICS", "STEADY", "Metric", "help_text", "info", "markdown_table"]


@dataclass(frozen=True)
class Metric:
    """One steady-state metric over the final window ``sim.window``.

    Attributes
    ----------
    name : str
        Key in every metrics dict and JSON output.
    unit : str
        SI unit (``1`` for shares and counts).
    short : str
        A few words, for tables (CLI output).
    definition : str
        The definition over the window's physics-step samples ``t_k ≥ T − window``.
    kind : {"mean", "std", "rms", "events"}
        Finalisation from ``sums``: ``mean`` = Σx / n; ``std`` (population) =
        √max(Σx² / n − (Σx / n)², 0); ``rms`` = √(Σx² / n), NaN when n = 0; ``count`` = Σx
        (events counted in the loop); ``events``: not a running sum.
    sums : tuple of str
        The running sums, count first: ``(n, Σx)``, ``(n, Σx, Σx²)`` or ``(n, Σx²)``.
    """

    name: str
    unit: str
    short: str
    definition: str
    kind: Literal["mean", "std", "rms", "count", "events"]
    sums: tuple[str, ...]


METRICS: dict[str, Metric] = {
    m.name: m
    for m in (
        Metric("human_speed_mean", "m/s", "mean ‖v_H,xy‖",
               "mean of the human's planar speed ‖v_H,xy‖ (`eqn:humanModel`)",
               "mean", ("n", "speed")),
        Metric("human_speed_std", "m/s", "std ‖v_H,xy‖",
               "population standard deviation of ‖v_H,xy‖",
               "std", ("n", "speed", "speed2")),
        Metric("cable_force_planar_mean", "N", "mean ‖f_c,xy‖",
               "mean planar cable force the human feels, ‖f_c,xy‖ (`eqn:cableForce`)",
               "mean", ("n", "force")),
        Metric("force_error_mean", "N", "mean ‖γ_xy−f_c,xy‖",
               "mean gap ‖γ_xy − f_c,xy‖ between the desired (saturated) guidance force γ "
               "(`eqn:controller`, `eqn:controllerVelFeedback`) and the felt one",
               "mean", ("n", "err")),
        Metric("force_error_std", "N", "std ‖γ_xy−f_c,xy‖",
               "population standard deviation of ‖γ_xy − f_c,xy‖",
               "std", ("n", "err", "err2")),
        Metric("slack_fraction", "1", "slack time share",
               "share of samples with zero cable tension (‖l_c‖ ≤ l̄_c)",
               "mean", ("n", "slack")),
        Metric("near_zero_force_fraction", "1", "share ‖f_c,xy‖ < f_near (0.3 N)",
               "share of samples with ‖f_c,xy‖ < f_near (realistic simulator, default 0.3 N)",
               "mean", ("n", "near")),
        Metric("stop_and_go_cycles", "1", "stop-and-go cycles",
               "walking → stopped → walking cycles of the human's planar speed (hysteresis "
               "0.02 / 0.05 m/s, stops ≥ 0.3 s)",
               "events", ()),
        Metric("tracking_error_mean", "m", "mean ‖p_V − p_ref‖",
               "mean distance of the vehicle from its target (set-point plus the δ rendering "
               "error)",
               "mean", ("n", "track")),
        Metric("velocity_estimate_rmse", "m/s", "RMS error of v_H read",
               "RMS of the planar error of the v_H the law reads, over the samples at which "
               "the node had an estimate (NaN without one)",
               "rms", ("nve", "verr2")),
        Metric("gate_stops", "1", "subject's gate stops",
               "walk → stop switches of the reactive subject's stop/go gate (it stops when the "
               "delayed felt force drops below f_perceive; realistic simulator; 0 for a "
               "passive human, which has no gate)",
               "count", ("n", "gstop")),
    )
}  # fmt: skip
"""Every metric, by name, in report order. The first six are every simulator's
(``aeroguide.state.METRIC_NAMES``), the rest the realistic simulator's and the bag
evaluator's."""

STEADY = tuple(METRICS)[:6]
"""The six metrics of every simulator (equal to ``aeroguide.state.METRIC_NAMES``)."""


def info(names: Iterable[str] | None = None) -> dict[str, tuple[str, str]]:
    """``{name: (unit, short meaning)}`` of ``names`` (default all), for the CLI's tables."""
    return {n: (METRICS[n].unit, METRICS[n].short) for n in (METRICS if names is None else names)}


def markdown_table() -> str:
    """The table as markdown, as rendered in ``docs/conventions.md`` ("Metrics"; a test
    checks that the docs hold this exact text)."""
    rows = ["| metric | unit | definition | finalised from |", "|---|---|---|---|"]
    for m in METRICS.values():
        forms = {"mean": "Σx / n", "std": "√(Σx²/n − (Σx/n)²)", "rms": "√(Σx²/n)", "count": "Σx"}
        how = forms.get(m.kind)
        src = f"{how}, sums {', '.join(m.sums)}" if how else "event count on the speed"
        rows.append(f"| `{m.name}` | {m.unit} | {m.definition} | {src} |")
    return "\n".join(rows) + "\n"


def help_text(names: Iterable[str] | None = None) -> str:
    """The metrics ``names`` (default all) with unit and meaning in one paragraph, for a
    command's ``--help`` (a typer epilog)."""
    items = "; ".join(f"{n} ({u}) {short}" for n, (u, short) in info(names).items())
    return f"Metrics over the final window sim.window (docs/conventions.md, Metrics): {items}."
