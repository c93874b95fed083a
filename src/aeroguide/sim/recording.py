"""What a single run records: the samples of the trajectory, apart from the integration.

The loop integrates every physics step ``sim.dt`` and sums the metrics of the final window
over every one of them (:mod:`aeroguide.analysis.metric_sums`, in the loop); what it stores
is separate. A trajectory (:func:`aeroguide.sim.simulate`, ``trajectory=True``) holds a
sample every ``sim.record_dt`` seconds (:attr:`aeroguide.params.SimParams.record_every`
physics steps; default 0.01 s, 100 Hz; ``sim.record_dt = 0`` every physics step) and the
final one. Without a trajectory (``trajectory=False``: ``aeroguide simulate`` without
``--out``, ``--bag`` or ``--live``) the run keeps only what the convergence check of
:attr:`aeroguide.SimResult.convergence` reads, the samples of the metrics window at the same
period, thinned to at most :data:`CHECK_SAMPLES` (a sample every ``n · record_every``
steps, the smallest such ``n``): its memory does not grow with the duration.

Examples
--------
>>> from aeroguide import Scenario
>>> sim = Scenario().sim  # 60 s at 1 ms, window the last 30 s
>>> record_plan(sim, trajectory=True)
(10, 0, 6001)
>>> record_plan(sim, trajectory=False)
(10, 30000, 3001)
>>> long = Scenario().with_updates({"sim.duration": 36000.0}).sim
>>> every, first, n = record_plan(long, trajectory=False)
>>> every, first, n <= CHECK_SAMPLES + 1
(550, 18000000, True)
"""

from __future__ import annotations

import math

from aeroguide.params import SimParams

__all__ = ["CHECK_SAMPLES", "MAX_STEPS", "record_plan", "window_start"]

CHECK_SAMPLES = 1 << 15
"""Most samples a run without a trajectory keeps for the convergence check (32,768: 6 MB;
the check's ten blocks then hold some 3,000 samples each)."""

MAX_STEPS = 1 << 62
"""Most physics steps of one run (the loop counts them in 64-bit integers)."""


def window_start(sim: SimParams) -> int:
    """Index of the first sample of the metrics window (``win_start`` of
    :func:`aeroguide.sim.packing.scenario_arrays`, from which the loops sum the metrics)."""
    return max(sim.n_steps - round(sim.window / sim.dt), 0)


def record_plan(sim: SimParams, *, trajectory: bool) -> tuple[int, int, int]:
    """``(every, first, n_rec)``: the loop stores the samples ``k = first + i·every`` and the
    last one, ``n_rec`` rows in all (see the module notes).

    Raises
    ------
    ValueError
        If the run has more than :data:`MAX_STEPS` physics steps.
    """
    n, every = sim.n_steps, sim.record_every
    if n > MAX_STEPS:
        raise ValueError(
            f"sim.duration = {sim.duration:g} s at sim.dt = {sim.dt:g} s is {n:.3g} physics "
            f"steps, more than one run can count ({MAX_STEPS:.3g})"
        )
    first = 0
    if not trajectory:
        first = window_start(sim)
        every *= max(1, math.ceil(((n - first) // every + 1) / CHECK_SAMPLES))
    span = n - first
    return every, first, span // every + 1 + (1 if span % every else 0)
