"""How the vehicle follows the admittance reference (section EXPERIMENTAL VALIDATION).

The paper's drone runs the admittance filter (``eqn:admittance``) and an MPC position
controller (Kamel et al., 2017, cited as ``2012-KamStaAleSie``) "effectively rendering the
closed loop dynamics (eqn:admittance), while respecting the UAV's actuation limits". The
admittance filter integrates a reference ``(p_ref, v_ref)`` from the *measured* force; the
vehicle tracks it with finite bandwidth. The MPC itself is not modelled: its closed loop is
replaced by a cascaded second-order tracking model with velocity feed-forward::

    v_cmd = sat_{v_max}( v_ref + (ω_n / 2ζ) (p_ref − p_V) )
    a_V   = sat_{a_max}( 2ζω_n (v_cmd − v_V) )

which without saturation is ``a_V = ω_n² (p_ref − p_V) + 2ζω_n (v_ref − v_V)``: a damped
second-order response of natural frequency ω_n and damping ζ that tracks a constant-velocity
reference without steady error. The limits act on the vector norms. The cable force on the
vehicle is taken as rejected by the MPC (it is measured and compensated); its effect remains
only through the admittance reference. ``mode="ideal"`` makes the vehicle the reference
(the rendering of ``eqn:admittance`` is exact, the paper's analysis).

Default values are assumptions of the order of a hexacopter position loop indoors (closed-loop
bandwidth about 1 Hz, tilt-limited planar acceleration, indoor speed limit).

Examples
--------
>>> t = Tracking()
>>> round(t.k_p, 4), round(t.k_v, 4)
(15.708, 40.2124)
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from aeroguide.params import Positive

__all__ = ["Tracking"]


class Tracking(BaseModel):
    """Second-order tracking of the admittance reference with acceleration/velocity limits."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    mode: Literal["model", "ideal"] = Field(
        "model", description='"model": tracking model below; "ideal": vehicle = reference'
    )
    omega_n: Positive = Field(
        2.0 * math.pi * 4.0, description="natural frequency ω_n [rad/s] (assumption: 4 Hz)"
    )
    zeta: Positive = Field(0.8, description="damping ratio ζ [-] (assumption)")
    a_max: Positive = Field(
        4.0, description="acceleration limit ‖a_V‖ [m/s²] (assumption: ~22° tilt)"
    )
    v_max: Positive = Field(1.5, description="velocity limit ‖v_cmd‖ [m/s] (assumption: indoor)")

    @property
    def k_p(self) -> float:
        """Outer position gain ``ω_n / (2ζ)`` [1/s]."""
        return self.omega_n / (2.0 * self.zeta)

    @property
    def k_v(self) -> float:
        """Inner velocity gain ``2ζω_n`` [1/s]."""
        return 2.0 * self.zeta * self.omega_n

    @property
    def is_ideal(self) -> bool:
        """Whether the vehicle is the admittance reference."""
        return self.mode == "ideal"
