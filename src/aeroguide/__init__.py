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
>>> res.x.shape
(2001, 12)
"""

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
from aeroguide.sim.result import SimResult
from aeroguide.sim.simulate import simulate, simulate_batch

__all__ = [
    "CableParams",
    "ControllerParams",
    "HumanParams",
    "InitialParams",
    "ReferenceParams",
    "RobotParams",
    "Scenario",
    "SimParams",
    "SimResult",
    "simulate",
    "simulate_batch",
]
__version__ = "0.1.0"
