"""The ``"linear"`` block of ``aeroguide analyze`` (:mod:`aeroguide.analysis.linear_report`):
``--realistic``, the JSON block and the text lines.

``--realistic`` analyses the guidance node's sampled loop with the realism of the scenario
(today :class:`aeroguide.realism.Realism`'s defaults: the scenario file has no realism section
yet); its sensors need a physics step that divides their periods and latencies, e.g.
``--set sim.dt=0.00125 --set sim.control_dt=0.01`` as ``aeroguide reproduce`` uses.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated, Any

import typer

if TYPE_CHECKING:
    from aeroguide.params import Scenario
    from aeroguide.realism import Realism

__all__ = ["RealisticOpt", "linear_block", "linear_lines"]

RealisticOpt = Annotated[
    bool,
    typer.Option(
        "--realistic",
        help="Linear analysis of the guidance node's sampled loop with realistic sensors, "
        "velocity estimator and vehicle tracking (default realism; needs a sim.dt that fits "
        "the sensors, e.g. --set sim.dt=0.00125 --set sim.control_dt=0.01).",
    ),
]


def linear_block(
    scenario: Scenario, realistic: bool, realism: Realism | None = None, subject: Any = None
) -> dict[str, Any]:
    """The ``"linear"`` dictionary, or ``{"unavailable": reason}``; a reactive ``subject``
    (``--realistic`` with ``realism.subject.kind = "reactive"``) is analysed in the loop."""
    from aeroguide.analysis.linear_report import linear_report

    if realistic and realism is None:
        from aeroguide.realism import Realism

        realism = Realism()
    from aeroguide.analysis.linear_report import NoSteadyWalkError

    try:
        return linear_report(scenario, realism if realistic else None, subject).as_dict()
    except NoSteadyWalkError as exc:  # a finding about a valid scenario (exit 1), not bad input
        return {"model": "node", "walk": False, "stable": None, "reason": str(exc)}
    except ValueError as exc:
        if realistic:
            from aeroguide.cli.common import fail

            fail([f"error: --realistic: {exc}"])
        return {"unavailable": str(exc)}


def _num(x, unit: str, none: str) -> str:
    return none if x is None else f"{x:.4g}{unit}"


def linear_lines(block: dict[str, Any]) -> list[str]:
    """Text lines of the block."""
    if "unavailable" in block:
        return [f"linear analysis unavailable: {block['unavailable']}"]
    if block.get("walk") is False:
        return [f"linear (node model, reactive subject): NO STEADY WALK: {block['reason']}"]
    b = block
    verdict = "stable" if b["stable"] else "UNSTABLE"
    where = (
        f"spectral radius {b['spectral_radius']:.9g} per {b['control_period_s']:.4g} s"
        if b["spectral_radius"] is not None
        else f"spectral abscissa {b['spectral_abscissa']:.4g} 1/s"
    )
    lo, hi = b["b_a_search"]
    lines = [
        f"linear ({b['model']} model, about the {b['operating_point']} point): {verdict}, "
        f"{where}; continuous spectral abscissa {b['spectral_abscissa']:.4g} 1/s (slowest "
        "mode of all, the heading included)",
        f"  dominant in-plane (felt-force) time constant {b['dominant_time_constant_s']:.4g} s "
        f"(ω = {b['dominant_frequency_rad_s']:.3g} rad/s); settling (5 %) "
        + _num(b["settling_time_s"], " s", "n/a"),
        f"  stable b_A: {_num(b['min_stable_b_a'], '', f'{lo:g} (search floor)')} to "
        f"{_num(b['max_stable_b_a'], '', f'{hi:g} (search cap)')} kg/s, the rest fixed"
        f"; paper's sufficient bound for Γ_H 4·b_H = {b['paper_bound_b_a']:.4g} kg/s",
    ]
    if b.get("subject"):
        z, w = b["least_damping_ratio"], b["least_damped_frequency_rad_s"]
        mode = "none" if z is None else f"ζ = {z:.3g} at ω = {w:.3g} rad/s"
        lines.append(
            f"  subject {b['subject']}; least damped lingering mode {mode} (lightly damped: "
            "ζ < 0.1; stop/go gate and oscillation detector are not linear)"
        )
    return lines
