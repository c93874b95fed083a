"""Closed-loop simulation: the compiled fixed-step simulator and the solve_ivp reference.

The reference path (:mod:`aeroguide.sim.reference`, SciPy's integrators) is imported on first
use, so that running the compiled simulator does not pay for loading ``scipy.integrate``.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING

from aeroguide.sim.result import METRIC_NAMES, BatchResult, SimResult
from aeroguide.sim.simulate import scenario_grid, simulate, simulate_batch

if TYPE_CHECKING:
    from aeroguide.sim.reference import closed_loop_rhs, simulate_reference

__all__ = [
    "METRIC_NAMES",
    "BatchResult",
    "SimResult",
    "closed_loop_rhs",
    "scenario_grid",
    "simulate",
    "simulate_batch",
    "simulate_reference",
]


def __getattr__(name: str):
    if name in ("closed_loop_rhs", "simulate_reference"):
        value = getattr(import_module("aeroguide.sim.reference"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'aeroguide.sim' has no attribute {name!r}")
