"""Closed-loop simulation: the compiled fixed-step simulator of the paper's model, the
solve_ivp reference, and the realistic simulator (sensors, estimator, tracking, subjects).

:func:`simulate`, :func:`simulate_batch` and :func:`simulate_realistic_batch` refuse what the
gating rule refuses (:mod:`aeroguide.sim.gating`): :class:`UnstableScenarioError` and
:class:`CoarseStepError`, both :class:`ValueError`.

The reference path (:mod:`aeroguide.sim.reference`, SciPy's integrators) and the realistic
simulator (:mod:`aeroguide.sim.realistic`) are imported on first use, so that running the
compiled simulator does not pay for loading them.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING

from aeroguide.sim.gating import CoarseStepError, UnstableScenarioError
from aeroguide.sim.response import Signals, SimResult
from aeroguide.sim.result import METRIC_NAMES, BatchResult
from aeroguide.sim.simulate import scenario_grid, simulate, simulate_batch

if TYPE_CHECKING:
    from aeroguide.sim.realistic import simulate_realistic, simulate_realistic_batch
    from aeroguide.sim.reference import closed_loop_rhs, simulate_reference

_LAZY = {
    "closed_loop_rhs": "aeroguide.sim.reference",
    "simulate_reference": "aeroguide.sim.reference",
    "simulate_realistic": "aeroguide.sim.realistic",
    "simulate_realistic_batch": "aeroguide.sim.realistic",
}

__all__ = [
    "METRIC_NAMES",
    "BatchResult",
    "CoarseStepError",
    "Signals",
    "SimResult",
    "UnstableScenarioError",
    "closed_loop_rhs",
    "scenario_grid",
    "simulate",
    "simulate_batch",
    "simulate_realistic",
    "simulate_realistic_batch",
    "simulate_reference",
]


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'aeroguide.sim' has no attribute {name!r}")
