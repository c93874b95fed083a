"""Run a scenario until its steady-state metrics have settled (``simulate --until-settled``).

:func:`simulate_until_settled` reruns the scenario from its initial state with the duration
doubled until the drift test of :mod:`aeroguide.analysis.convergence` passes for every metric,
or until ``max_duration`` (default :data:`DEFAULT_MAX_DURATION`, the last attempt runs exactly
to it). A window left at its default (``sim.metrics_window`` unset: the last half) grows with
the run; an explicit one keeps its length. A rerun from the start rather than a continuation
from the final state keeps the result that of one plain run of the returned scenario: goals,
time stamps and the window are exactly those of ``simulate(result.scenario)``.
"""

from __future__ import annotations

from typing import Any

from aeroguide.params import Scenario
from aeroguide.sim.result import SimResult
from aeroguide.sim.simulate import simulate

__all__ = ["DEFAULT_MAX_DURATION", "simulate_until_settled"]

DEFAULT_MAX_DURATION = 600.0
"""Default cap of the extended duration [s] (10 min of simulated time; the trajectory at the
default ``sim.record_dt`` then takes about 11 MB, and none is kept with ``trajectory=False``)."""


def simulate_until_settled(
    scenario: Scenario, max_duration: float = DEFAULT_MAX_DURATION, **kwargs: Any
) -> tuple[SimResult, list[float]]:
    """Simulate, doubling ``sim.duration`` until every metric has settled.

    Parameters
    ----------
    scenario : Scenario
        Its ``sim.duration`` is the first attempt.
    max_duration : float
        Longest duration tried [s], ≥ ``sim.duration``.
    **kwargs
        Passed on to :func:`aeroguide.sim.simulate`.

    Returns
    -------
    result : SimResult
        The last run; ``result.scenario.sim.duration`` is the duration used and
        ``result.convergence.converged`` whether it settled within ``max_duration``.
    durations : list of float
        Every duration run [s], in order.

    Raises
    ------
    ValueError
        If ``max_duration`` is not finite or below ``sim.duration``.

    Examples
    --------
    Under Γ at the defaults the slowest time constant is about 3 s: 10 s are not enough.

    >>> res, tried = simulate_until_settled(Scenario().with_updates({"sim.duration": 10.0}))
    >>> tried, res.convergence.converged, res.scenario.sim.duration
    ([10.0, 20.0, 40.0], True, 40.0)
    """
    duration = scenario.sim.duration
    if not (max_duration == max_duration and max_duration < float("inf")):
        raise ValueError(f"max_duration must be finite [s], got {max_duration}")
    if max_duration < duration:
        raise ValueError(
            f"max_duration = {max_duration:g} s must not be below sim.duration = {duration:g} s"
        )
    tried: list[float] = []
    while True:
        s = scenario if duration == scenario.sim.duration else _with_duration(scenario, duration)
        result = simulate(s, **kwargs)
        tried.append(duration)
        if result.convergence.converged or duration >= max_duration:
            return result, tried
        duration = min(2.0 * duration, max_duration)


def _with_duration(scenario: Scenario, duration: float) -> Scenario:
    return scenario.with_updates({"sim.duration": duration})
