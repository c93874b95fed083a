"""Closed-loop simulation: the compiled fixed-step simulator and the solve_ivp reference."""

from aeroguide.sim.reference import closed_loop_rhs, simulate_reference
from aeroguide.sim.result import METRIC_NAMES, BatchResult, SimResult
from aeroguide.sim.simulate import scenario_grid, simulate, simulate_batch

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
