"""One gating rule for every simulator entry point, the API and the CLI alike.

A scenario is *refused* when it fails a required sufficient stability condition of the paper
(:func:`aeroguide.analysis.stability.unstable_reasons`) or when its physics step or control
period is too coarse for its fastest modes (:func:`aeroguide.analysis.step_size.
coarse_step_reasons`). :func:`aeroguide.sim.simulate`, :func:`aeroguide.sim.simulate_batch`
and :func:`aeroguide.sim.simulate_realistic_batch` call :func:`gate` and raise
:class:`UnstableScenarioError` or :class:`CoarseStepError` (both :class:`ValueError`) unless
``allow_unstable=True`` / ``allow_coarse_step=True``; the CLI commands call the same
:func:`gate` and turn the exceptions into exit status 2, and the allowed failures into
warnings (``"unstable: ..."``, ``"coarse step: ..."``). ``aeroguide analyze`` and
``aeroguide scenario check`` exit with status 1 exactly when :func:`gate` would refuse.

Both checks are computed once per distinct combination of the scenario sections they read
(members of a :func:`~aeroguide.params.dotted_grid` share section objects).

Examples
--------
>>> from aeroguide.params import Scenario
>>> gate([Scenario()])
[]
>>> bad = Scenario().with_updates({"controller.law": "gamma_h", "robot.b_a": 150.0})
>>> gate([bad])
Traceback (most recent call last):
...
aeroguide.sim.gating.UnstableScenarioError: the scenario fails the paper's stability ...
>>> gate([bad], allow_unstable=True)[0][:9]
'unstable:'
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from aeroguide.analysis.stability_many import unstable_reasons_many
from aeroguide.analysis.step_size import coarse_step_reasons_many
from aeroguide.params import Scenario

__all__ = [
    "CoarseStepError",
    "RefusedScenarioError",
    "UnstableScenarioError",
    "coarse_reasons_of",
    "gate",
    "unstable_reasons_of",
]

STABILITY_SECTIONS = ("human", "robot", "controller")
"""Sections :func:`~aeroguide.analysis.stability.unstable_reasons` reads."""
STEP_SECTIONS = ("human", "cable", "robot", "controller", "reference", "initial", "sim")
"""Sections :func:`~aeroguide.analysis.step_size.coarse_step_reasons` reads."""


class RefusedScenarioError(ValueError):
    """A scenario the gating rule refuses; base of the two errors below.

    Attributes
    ----------
    members : list of int
        Indices of the refused scenarios in the input.
    reasons : list of tuple of str
        Per input scenario, the failed rules (empty for the accepted ones).
    detail : str
        The message without its closing hint (how to let the scenario through).
    """

    def __init__(self, detail: str, hint: str, members: list[int], reasons: list[tuple[str, ...]]):
        super().__init__(f"{detail}\n{hint}")
        self.detail = detail
        self.members = members
        self.reasons = reasons


class UnstableScenarioError(RefusedScenarioError):
    """A scenario fails a required stability condition of the paper (reasons from
    :func:`~aeroguide.analysis.stability.unstable_reasons`)."""


class CoarseStepError(RefusedScenarioError):
    """A scenario's ``sim.dt`` or ``sim.control_dt`` is too coarse for its fastest modes
    (reasons from :func:`~aeroguide.analysis.step_size.coarse_step_reasons`)."""


def _memo_many(scenarios: Sequence[Scenario], fn: Callable, sections: tuple[str, ...]) -> list:
    """``fn(unique)`` once per distinct combination of ``sections`` objects, spread back."""
    first: dict[tuple[int, ...], int] = {}
    where = []
    for s in scenarios:
        key = tuple(id(getattr(s, n)) for n in sections)
        where.append(first.setdefault(key, len(first)))
    unique = [None] * len(first)
    for s, k in zip(scenarios, where, strict=True):
        unique[k] = s
    values = fn(unique)
    return [values[k] for k in where]


def unstable_reasons_of(scenarios: Sequence[Scenario]) -> list[tuple[str, ...]]:
    """:func:`~aeroguide.analysis.stability.unstable_reasons` per scenario (memoised,
    vectorised: :func:`~aeroguide.analysis.stability_many.unstable_reasons_many`)."""
    return _memo_many(scenarios, unstable_reasons_many, STABILITY_SECTIONS)


def coarse_reasons_of(
    scenarios: Sequence[Scenario], tracking: tuple[float, float] | None = None
) -> list[tuple[str, ...]]:
    """:func:`~aeroguide.analysis.step_size.coarse_step_reasons` per scenario (memoised,
    vectorised); ``tracking`` as :func:`~aeroguide.analysis.step_size.step_size_check`."""
    return _memo_many(scenarios, lambda u: coarse_step_reasons_many(u, tracking), STEP_SECTIONS)


def _message(what: str, scenarios, reasons, bad: list[int]) -> str:
    if len(scenarios) == 1:
        lines = [f"the scenario {what}:", *(f"  - {r}" for r in reasons[bad[0]])]
    else:
        lines = [f"{len(bad)} of {len(scenarios)} scenarios {what}:"]
        for j in bad[:5]:
            lines.append(f"  scenario {j} ({scenarios[j].name!r}): {'; '.join(reasons[j])}")
        if len(bad) > 5:
            lines.append(f"  ... and {len(bad) - 5} more")
    return "\n".join(lines)


def gate(
    scenarios: Sequence[Scenario],
    *,
    allow_unstable: bool = False,
    allow_coarse_step: bool = False,
    tracking: tuple[float, float] | None = None,
    warn: bool = True,
) -> list[str]:
    """Refuse scenarios that fail a required stability condition or the step-size check.

    Parameters
    ----------
    scenarios : sequence of Scenario
    allow_unstable, allow_coarse_step : bool
        Let the failures through; they are returned as warnings instead.
    tracking : (k_p, k_v), optional
        Realistic vehicle tracking gains (:func:`~aeroguide.analysis.step_size.
        step_size_check`).
    warn : bool
        Compute the allowed checks too, for the warnings (``False``: an allowed check is
        skipped and returns no warning; what the simulators do).

    Returns
    -------
    list of str
        Warnings for the allowed failures, ``"unstable: ..."`` and ``"coarse step: ..."``
        (members of a batch prefixed by their index), de-duplicated.

    Raises
    ------
    UnstableScenarioError
        A member fails a required stability condition and ``allow_unstable`` is false
        (checked first).
    CoarseStepError
        A member's step or control period is too coarse and ``allow_coarse_step`` is false.
    TypeError
        A member is not a :class:`~aeroguide.params.Scenario` (e.g. a scenario's name or a
        file name).
    """
    scenarios = list(scenarios)
    for s in scenarios:
        if not isinstance(s, Scenario):
            raise TypeError(
                f"expected a Scenario, got {type(s).__name__} {s!r:.60}: build one with "
                "aeroguide.Scenario() or, from a TOML file, "
                "aeroguide.io.scenario_file.load_scenario(path)"
            )
    none: list[tuple[str, ...]] = [()] * len(scenarios)
    unstable = unstable_reasons_of(scenarios) if warn or not allow_unstable else none
    coarse = coarse_reasons_of(scenarios, tracking) if warn or not allow_coarse_step else none
    checks: list[tuple[Any, ...]] = [
        (unstable, allow_unstable, UnstableScenarioError, "unstable",
         "fails the paper's stability conditions" if len(scenarios) == 1
         else "fail the paper's stability conditions",
         "Pass allow_unstable=True (CLI: --allow-unstable) to simulate anyway."),
        (coarse, allow_coarse_step, CoarseStepError, "coarse step",
         "has a step too coarse for its fastest modes" if len(scenarios) == 1
         else "have a step too coarse for their fastest modes",
         "Lower sim.dt / sim.control_dt, or pass allow_coarse_step=True (CLI: "
         "--allow-coarse-step) to simulate anyway."),
    ]  # fmt: skip
    warnings: list[str] = []
    for reasons, allowed, error, tag, what, hint in checks:
        bad = [j for j, r in enumerate(reasons) if r]
        if not bad:
            continue
        if not allowed:
            raise error(_message(what, scenarios, reasons, bad), hint, bad, reasons)
        for j in bad:
            prefix = "" if len(scenarios) == 1 else f"scenario {j}: "
            for r in reasons[j]:
                if (w := f"{tag}: {prefix}{r}") not in warnings:
                    warnings.append(w)
    return warnings
