"""The gating rule at the command line (:mod:`aeroguide.sim.gating`, the API's own rule).

:func:`gate_or_fail` refuses (exit status 2) what :func:`aeroguide.sim.gating.gate` refuses,
naming each failed condition and the flag that lets it through (``--allow-unstable``,
``--allow-coarse-step``), and returns the allowed failures as warnings. :func:`refusals`
lists what would be refused; ``analyze`` and ``scenario check`` exit with
:data:`EXIT_CHECK_FAILED` (1) exactly when it is not empty, i.e. when ``simulate`` would
refuse the scenario.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from aeroguide.cli.common import fail

if TYPE_CHECKING:
    from aeroguide.params import Scenario

__all__ = ["EXIT_CHECK_FAILED", "gate_or_fail", "refusal_lines", "refusals"]

EXIT_CHECK_FAILED = 1
"""Exit status of ``analyze`` / ``scenario check`` when a required condition fails."""


def refusal_lines(exc: Exception, step_keys: str = "sim.dt (or sim.control_dt)") -> list[str]:
    """The CLI's message for a refused scenario: the API's, with the CLI flag as the hint
    (``step_keys``: how the command calls the step settings)."""
    from aeroguide.sim.gating import CoarseStepError

    first, *rest = getattr(exc, "detail", str(exc)).splitlines()
    if isinstance(exc, CoarseStepError):
        hint = f"Lower {step_keys}, or rerun with --allow-coarse-step."
    else:
        hint = "Rerun with --allow-unstable to simulate anyway."
    return [f"aeroguide: error: {first}", *rest, hint]


def gate_or_fail(
    scenarios: Sequence[Scenario],
    *,
    allow_unstable: bool = False,
    allow_coarse_step: bool = False,
) -> list[str]:
    """:func:`aeroguide.sim.gating.gate`, exiting with status 2 and the reasons if refused."""
    from aeroguide.sim.gating import RefusedScenarioError, gate

    try:
        return gate(scenarios, allow_unstable=allow_unstable, allow_coarse_step=allow_coarse_step)
    except RefusedScenarioError as exc:
        fail(refusal_lines(exc))


def refusals(scenario: Scenario) -> list[str]:
    """Everything :func:`gate_or_fail` would refuse the scenario for, as tagged lines
    (``"unstable: ..."``, ``"coarse step: ..."``); empty if ``simulate`` accepts it."""
    from aeroguide.sim.gating import gate

    return gate([scenario], allow_unstable=True, allow_coarse_step=True)


def step_size_report(scenario: Scenario) -> dict:
    """The step-size check of ``analyze`` as a JSON-ready dict
    (:func:`aeroguide.analysis.step_size.step_size_check`)."""
    import math

    from aeroguide.analysis.step_size import SAFETY, step_size_check

    c = step_size_check(scenario)

    def finite(v):
        return v if v is None or math.isfinite(v) else None

    return {
        "ok": c.ok,
        "method": c.method,
        "dt": c.dt,
        "control_dt": c.control_dt,
        "fastest_mode_rad_s": c.fastest_mode,
        "fastest_eigenvalue": [c.fastest_eigenvalue.real, c.fastest_eigenvalue.imag],
        "time_constant_s": finite(c.time_constant),
        "dt_limit": c.dt_limit,
        "control_dt_limit": finite(c.control_dt_limit),
        "safety_factor": SAFETY,
        "summary": c.describe(),
        "reasons": list(c.reasons),
    }


def print_step_size(con, report: dict) -> None:
    """The text form of :func:`step_size_report` for ``analyze``."""
    verdict = "ok" if report["ok"] else "TOO COARSE"
    con.print(f"step size ({report['method']}, dt = {report['dt']:g} s): {verdict}")
    con.print(f"  {report['summary'].split(' — ')[0]}")
    for r in report["reasons"]:
        con.print(f"  - {r}")
