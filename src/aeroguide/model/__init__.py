"""Plant models of section MODELING: human, cable, robot and the coupled system.

Each equation is written once, as a compiled (numba) function on flat arrays, so that the
fast simulator and the reference ``solve_ivp`` path evaluate the same code. Thin NumPy-facing
wrappers take :class:`aeroguide.params.Scenario` objects.
"""

from aeroguide.model.cable import cable_force, cable_potential, tension
from aeroguide.model.system import ground_reaction, pack_plant, rhs

__all__ = ["cable_force", "cable_potential", "ground_reaction", "pack_plant", "rhs", "tension"]
