"""Closed-loop simulation: the compiled fixed-step simulator and the solve_ivp reference."""


from aeroguide.sim.result import METRIC_NAMES, BatchResult, SimResult
from aeroguide.sim.simulate import scenario_grid, simulate, simulate_batch

__all__ = [
    "METRIC_NAMES",
    "BatchResult",
    "SimResult",
    "scenario_grid",
    "simulate",
    "simulate_batch",

]
