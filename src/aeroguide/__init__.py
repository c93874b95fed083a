"""aeroguide: force-based guidance of a walking human by a tethered aerial robot.

The system of Allenspach et al., "Human-State-Aware Controller for a Tethered Aerial Robot
Guiding a Human by Physical Interaction" (RA-L 2022), which extends Tognon et al. (T-RO 2021):
a human mass–damper walker, a unilateral-spring cable and an admittance-controlled drone,
guided by the robot-state law Γ or the human-state-aware law Γ_H = Γ + B_A v_H.

The public API is curated here; see ``docs/conventions.md`` for the calling convention.

Examples
--------
>>> import aeroguide as ag
>>> res = ag.simulate(ag.Scenario().with_updates({"sim.duration": 2.0}))
>>> res.x.shape  # 2 s integrated at sim.dt = 1 ms, recorded at sim.record_dt = 0.01 s
(201, 12)
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING

__version__ = "0.1.0"

# Public names and the module each lives in. They are imported on first use, so that
# ``import aeroguide`` (and ``aeroguide --help``) does not pay for numba and SciPy.
_EXPORTS = {
    "CableParams": "aeroguide.params",
    "ControllerParams": "aeroguide.params",
    "HumanParams": "aeroguide.params",
    "InitialParams": "aeroguide.params",
    "ReferenceParams": "aeroguide.params",
    "RobotParams": "aeroguide.params",
    "Scenario": "aeroguide.params",
    "SimParams": "aeroguide.params",
    "SimResult": "aeroguide.sim.response",
    "Signals": "aeroguide.sim.response",
    "BatchResult": "aeroguide.sim.result",
    "CoarseStepError": "aeroguide.sim.gating",
    "UnstableScenarioError": "aeroguide.sim.gating",
    "simulate": "aeroguide.sim.simulate",
    "simulate_batch": "aeroguide.sim.simulate",
    "scenario_grid": "aeroguide.sim.simulate",
    "simulate_reference": "aeroguide.sim.reference",
    "simulate_realistic": "aeroguide.sim.realistic",
    "Realism": "aeroguide.realism",
    "Subject": "aeroguide.realism",
}
__all__ = [
    "BatchResult",
    "CableParams",
    "CoarseStepError",
    "ControllerParams",
    "HumanParams",
    "InitialParams",
    "Realism",
    "ReferenceParams",
    "RobotParams",
    "Scenario",
    "Signals",
    "SimParams",
    "SimResult",
    "Subject",
    "UnstableScenarioError",
    "scenario_grid",
    "simulate",
    "simulate_batch",
    "simulate_realistic",
    "simulate_reference",
]

if TYPE_CHECKING:
    from aeroguide.params import (
        CableParams,
        ControllerParams,
        HumanParams,
        InitialParams,
        ReferenceParams,
        RobotParams,
        Scenario,
        SimParams,
    )
    from aeroguide.realism import Realism, Subject
    from aeroguide.sim.gating import CoarseStepError, UnstableScenarioError
    from aeroguide.sim.realistic import simulate_realistic
    from aeroguide.sim.reference import simulate_reference
    from aeroguide.sim.response import Signals, SimResult
    from aeroguide.sim.result import BatchResult
    from aeroguide.sim.simulate import scenario_grid, simulate, simulate_batch


def __getattr__(name: str):
    try:
        module = _EXPORTS[name]
    except KeyError:
        raise AttributeError(f"module 'aeroguide' has no attribute {name!r}") from None
    value = getattr(import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_EXPORTS])
